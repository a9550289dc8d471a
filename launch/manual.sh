#!/usr/bin/env bash
# Start the default hexacue graph process by process with plain shell — the
# same graph as `hexacue run` (launch/default.toml), to show that nothing
# depends on the launcher: each process is an ordinary program that finds the
# others by the graph prefix.
#
#   cargo build --release -p hexacue        # the one binary
#   launch/manual.sh                        # ride 20 s, park, stop
#   PREFIX=mine DURATION=60 RT=1 launch/manual.sh
#
# Each process is `hexacue node <stage>` (it names itself hexacue-<stage>).
# HEXACUE: the binary (default target/release/hexacue); PREFIX: graph prefix
# (default "manual"); DURATION: seconds to ride; RT=1: SCHED_FIFO on CPU 1
# rising along the chain (input 80 ... servo 84, as launch/default.toml) with
# mlockall, where permitted (each process warns once where not); RECORD=DIR:
# record the run into DIR (default: runs/manual-<prefix>; RECORD= leaves the
# recorder out). The visual link sends to the config's addresses (127.0.0.1).
set -euo pipefail

HEXACUE=${HEXACUE:-target/release/hexacue}
PREFIX=${PREFIX:-manual}
DURATION=${DURATION:-20}
RECORD=${RECORD-runs/manual-$PREFIX}
declare -A PRIO=([input]=80 [dynamics]=81 [washout]=82 [kinematics]=83 [servo]=84)
rt_args() {
    if [[ "${RT:-0}" == 1 ]]; then
        echo --rt-priority "${PRIO[$1]}" --cpus 1 --mlockall
    fi
}

declare -A PID=()
STOP_ORDER=(input dynamics washout kinematics servo visual recorder)

stop_all() {
    for name in "${STOP_ORDER[@]}"; do
        if [[ -n "${PID[$name]:-}" ]] && kill -0 "${PID[$name]}" 2>/dev/null; then
            kill -TERM "${PID[$name]}"
            wait "${PID[$name]}" || true
            echo "manual.sh: stopped $name"
        fi
    done
}
trap stop_all EXIT
trap 'exit 130' INT TERM

ctl() { "$HEXACUE" ctl "$@" --prefix "$PREFIX"; }

# Wait until `name` publishes a status other than "starting".
wait_ready() {
    local name=$1
    local out
    for _ in $(seq 50); do
        # (no supervisor answers before kinematics is up: ignore the status)
        out=$(ctl status --timeout-ms 100 2>/dev/null || true)
        if grep -Eq "^  $name +[a-z]+ +(ready|running|starved|finished|idle)" <<<"$out"; then
            echo "manual.sh: $name ready (pid ${PID[$name]})"
            return 0
        fi
        sleep 0.1
    done
    echo "manual.sh: $name did not report ready" >&2
    return 1
}

# Consumers first, as in the launch file (the recorder first of all, so it
# sees every frame).
start() {
    local name=$1
    shift
    # shellcheck disable=SC2046
    "$HEXACUE" node "$name" --prefix "$PREFIX" --log warn $(rt_args "$name") "$@" &
    PID[$name]=$!
    wait_ready "$name"
}
if [[ -n "$RECORD" ]]; then
    start recorder --dir "$RECORD"
fi
start visual
start servo
start kinematics
start washout
start dynamics
start input --scenario builtin:figure6 --at-end hold

ctl engage
sleep "$DURATION"
ctl status || true
ctl park
for _ in $(seq 300); do
    out=$(ctl status 2>/dev/null || true)
    if grep -q "supervisor: parked" <<<"$out"; then
        echo "manual.sh: parked"
        break
    fi
    sleep 0.1
done
# stop_all runs on exit: input first, servo last.
