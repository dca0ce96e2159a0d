#!/usr/bin/env bash
# One tile of one frame of a whitted render, as one task of a Slurm job array: task K renders
# tile K % TILES of frame FIRST + K / TILES. Submit it with `submit.sh` (which also chains the
# merges), or by hand:
#
#   sbatch --array=0-$((FRAMES * TILES - 1)) render.sbatch SCENE OUTDIR FIRST TILES [flags...]
#
# The tile's EXR lands in OUTDIR as f<frame>_t<tile>.exr, written all or nothing and carrying
# what it is, and --resume skips a tile already there, so a task that is preempted and
# requeued redoes only what it had not finished.
#SBATCH --job-name=whitted-tile
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --requeue
set -euo pipefail
if [ $# -lt 4 ]; then
    echo "usage: sbatch --array=0-(FRAMES*TILES-1) render.sbatch SCENE OUTDIR FIRST TILES [flags...]" >&2
    exit 2
fi
scene=$1 out=$2 first=$3 tiles=$4
shift 4
task=${SLURM_ARRAY_TASK_ID:?not run as a job array task}
frame=$((first + task / tiles))
tile=$((task % tiles))
whitted=${WHITTED:-whitted}
exec "$whitted" render "$scene" --frames "$frame" --tile "$tile/$tiles" --resume \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    -o "$out/f######_t$(printf %04d "$tile").exr" "$@"
