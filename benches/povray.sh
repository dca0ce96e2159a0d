#!/usr/bin/env bash
# whitted against POV-Ray 3.7 on the SPD scenes the SPD writes for both: each database's own
# POV-Ray output (`-r 4`) through `povray`, its NFF through `whitted render`, whole process
# (parse, build, trace, write the PNG), 512 x 512 (`--spd`), one ray per pixel, THREADS threads, the
# two alternating within each round. Medians of ROUNDS wall-clock times.
#
#   benches/povray.sh [ROUNDS] [THREADS] [SPD_DIR]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
rounds="${1:-5}"
threads="${2:-2}"
spd="${3:-$here/../shared/external/spd}"
whitted="${WHITTED:-$here/target/release/whitted}"
[ -x "$whitted" ] || { echo "build first: cargo build --release" >&2; exit 2; }
command -v povray > /dev/null || { echo "needs povray (apt-get install povray)" >&2; exit 2; }
[ -d "$spd" ] || { echo "no SPD folder at $spd" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
now() { date +%s.%N; }
median() { sort -g | awk '{ v[NR] = $1 } END { print v[int((NR + 1) / 2)] }'; }
echo "== $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2- | xargs), $(nproc) cores; $threads threads, medians of $rounds"
printf '%-10s %10s %10s %8s\n' database povray_s whitted_s ratio
for pov in "$spd"/*.pov; do
    name="$(basename "$pov" .pov)"
    nff="$spd/$name.nff"
    [ -f "$nff" ] || continue
    extra=()
    # The SPD teapot's patches are not wound consistently; POV-Ray's triangles are two-sided.
    case "$name" in teapot_*) extra=(--two-sided) ;; esac
    p=() w=()
    for ((r = 0; r < rounds; r++)); do
        t0=$(now)
        povray +I"$pov" +O"$work/p.png" +W512 +H512 -D -A +WT"$threads" +FN -GA > /dev/null 2>&1
        p+=("$(echo "$(now) - $t0" | bc)")
        t0=$(now)
        "$whitted" render "$nff" --spd --threads "$threads" ${extra[@]+"${extra[@]}"} \
            -o "$work/w.png" -q
        w+=("$(echo "$(now) - $t0" | bc)")
    done
    ps=$(printf '%s\n' "${p[@]}" | median) ws=$(printf '%s\n' "${w[@]}" | median)
    printf '%-10s %10.3f %10.3f %8.2f\n' "$name" "$ps" "$ws" "$(echo "$ps / $ws" | bc -l)"
done
