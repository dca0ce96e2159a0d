#!/usr/bin/env bash
# Submits a tiled render to Slurm: a job array of TILES tasks (render.sbatch), then a merge
# job that runs once every task succeeded (merge.sbatch). Prints the two job ids.
#
#   deploy/slurm/submit.sh SCENE OUTDIR TILES FULL_IMAGE [whitted render flags...]
#
# Extra sbatch options go in SBATCH_ARGS (e.g. SBATCH_ARGS="--partition=render"); WHITTED
# names the binary if it is not on the PATH of the compute nodes.
set -euo pipefail
if [ $# -lt 4 ]; then
    echo "usage: $0 SCENE OUTDIR TILES FULL_IMAGE [whitted render flags...]" >&2
    exit 2
fi
scene=$1 out=$2 tiles=$3 full=$4
shift 4
here="$(cd "$(dirname "$0")" && pwd)"
mkdir -p "$out"
# shellcheck disable=SC2086 # SBATCH_ARGS is a list of options
array=$(sbatch --parsable ${SBATCH_ARGS:-} --array="0-$((tiles - 1))" \
    --output="$out/tile_%a.log" "$here/render.sbatch" "$scene" "$out" "$tiles" "$@")
# shellcheck disable=SC2086
merge=$(sbatch --parsable ${SBATCH_ARGS:-} --dependency="afterok:${array%%;*}" \
    --output="$out/merge.log" "$here/merge.sbatch" "$out" "$full")
echo "$array $merge"
