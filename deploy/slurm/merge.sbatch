#!/usr/bin/env bash
# Assembles the tiles `render.sbatch` wrote into one image; `submit.sh` runs it after the
# whole array succeeded (`--dependency=afterok`). merge checks that the tiles cover the image
# exactly once and come from one scene and one set of settings, and fails with one line
# naming the tile otherwise.
#
#   sbatch --dependency=afterok:JOBID merge.sbatch OUTDIR FULL_IMAGE
#SBATCH --job-name=whitted-merge
#SBATCH --cpus-per-task=1
#SBATCH --mem=1G
#SBATCH --time=00:10:00
set -euo pipefail
if [ $# -ne 2 ]; then
    echo "usage: sbatch merge.sbatch OUTDIR FULL_IMAGE" >&2
    exit 2
fi
out=$1 full=$2
whitted=${WHITTED:-whitted}
exec "$whitted" merge "$out"/tile_*.exr -o "$full"
