#!/usr/bin/env bash
# One tile of a whitted render, as one task of a Slurm job array: task I renders tile I of
# TILES. Submit it with `submit.sh` (which also chains the merge), or by hand:
#
#   sbatch --array=0-15 render.sbatch SCENE OUTDIR 16 [whitted render flags...]
#
# The tile's EXR and its sidecar land in OUTDIR as tile_III.exr, written all or nothing, so
# a task that is preempted and requeued leaves no partial tile for the merge to read.
#SBATCH --job-name=whitted-tile
#SBATCH --cpus-per-task=2
#SBATCH --mem=1G
#SBATCH --time=01:00:00
#SBATCH --requeue
set -euo pipefail
if [ $# -lt 3 ]; then
    echo "usage: sbatch --array=0-(TILES-1) render.sbatch SCENE OUTDIR TILES [flags...]" >&2
    exit 2
fi
scene=$1 out=$2 tiles=$3
shift 3
task=${SLURM_ARRAY_TASK_ID:?not run as a job array task}
whitted=${WHITTED:-whitted}
exec "$whitted" render "$scene" --tile "$task/$tiles" \
    --threads "${SLURM_CPUS_PER_TASK:-1}" \
    -o "$out/tile_$(printf %03d "$task").exr" "$@"
