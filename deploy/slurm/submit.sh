#!/usr/bin/env bash
# Submits frames x tiles of a whitted render to Slurm: a job array of FRAMES x TILES tasks
# (render.sbatch), then an array of one merge per frame that runs once every render task
# succeeded (merge.sbatch). Prints the two job ids.
#
#   deploy/slurm/submit.sh SCENE OUTDIR FIRST..LAST TILES FULL_IMAGE [whitted render flags...]
#
# FIRST..LAST are frames, both included (one frame N: N..N); FULL_IMAGE names each frame with
# a run of # (out_####.png). Extra sbatch options go in SBATCH_ARGS (e.g.
# SBATCH_ARGS="--partition=render"); WHITTED names the binary if it is not on the PATH of the
# compute nodes.
set -euo pipefail
if [ $# -lt 5 ]; then
    echo "usage: $0 SCENE OUTDIR FIRST..LAST TILES FULL_IMAGE [whitted render flags...]" >&2
    exit 2
fi
scene=$1 out=$2 range=$3 tiles=$4 full=$5
shift 5
first=${range%%..*} last=${range##*..}
frames=$((last - first + 1))
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$out"
# shellcheck disable=SC2086 # SBATCH_ARGS is a list of options
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array="0-$((frames * tiles - 1))" \
    --output="$out/render_%a.log" "$here/render.sbatch" "$scene" "$out" "$first" "$tiles" "$@")
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --array="0-$((frames - 1))" \
    --dependency="afterok:${array%%;*}" \
    --output="$out/merge_%a.log" "$here/merge.sbatch" "$out" "$first" "$full")
echo "$array $merge"
