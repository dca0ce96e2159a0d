#!/usr/bin/env bash
# What keeping the BVH across frames saves: FRAMES frames of a turntable rendered by one
# process (the tree built once, every later frame tracing it) against the same frames each
# rendered by a process of its own (load and build every frame, as a farm that splits by
# frame pays), and the build seconds each way summed from the frames' --stats-json. Medians
# of ROUNDS.
#
#   benches/frames.sh [SCENE] [FRAMES] [ROUNDS] [render flags...]
#
# With OWN=1 the frames are the scene's own animation (frames 0 to FRAMES-1), not a turntable.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
scene="${1:-$here/scenes/instances.toml}"
frames="${2:-100}"
rounds="${3:-3}"
shift 3 2>/dev/null || shift $#
flags=("$@")
[ ${#flags[@]} -gt 0 ] || flags=(--size 320x200)
whitted="${WHITTED:-$here/target/release/whitted}"
[ -x "$whitted" ] || { echo "build first: cargo build --release" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
median() { sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
builds() { cat "$work"/s_*.json | awk -F'[:,]' '/"build_s"/ { s += $2 } END { printf "%.3f", s }'; }
echo "== $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | xargs), $(nproc) cores; $scene, $frames frames, ${flags[*]}"
last=$((frames - 1))
if [ "${OWN:-0}" = 1 ]; then motion=(); else motion=(--turntable "$frames"); fi
one=() each=() one_build=() each_build=()
for ((r = 0; r < rounds; r++)); do
    rm -f "$work"/*
    t0=$(now)
    "$whitted" render "$scene" "${flags[@]}" ${motion[@]+"${motion[@]}"} --frames "0..$last" -o "$work/f_####.png" \
        --stats-json "$work/s_####.json" -q
    one+=("$(echo "$(now) - $t0" | bc)")
    one_build+=("$(builds)")
    rm -f "$work"/*
    t0=$(now)
    for ((f = 0; f <= last; f++)); do
        "$whitted" render "$scene" "${flags[@]}" ${motion[@]+"${motion[@]}"} --frames "$f" \
            -o "$work/f_####.png" --stats-json "$work/s_####.json" -q
    done
    each+=("$(echo "$(now) - $t0" | bc)")
    each_build+=("$(builds)")
done
m() { printf '%s\n' "$@" | median; }
one_s=$(m "${one[@]}") each_s=$(m "${each[@]}")
printf 'one process, tree kept:   %.3f s (builds %s s)\n' "$one_s" "$(m "${one_build[@]}")"
printf 'a process per frame:      %.3f s (builds %s s)\n' "$each_s" "$(m "${each_build[@]}")"
printf 'kept / rebuilt:           %.3f\n' "$(echo "$one_s / $each_s" | bc -l)"
