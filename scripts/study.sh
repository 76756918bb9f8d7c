#!/usr/bin/env bash
# The speed-against-error and drift study (issue 35): runs of the paper's drum with the
# current code, one thread each, niced, in the background, each resuming from its own
# checkpoint runs/study/<group>/<ends>_seed<k>/run.ckpt (kept out of the history: see
# runs/study/README.md).
#
#   scripts/study.sh start [GROUP]   build the binary from the current tree, start (or resume)
#                                    every run of GROUP (default: every group) not running;
#                                    GROUP may also be one run's label (every command)
#   scripts/study.sh build           only build the study's binary
#   scripts/study.sh status          simulated time of each run, from its checkpoint and log
#   scripts/study.sh report          the study's table (scripts/study_report.py): per setting,
#                                    the seeds' mean and standard error of D_ax, surface speed
#                                    and bed angles, and the cost; also runs/study/report.md
#   scripts/study.sh list            the runs and their arguments
#   scripts/study.sh pause|cont      SIGSTOP / SIGCONT the runs (while measuring throughput)
#   scripts/study.sh stop            end the runs (their last checkpoint stays; start resumes)
#
# Only the processes this script started are signalled: their pids are in
# runs/study/<label>.pid, and the process's command line must still be that run's. The binary
# is copied to target/study/ so that rebuilding the crate while the runs go on does not touch
# it; `start` records the commit it was built from in each run's log. The study's runs keep
# the bits of the commit that started them as long as the golden hashes hold (tests/golden.rs),
# so a later binary continues them with the same physics.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=runs/study
BIN=target/study/reproduce_third2010
ORIGINS=3 # s between the 10 time origins of the dispersion statistics

# The runs: label, group, then the example's arguments (besides --threads, --quiet, --log
# and --dir, which the script adds). Groups:
#   paper    the current default scheme (AB3, dt = 1e-5 s, midpoint tangential update) at the
#            paper's scale, 10 s warm-up + 100 s of measurement: issue 35 item 3.
#   pilot    the same scheme in the short periodic cell (L = 0.03 m, 2 214 particles), four
#            seeds, 10 s + 30 s: the seeds' scatter of D_ax per measured second, from which
#            the study's lengths and seed counts are chosen. It is also the dt = 1e-5 s row
#            of the short cell.
#   dt       the short cell's dt rows with the same seeds and lengths as the pilot: AB3 at
#            2e-5 s (fewer than 30 steps per collision: --allow-large-dt) and the reference
#            at 2.5e-6 s (four times the pilot's cost).
#   scheme   velocity Verlet (with its explicit tangential update: the midpoint one is AB3's)
#            at the pilot's dt (1e-5 s) with the pilot's seeds and lengths:
#            the scheme row beside AB3's.
RUNS=(
    "paper_capped_seed1|paper|--warm 10 --measure 100 --only capped --seeds 1 --tangential midpoint"
    "paper_periodic_seed1|paper|--warm 10 --measure 100 --only periodic --seeds 1 --tangential midpoint"
    "paper_periodic_seed2|paper|--warm 10 --measure 100 --only periodic --seeds 2 --tangential midpoint"
    "pilot_L030_seed1|pilot|--warm 10 --measure 30 --only periodic --seeds 1 --tangential midpoint --length 0.03"
    "pilot_L030_seed2|pilot|--warm 10 --measure 30 --only periodic --seeds 2 --tangential midpoint --length 0.03"
    "pilot_L030_seed3|pilot|--warm 10 --measure 30 --only periodic --seeds 3 --tangential midpoint --length 0.03"
    "pilot_L030_seed4|pilot|--warm 10 --measure 30 --only periodic --seeds 4 --tangential midpoint --length 0.03"
    "dt_L030_dt2e-5_seed1|dt|--warm 10 --measure 30 --only periodic --seeds 1 --tangential midpoint --length 0.03 --dt 2e-5 --allow-large-dt"
    "dt_L030_dt2e-5_seed2|dt|--warm 10 --measure 30 --only periodic --seeds 2 --tangential midpoint --length 0.03 --dt 2e-5 --allow-large-dt"
    "dt_L030_dt2e-5_seed3|dt|--warm 10 --measure 30 --only periodic --seeds 3 --tangential midpoint --length 0.03 --dt 2e-5 --allow-large-dt"
    "dt_L030_dt2e-5_seed4|dt|--warm 10 --measure 30 --only periodic --seeds 4 --tangential midpoint --length 0.03 --dt 2e-5 --allow-large-dt"
    "dt_L030_dt2.5e-6_seed1|dt|--warm 10 --measure 30 --only periodic --seeds 1 --tangential midpoint --length 0.03 --dt 2.5e-6"
    "dt_L030_dt2.5e-6_seed2|dt|--warm 10 --measure 30 --only periodic --seeds 2 --tangential midpoint --length 0.03 --dt 2.5e-6"
    "scheme_L030_verlet_seed1|scheme|--warm 10 --measure 30 --only periodic --seeds 1 --tangential explicit --length 0.03 --integrator verlet"
    "scheme_L030_verlet_seed2|scheme|--warm 10 --measure 30 --only periodic --seeds 2 --tangential explicit --length 0.03 --integrator verlet"
    "scheme_L030_verlet_seed3|scheme|--warm 10 --measure 30 --only periodic --seeds 3 --tangential explicit --length 0.03 --integrator verlet"
    "scheme_L030_verlet_seed4|scheme|--warm 10 --measure 30 --only periodic --seeds 4 --tangential explicit --length 0.03 --integrator verlet"
)

field() { # entry index
    local IFS='|'
    # shellcheck disable=SC2206
    local a=($1)
    echo "${a[$2]}"
}
opt() { # args name: the value after --name
    local prev="" w
    for w in $1; do
        if [[ $prev == "--$2" ]]; then echo "$w"; return; fi
        prev=$w
    done
}
ends_of() { opt "$(field "$1" 2)" only; }
seed_of() { opt "$(field "$1" 2)" seeds; }
dir_of() { echo "$ROOT/$(field "$1" 1)/$(field "$1" 0)"; }
ckpt_of() { echo "$(dir_of "$1")/$(ends_of "$1")_seed$(seed_of "$1")/run.ckpt"; }
total_of() { # warm-up + measurement, s
    local a
    a=$(field "$1" 2)
    python3 -c "import sys; print(float(sys.argv[1]) + float(sys.argv[2]))" "$(opt "$a" warm)" "$(opt "$a" measure)"
}
args_of() { # entry threads
    echo "$(field "$1" 2) --origin-every $ORIGINS --threads $2 --quiet --log --dir $(dir_of "$1")"
}
pidfile() { echo "$ROOT/$(field "$1" 0).pid"; }
logfile() { echo "$ROOT/$(field "$1" 0).log"; }

# Alive: the pid in the file is a process of the study's binary running this very run (a pid
# reused by another process after the run ended is never taken for it, nor signalled).
alive() { # entry
    local pf pid cmd
    pf=$(pidfile "$1")
    [[ -f $pf ]] && pid=$(cat "$pf") && [[ $pid =~ ^[0-9]+$ ]] || return 1
    cmd=$(tr '\0' ' ' 2>/dev/null <"/proc/$pid/cmdline") || return 1
    [[ $cmd == *"$BIN"* && $cmd == *"--dir $(dir_of "$1") "* ]]
}

# Simulated time of a run's checkpoint, s (framing in src/checkpoint.rs: 20 bytes, then the
# scene fingerprint with its u64 length, the step u64 and the time f64), or "none".
ckpt_time() { # entry
    python3 -c "import struct,sys; b=open(sys.argv[1],'rb').read(4096); n=struct.unpack_from('<Q',b,20)[0]; print('%.2f' % struct.unpack_from('<d',b,28+n+8)[0])" "$(ckpt_of "$1")" 2>/dev/null || echo none
}
complete() { # entry
    local t
    t=$(ckpt_time "$1")
    [[ $t != none ]] && python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) >= float(sys.argv[2]) - 1e-6 else 1)" "$t" "$(total_of "$1")"
}

build() {
    cargo build --release --example reproduce_third2010
    mkdir -p target/study
    cp -f target/release/examples/reproduce_third2010 "$BIN.new"
    mv -f "$BIN.new" "$BIN"
    git describe --always --dirty >target/study/commit.tmp && mv -f target/study/commit.tmp target/study/commit
}

# CPU-seconds per simulated second of a run, from its --log lines ("t = X / T s, ..., W s wall
# and C s CPU so far"): each segment (a "start" line) from its first logged line to its last.
cost() { # log
    awk '
        /^# .* start/ { if (n) { sim += t1 - t0; cpu += c1 - c0 } n = 0; next }
        /: t = [0-9.]+ \/ .* CPU so far/ {
            for (i = 1; i <= NF; i++) { if ($i == "=") t = $(i + 1) + 0; if ($i == "CPU") c = $(i - 2) + 0 }
            if (!n) { t0 = t; c0 = c } t1 = t; c1 = c; n++
        }
        END {
            if (n) { sim += t1 - t0; cpu += c1 - c0 }
            if (sim > 0) printf "  cost: %.1f CPU-s per simulated s over %.1f logged simulated s\n", cpu / sim, sim
        }' "$1"
}

cmd=${1:-status}
group=${2:-}
case "$cmd" in
build) build ;;
list)
    for r in "${RUNS[@]}"; do echo "$(field "$r" 0) [$(field "$r" 1)]: $(args_of "$r" 1)"; done
    ;;
start)
    build
    mkdir -p "$ROOT"
    for r in "${RUNS[@]}"; do
        [[ -z $group || $(field "$r" 1) == "$group" || $(field "$r" 0) == "$group" ]] || continue
        l=$(field "$r" 0)
        if alive "$r"; then echo "$l: running (pid $(cat "$(pidfile "$r")"))"; continue; fi
        if complete "$r"; then echo "$l: complete (t = $(ckpt_time "$r") s), not restarted"; continue; fi
        mkdir -p "$(dir_of "$r")"
        log=$(logfile "$r")
        echo "# $(date -u +%FT%TZ) start, binary built at commit $(cat target/study/commit): $BIN $(args_of "$r" 1)" >>"$log"
        # shellcheck disable=SC2046
        nohup nice -n 19 "$BIN" $(args_of "$r" 1) >>"$log" 2>&1 </dev/null &
        echo $! >"$(pidfile "$r").tmp" && mv -f "$(pidfile "$r").tmp" "$(pidfile "$r")"
        echo "$l: started (pid $!), log $log"
    done
    ;;
status)
    for r in "${RUNS[@]}"; do
        [[ -z $group || $(field "$r" 1) == "$group" || $(field "$r" 0) == "$group" ]] || continue
        l=$(field "$r" 0) state=stopped
        alive "$r" && state="running (pid $(cat "$(pidfile "$r")"))"
        ck=$(ckpt_of "$r")
        echo "$l: $state; checkpoint at t = $(ckpt_time "$r") of $(total_of "$r") s, saved $(date -u -r "$ck" +%FT%TZ 2>/dev/null || echo never)"
        if [[ -f $(logfile "$r") ]]; then cost "$(logfile "$r")"; fi
    done
    ;;
report)
    # The tables from the committed series and logs (results.txt of each finished run).
    python3 scripts/study_report.py
    ;;
pause | cont | stop)
    sig=STOP
    [[ $cmd == cont ]] && sig=CONT
    [[ $cmd == stop ]] && sig=TERM
    for r in "${RUNS[@]}"; do
        [[ -z $group || $(field "$r" 1) == "$group" || $(field "$r" 0) == "$group" ]] || continue
        alive "$r" || continue
        pid=$(cat "$(pidfile "$r")")
        if kill -s "$sig" "$pid" 2>/dev/null; then
            if [[ $sig == TERM ]]; then kill -s CONT "$pid" 2>/dev/null || true; fi
            echo "$(field "$r" 0): SIG$sig sent to $pid"
        fi
        if [[ $sig == TERM ]]; then rm -f "$(pidfile "$r")"; fi
    done
    ;;
*)
    echo "usage: $0 build|list|start [GROUP]|status [GROUP]|report|pause|cont|stop [GROUP]" >&2
    exit 2
    ;;
esac
