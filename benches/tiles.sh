#!/usr/bin/env bash
# What splitting a frame into tiles costs on one machine: the whole frame rendered once,
# against its N tiles rendered one after another (each a whole process: load, BVH build,
# its pixels and its border rays) plus the merge, for N = 1, 4, 16, 64. Medians of ROUNDS.
#
#   benches/tiles.sh [SCENE] [ROUNDS] [render flags...]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
scene="${1:-$here/scenes/instances.toml}"
rounds="${2:-3}"
shift 2 2>/dev/null || shift $#
flags=("$@")
[ ${#flags[@]} -gt 0 ] || flags=(--size 1280x800 --spp 4)
whitted="$here/target/release/whitted"
[ -x "$whitted" ] || { echo "build first: cargo build --release" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
median() { sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
echo "== $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | xargs), $(nproc) cores; $scene ${flags[*]}"
full=()
for ((r = 0; r < rounds; r++)); do
    t0=$(now)
    "$whitted" render "$scene" "${flags[@]}" -o "$work/full.exr" -q
    full+=("$(echo "$(now) - $t0" | bc)")
done
full_s=$(printf '%s\n' "${full[@]}" | median)
printf 'one render: %.3f s\n' "$full_s"
for n in 1 4 16 64; do
    times=()
    for ((r = 0; r < rounds; r++)); do
        rm -f "$work"/tile_*.exr
        t0=$(now)
        for ((i = 0; i < n; i++)); do
            "$whitted" render "$scene" "${flags[@]}" --tile "$i/$n" -o "$work/tile_$i.exr" -q
        done
        "$whitted" merge "$work"/tile_*.exr -o "$work/merged.exr" -q
        times+=("$(echo "$(now) - $t0" | bc)")
    done
    s=$(printf '%s\n' "${times[@]}" | median)
    printf '%2d tiles + merge: %.3f s, %.2fx the one render\n' "$n" "$s" "$(echo "$s / $full_s" | bc -l)"
done
