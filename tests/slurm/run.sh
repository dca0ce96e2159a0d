#!/usr/bin/env bash
# Frames x tiles on a real Slurm: starts a one-node cluster on this machine (Debian's
# slurm-wlm and munge, daemons as root, cgroup-free plugins, ports on localhost), submits
# deploy/slurm/submit.sh's array of 3 frames x 4 tiles and its dependent array of merges,
# waits, and checks every merged frame (PNG, and float) byte for byte against the same frames
# rendered locally in one process. Every
# daemon it started is stopped by its PID on every exit path, and its directory removed.
#
#   tests/slurm/run.sh [WHITTED_BINARY]      (as root; .ci/run installs the packages)
set -euo pipefail
repo="$(cd "$(dirname "$0")/../.." && pwd)"
whitted="${1:-$repo/target/release/whitted}"
for tool in slurmctld slurmd sbatch sinfo munged munge; do
    if ! command -v "$tool" >/dev/null; then
        echo "tests/slurm/run.sh: SKIPPED: $tool is not installed (apt-get install slurm-wlm munge)" >&2
        exit 0
    fi
done
if [ "$(id -u)" -ne 0 ]; then
    echo "tests/slurm/run.sh: SKIPPED: the daemons need root" >&2
    exit 0
fi
[ -x "$whitted" ] || { echo "tests/slurm/run.sh: no binary at $whitted" >&2; exit 1; }

tmp="$(mktemp -d /tmp/whitted-slurm.XXXXXX)"
munge_pid=""
cleanup() {
    local status=$?
    for pidfile in "$tmp/slurmd.pid" "$tmp/slurmctld.pid"; do
        if [ -s "$pidfile" ]; then
            kill "$(cat "$pidfile")" 2>/dev/null || true
        fi
    done
    if [ -n "$munge_pid" ]; then
        kill "$munge_pid" 2>/dev/null || true
    fi
    # Give the daemons a moment to go, then make sure.
    sleep 1
    for pidfile in "$tmp/slurmd.pid" "$tmp/slurmctld.pid"; do
        if [ -s "$pidfile" ]; then
            kill -9 "$(cat "$pidfile")" 2>/dev/null || true
        fi
    done
    [ -n "$munge_pid" ] && kill -9 "$munge_pid" 2>/dev/null || true
    if [ $status -ne 0 ]; then
        echo "--- slurmctld log" >&2; tail -20 "$tmp/ctld.log" 2>/dev/null >&2 || true
        echo "--- slurmd log" >&2; tail -20 "$tmp/d.log" 2>/dev/null >&2 || true
        for log in "$tmp"/out/*.log; do
            [ -f "$log" ] && { echo "--- $log" >&2; cat "$log" >&2; }
        done
    fi
    rm -rf "$tmp"
    exit $status
}
trap cleanup EXIT INT TERM

# munge, with its own key and socket so a munged already running is left alone.
mkdir -p "$tmp/munge"
chmod 0700 "$tmp/munge"
head -c 1024 /dev/urandom > "$tmp/munge/munge.key"
chmod 0400 "$tmp/munge/munge.key"
socket="$tmp/munge/munge.socket"
munged --force --key-file="$tmp/munge/munge.key" --socket="$socket" \
    --pid-file="$tmp/munge/munged.pid" --log-file="$tmp/munge/munged.log" \
    --seed-file="$tmp/munge/munged.seed"
for _ in $(seq 50); do [ -s "$tmp/munge/munged.pid" ] && break; sleep 0.1; done
munge_pid="$(cat "$tmp/munge/munged.pid")"
munge -S "$socket" -n | unmunge -S "$socket" | grep -q "STATUS: *Success"

host="$(hostname)"
cpus="$(nproc)"
mem=$(( $(free -m | awk '/^Mem:/ { print $2 }') * 9 / 10 ))
mkdir -p "$tmp/state" "$tmp/spool" "$tmp/out"
cat > "$tmp/slurm.conf" <<EOF
ClusterName=whitted-test
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
AuthInfo=socket=$socket
StateSaveLocation=$tmp/state
SlurmdSpoolDir=$tmp/spool
SlurmctldPidFile=$tmp/slurmctld.pid
SlurmdPidFile=$tmp/slurmd.pid
SlurmctldLogFile=$tmp/ctld.log
SlurmdLogFile=$tmp/d.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
MpiDefault=none
SlurmctldPort=16817
SlurmdPort=16818
NodeName=$host CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=render Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
export SLURM_CONF="$tmp/slurm.conf"
slurmctld -f "$SLURM_CONF"
slurmd -f "$SLURM_CONF"
for _ in $(seq 60); do
    if sinfo -h -o %T 2>/dev/null | grep -q idle; then break; fi
    sleep 0.5
done
sinfo -h -o %T | grep -q idle || { echo "the node never came up" >&2; exit 1; }

# 3 frames x 4 tiles of the animated scene (a moving globe, a camera path and a moving light),
# small and with 2 samples a pixel so it is quick.
scene="$repo/scenes/animation.toml"
flags=(--size 160x100 --spp 2)
export WHITTED="$whitted"
ids=$(SBATCH_ARGS="--cpus-per-task=1" "$repo/deploy/slurm/submit.sh" \
    "$scene" "$tmp/out" 0..2 4 "$tmp/out/full_##.png" "${flags[@]}")
merge_id=${ids##* }
echo "tests/slurm/run.sh: submitted the render array and the merges: $ids"
# Wait for the merges (they run only after every tile succeeded), at most three minutes.
for _ in $(seq 360); do
    state=$(squeue -h -j "$merge_id" -o %T 2>/dev/null || true)
    [ -z "$state" ] && break
    if squeue -h -j "$merge_id" -o %r 2>/dev/null | grep -q DependencyNeverSatisfied; then
        echo "a tile failed: the merges can never run" >&2
        exit 1
    fi
    sleep 0.5
done
tiles=$(ls "$tmp/out"/f*_t*.exr | wc -l)
[ "$tiles" -eq 12 ] || { echo "$tiles tiles, expected 12" >&2; exit 1; }

# The same frames in one process, and the merges again into PFM (raw float bits; an EXR's
# compressed blocks need not come in one order): every frame byte for byte.
"$whitted" render "$scene" "${flags[@]}" --frames 0..2 -o "$tmp/local_##.png" -q
"$whitted" render "$scene" "${flags[@]}" --frames 0..2 -o "$tmp/local_##.pfm" -q
for frame in 0 1 2; do
    f=$(printf %02d "$frame")
    [ -f "$tmp/out/full_$f.png" ] || { echo "the merge wrote no frame $frame" >&2; exit 1; }
    "$whitted" merge "$tmp/out/f$(printf %06d "$frame")"_t*.exr -o "$tmp/merged_##.pfm" -q
    cmp "$tmp/out/full_$f.png" "$tmp/local_$f.png"
    cmp "$tmp/merged_$f.pfm" "$tmp/local_$f.pfm"
done
cmp -s "$tmp/local_00.png" "$tmp/local_02.png" && { echo "frames 0 and 2 are the same: nothing moved" >&2; exit 1; }
echo "tests/slurm/run.sh: ok: 3 frames x 4 tiles rendered under Slurm merge to the local frames, byte for byte"
