#!/usr/bin/env bash
# Assembles one frame from the tiles `render.sbatch` wrote, as one task of a job array over
# the frames: task K merges frame FIRST + K. `submit.sh` runs the array after the whole render
# array succeeded (`--dependency=afterok`). merge checks that the tiles cover the image
# exactly once and come from one scene, frame and set of settings, and fails with one line
# naming the tile otherwise; a run of # in FULL_IMAGE takes the frame number.
#
#   sbatch --array=0-$((FRAMES - 1)) --dependency=afterok:JOBID merge.sbatch OUTDIR FIRST FULL_IMAGE
#SBATCH --job-name=whitted-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
set -euo pipefail
if [ $# -ne 3 ]; then
    echo "usage: sbatch --array=0-(FRAMES-1) merge.sbatch OUTDIR FIRST FULL_IMAGE" >&2
    exit 2
fi
out=$1 first=$2 full=$3
frame=$((first + ${SLURM_ARRAY_TASK_ID:-0}))
whitted=${WHITTED:-whitted}
exec "$whitted" merge "$out/f$(printf %06d "$frame")"_t*.exr -o "$full"
