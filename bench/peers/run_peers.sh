#!/usr/bin/env bash
# Timed peer runs of the 2D benchmark dam break, side by side with `plunge bench --only
# dam_break` (bench/peers/README.md says what each run configures). Install first with
# bench/peers/setup.sh.
#
# Prints one line per run:
#   <code> threads=<n> particles=<N> steps=<S> loop_seconds=<t> particle_steps_per_second=<r>
# Each run's log (the configuration read back from the code, the final state) goes to
# $WORK/logs/<code>_t<n>.log.
#
# Environment:
#   WORK     scratch directory with the venv of setup.sh (default target/peers)
#   THREADS  thread counts (OMP_NUM_THREADS), default "1 2"
#   STEPS    timed steps per run, default 500
#   PEERS    codes to run, default "pysph splishsplash"
#   CPUS     if set, every run is pinned with `taskset -c $CPUS` (e.g. CPUS=1, or CPUS=0,1)
set -euo pipefail
cd "$(dirname "$0")/../.."
SRC=bench/peers
WORK=$(realpath -m "${WORK:-target/peers}")
PY=$WORK/venv/bin/python
THREADS=${THREADS:-"1 2"}
STEPS=${STEPS:-500}
PEERS=${PEERS:-"pysph splishsplash"}
LOGS=$WORK/logs
if [ ! -x "$PY" ]; then
    echo "no virtual environment at $WORK/venv: run bench/peers/setup.sh first" >&2
    exit 2
fi
mkdir -p "$LOGS" "$WORK/pysph" "$WORK/splash"
# The scripts write their scene files and outputs beside themselves: run copies in $WORK.
cp "$SRC"/pysph/*.py "$WORK/pysph/"
cp "$SRC"/splash/*.py "$SRC"/splash/UnitBox.obj "$WORK/splash/"

pin() {
    if [ -n "${CPUS:-}" ]; then taskset -c "$CPUS" "$@"; else "$@"; fi
}

result() {  # $1 code, $2 threads, $3 log file
    local line
    line=$(grep '^RESULT ' "$3" | tail -1 || true)
    if [ -z "$line" ]; then
        echo "$1 threads=$2 FAILED (see $3)"
    else
        echo "$1 threads=$2 ${line#RESULT }"
    fi
}

for code in $PEERS; do
    case $code in
    pysph)
        # PySPH generates and compiles its kernels at set-up (cached under ~/.pysph); a short
        # untimed run first so that no timed run pays for the compilation.
        PYSPH_ARGS=(--openmp --disable-output -q --cfl 0.2 -d "$WORK/pysph/out")
        OMP_NUM_THREADS=1 pin "$PY" "$WORK/pysph/dam_break_bench.py" "${PYSPH_ARGS[@]}" \
            --max-steps 5 --steps 5 > "$LOGS/pysph_warmup.log" 2>&1
        for n in $THREADS; do
            log=$LOGS/pysph_t$n.log
            OMP_NUM_THREADS=$n pin "$PY" "$WORK/pysph/dam_break_bench.py" "${PYSPH_ARGS[@]}" \
                --max-steps "$STEPS" --steps "$STEPS" > "$log" 2>&1 || true
            result pysph "$n" "$log"
        done
        ;;
    splishsplash)
        # The wheel's bundled libGLdispatch crashes the import on a machine whose system libGLX
        # is loaded beside it; preloading the system libGLdispatch avoids that.
        "$PY" "$WORK/splash/make_scene.py" > "$LOGS/splishsplash_scene.log" 2>&1
        PRELOAD=""
        for lib in /lib/x86_64-linux-gnu/libGLdispatch.so.0 /usr/lib/x86_64-linux-gnu/libGLdispatch.so.0; do
            if [ -e "$lib" ]; then PRELOAD=$lib; break; fi
        done
        for n in $THREADS; do
            log=$LOGS/splishsplash_t$n.log
            OMP_NUM_THREADS=$n LD_PRELOAD=$PRELOAD \
                pin "$PY" "$WORK/splash/run_splash.py" "$STEPS" 5 > "$log" 2>&1 || true
            result splishsplash "$n" "$log"
        done
        ;;
    *)
        echo "unknown peer $code (valid: pysph, splishsplash)" >&2
        exit 2
        ;;
    esac
done
