#!/usr/bin/env bash
# Instancing figures for docs/performance.md: 1,000 bunnies (69M triangles as instances)
# against one bunny for time and peak memory, 40 instanced bunnies against 40 baked copies
# (40 files, so nothing is shared) on the same rays, and ours against Embree's two-level
# scene on both. Needs a release build with `--features embree` (Debian: libembree-dev).
#
#   benches/instancing.sh [BUNNY.obj] [THREADS]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
bunny="${1:-$here/../shared/external/models/stanford-bunny.obj}"
threads="${2:-2}"
whitted="$here/target/release/whitted"
[ -x "$whitted" ] || { echo "build first: cargo build --release --features embree" >&2; exit 2; }
[ -f "$bunny" ] || { echo "no bunny at $bunny" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cp "$bunny" "$work/bunny.obj"

# A grid of bunnies, each turned about y; FILES names the mesh file of placement i.
grid() { # N SIDE NAME FILE-PATTERN
    local n=$1 side=$2 name=$3 pattern=$4
    {
        printf '[camera]\neye = [0, 2.2, 2.5]\nlook_at = [0, 0, -3]\nfov_y = 55\n'
        printf '[image]\nwidth = 1024\nheight = 768\n[[lights]]\nposition = [3, 6, 4, 1]\n'
        for ((i = 0; i < n; i++)); do
            local x z
            x=$(awk -v i=$i -v s=$side 'BEGIN { printf "%.3f", (i % s - s / 2) * 0.25 }')
            z=$(awk -v i=$i -v s=$side 'BEGIN { printf "%.3f", -int(i / s) * 0.25 }')
            printf '[[objects]]\nmesh = "%s"\ntranslate = [%s, -0.03, %s]\nrotate = [0, %d, 0]\n' \
                "$(printf "$pattern" $i)" "$x" "$z" $(((i * 37) % 360))
        done
    } > "$work/$name"
}
grid 1 1 one.toml bunny.obj
grid 1000 32 inst1000.toml bunny.obj
grid 40 7 inst40.toml bunny.obj
for ((i = 0; i < 40; i++)); do cp "$work/bunny.obj" "$work/b$i.obj"; done
grid 40 7 flat40.toml 'b%d.obj'

cd "$work"
echo "== machine: $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | xargs), $(nproc) cores"
for s in one inst1000; do
    /usr/bin/time -f "$s: whole process %e s wall, peak %M KB" \
        "$whitted" render "$s.toml" -o "$s.png" --threads "$threads" 2>&1 | tail -1
done
view=(--eye=-0.1,0.5,0.6 --look-at=-0.1,0.05,-0.6 --fov 50 --light=-1,3,2)
for s in inst40 flat40; do
    echo "== $s"
    "$whitted" bench traversal "$s.toml" "${view[@]}" --repeat 5 --threads "$threads" \
        --embree --incoherent
done
echo "== inst1000"
"$whitted" bench traversal inst1000.toml --light=3,6,4 --repeat 5 --threads "$threads" \
    --embree --incoherent
