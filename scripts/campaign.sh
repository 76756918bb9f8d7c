#!/usr/bin/env bash
# The reproduction campaign of Third et al. (2010) at the paper's length: the capped run and
# periodic seeds 1, 2 and 3, each 10 s of warm-up + 300 s of measurement, one thread each
# (the last unfinished one: every core), niced, in the background, resuming from
# runs/third2010/<ends>/<ends>_seed<k>/run.ckpt.
#
#   scripts/campaign.sh start     build the binary (CAMPAIGN_COMMIT below), start (or resume)
#                                 every run not running
#   scripts/campaign.sh build     only build the campaign's binary
#   scripts/campaign.sh status    simulated time of each run, from its checkpoint and log
#   scripts/campaign.sh report    restore each checkpoint, write series.csv, results.txt and
#                                 the figures into out/campaign-report, advancing nothing;
#                                 once every run is complete, also into docs/figures/
#   scripts/campaign.sh pause     SIGSTOP the runs (while measuring throughput)
#   scripts/campaign.sh cont      SIGCONT them
#   scripts/campaign.sh stop      end the runs (their last checkpoint stays; start resumes),
#                                 first copying back any log replaced in the tree meanwhile
#
# Only the processes this script started (their pids are in runs/third2010/<label>.pid, and
# the process's command line must still be that run's) are signalled. The binary is copied to target/campaign/ so that rebuilding the crate while the
# runs go on does not touch it; `start` records the commit it was built from in the run's log.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=runs/third2010
WARM=10
MEASURE=300
ORIGINS=3 # s between time origins (the spacing the 30 s runs began with)
BIN=target/campaign/reproduce_third2010
# The runs advance with the scheme their checkpoints began with: the code of this commit,
# the last before 2026-12-17's fix of the spring carried over a rebuild that swaps a pair's
# particles (it kept +s instead of −s). Every campaign segment so far ran code with its
# bits; the current tree's would continue the checkpoints with other physics.
CAMPAIGN_COMMIT=ec82473
SRC=target/campaign-src
RUNS="capped:1 periodic:1 periodic:2 periodic:3"

label() { echo "${1}_seed${2}"; }
pidfile() { echo "$ROOT/$(label "$1" "$2").pid"; }
# Alive: the pid in the file is a process of this campaign's binary running this very run
# (a pid reused by another process after the run ended is never taken for it, nor signalled).
alive() { # pidfile
    local pid
    [[ -f $1 ]] && pid=$(cat "$1") && [[ $pid =~ ^[0-9]+$ ]] || return 1
    local cmd
    cmd=$(tr '\0' ' ' <"/proc/$pid/cmdline" 2>/dev/null) || return 1
    local l
    l=$(basename "$1" .pid)
    [[ $cmd == *reproduce_third2010* && $cmd == *"--only ${l%_seed*} --seeds ${l##*_seed} "* ]]
}
# A run appends to its log through the file descriptor it was started with. If the log was
# replaced meanwhile (a `git checkout` or `git stash` of runs/ while the runs go on), that
# descriptor points to the old, deleted file and the lines written since are not in the tree:
# copy the run's view of its log back (through a temporary file and a rename).
log_replaced() { [[ $(readlink "/proc/$1/fd/1" 2>/dev/null) == *" (deleted)" ]]; } # pid
recover_log() { # pid log
    if log_replaced "$1"; then
        if cat "/proc/$1/fd/1" >"$2.tmp" && mv -f "$2.tmp" "$2"; then
            echo "$2: recovered from the run's open file (the log in the tree had been replaced)"
        else
            rm -f "$2.tmp"
            echo "$2: the log in the tree was replaced and could not be recovered" >&2
        fi
    fi
}

build() { # the campaign's binary, from CAMPAIGN_COMMIT in a worktree of its own
    [[ -d $SRC ]] || git worktree add --detach "$SRC" "$CAMPAIGN_COMMIT"
    git -C "$SRC" checkout -q --detach "$CAMPAIGN_COMMIT"
    (cd "$SRC" && CARGO_TARGET_DIR="$PWD/../campaign-target" cargo build --release --example reproduce_third2010)
    mkdir -p target/campaign
    cp -f target/campaign-target/release/examples/reproduce_third2010 "$BIN.new"
    mv -f "$BIN.new" "$BIN"
}

# Cost of one run from its log: each "start" line begins a segment; a segment resumed at
# "t = X s" (or from the lattice, t = 0, if it names no checkpoint) and, when started with
# --log, reports its wall and CPU seconds so far at every checkpoint. The simulated seconds
# of the unlogged (older) segments are costed at the logged segments' CPU rate. The cost of
# the simulated seconds, then: CPU spent after a segment's last checkpoint, or in segments
# whose progress was lost, is not counted.
cost() { # label log
    awk -v l="$1" '
        function close_segment() {
            if (!started) return
            if (!resumed && first == "") first = 0
            if (logged) { lsim += last - res; lwall += w; lcpu += c }
            logged = 0; w = 0; c = 0; res = last
        }
        /^# [^ ]+ start[ ,]/ { close_segment(); started = 1; resumed = 0; next }
        / resumed from .* at t = / {
            for (i = 1; i <= NF; i++) if ($i == "=") x = $(i + 1)
            res = x + 0; last = res; resumed = 1; if (first == "") first = res
        }
        /: t = [0-9.]+ \/ / {
            for (i = 1; i <= NF; i++) if ($i == "=") { last = $(i + 1) + 0; break }
            if ($0 ~ / s CPU so far/) {
                for (i = 1; i <= NF; i++) { if ($i == "wall") w = $(i - 2); if ($i == "CPU") c = $(i - 2) }
                logged = 1
            }
        }
        END {
            close_segment()
            if (first == "") exit
            total = last - first
            line = sprintf("%s cost: %.2f simulated s in this log (t = %.2f to %.2f s)", l, total, first, last)
            if (lsim > 0) {
                rate = lcpu / lsim
                un = total - lsim
                line = line sprintf("; logged segments (--log): %.2f simulated s, %.2f h wall, %.2f core-hours (%.1f CPU-s per simulated s)", lsim, lwall / 3600, lcpu / 3600, rate)
                if (un > 0) line = line sprintf("; the other %.2f simulated s unlogged, %.2f core-hours at that rate", un, un * rate / 3600)
                line = line sprintf("; in all about %.2f core-hours for these simulated seconds (progress lost between checkpoints not counted); alone on a core a run of %d s needs about %.1f h", (lcpu + un * rate) / 3600, '"$((WARM + MEASURE))"', '"$((WARM + MEASURE))"' * rate / 3600)
            }
            print line
        }' "$2"
}

args() { # ends seed threads
    echo --warm $WARM --measure $MEASURE --origin-every $ORIGINS --only "$1" --seeds "$2" \
        --threads "$3" --quiet --log --dir "$ROOT/$1"
}

# Simulated time of a run's checkpoint, s (framing in src/checkpoint.rs: 20 bytes, then the
# scene fingerprint with its u64 length, the step u64 and the time f64), or "none".
ckpt_time() { # ends seed
    local ck
    ck="$ROOT/$1/$(label "$1" "$2")/run.ckpt"
    python3 -c "import struct,sys; b=open(sys.argv[1],'rb').read(4096); n=struct.unpack_from('<Q',b,20)[0]; print('%.2f' % struct.unpack_from('<d',b,28+n+8)[0])" "$ck" 2>/dev/null || echo none
}
# A run whose checkpoint has reached warm-up + measurement.
complete() { # ends seed
    local t
    t=$(ckpt_time "$1" "$2")
    [[ $t != none ]] && python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) >= float(sys.argv[2]) - 1e-6 else 1)" "$t" "$((WARM + MEASURE))"
}
# How many runs are not complete.
unfinished() {
    local n=0 r
    for r in $RUNS; do complete "${r%:*}" "${r#*:}" || n=$((n + 1)); done
    echo $n
}

case "${1:-status}" in
build)
    build
    ;;
start)
    build
    # One thread per run while several are unfinished; the last one alone takes every core
    # (its bits do not depend on the thread count). A run started with one thread keeps it:
    # `stop` and `start` again give it the cores once the others are done.
    threads=1
    if [[ $(unfinished) -le 1 ]]; then threads=$(nproc); fi
    for r in $RUNS; do
        e=${r%:*} s=${r#*:} pf=$(pidfile "$e" "$s")
        if alive "$pf"; then echo "$(label "$e" "$s"): running (pid $(cat "$pf"))"; continue; fi
        if complete "$e" "$s"; then
            echo "$(label "$e" "$s"): complete (t = $(ckpt_time "$e" "$s") s), not restarted"
            continue
        fi
        log="$ROOT/$(label "$e" "$s").log"
        echo "# $(date -u +%FT%TZ) start, binary built at commit $(git -C "$SRC" describe --always --dirty) (campaign scheme; tree at $(git describe --always --dirty)): $BIN $(args "$e" "$s" "$threads")" >>"$log"
        # shellcheck disable=SC2046
        nohup nice -n 19 "$BIN" $(args "$e" "$s" "$threads") >>"$log" 2>&1 </dev/null &
        echo $! >"$pf.tmp" && mv -f "$pf.tmp" "$pf"
        echo "$(label "$e" "$s"): started (pid $!), log $log"
    done
    ;;
status)
    for r in $RUNS; do
        e=${r%:*} s=${r#*:} pf=$(pidfile "$e" "$s") l=$(label "$e" "$s")
        state=stopped
        alive "$pf" && state="running (pid $(cat "$pf"))"
        if alive "$pf" && log_replaced "$(cat "$pf")"; then
            state="$state, log replaced in the tree (stop recovers it)"
        fi
        ck="$ROOT/$e/$l/run.ckpt"
        t=$(ckpt_time "$e" "$s")
        echo "$l: $state; checkpoint at t = $t s of $((WARM + MEASURE)) s, saved $(date -u -r "$ck" +%FT%TZ 2>/dev/null || echo never)"
        if [[ -f $ROOT/$l.log ]]; then cost "$l" "$ROOT/$l.log"; fi
    done
    ;;
report)
    # The report comes from the current build (its analysis may be newer than the runs'
    # binary; restoring and reporting advances nothing, so the bits of the runs do not
    # depend on it).
    cargo build --release --example reproduce_third2010
    out=out/campaign-report
    rm -rf "$out"
    mkdir -p "$out"
    for r in $RUNS; do
        e=${r%:*} s=${r#*:}
        ln -sfn "$PWD/$ROOT/$e/$(label "$e" "$s")" "$out/"
    done
    target/release/examples/reproduce_third2010 --warm $WARM --measure $MEASURE --origin-every $ORIGINS \
        --seeds 1,2,3 --quiet --dir "$out" --report-only
    # Which scheme advanced the runs (the analysis above is the current tree's).
    {
        cat "$out/results.txt"
        echo "runs advanced by the binary of commit $CAMPAIGN_COMMIT: the scheme the checkpoints began with, whose"
        echo "neighbour rebuild carried a pair's spring over unchanged when it swapped the pair's particles (fixed since;"
        echo "about 0.15 % of the carried pairs per rebuild of this drum)"
        # Wall and CPU time of each run on this machine, from its log.
        for r in $RUNS; do
            e=${r%:*} s=${r#*:} l=$(label "$e" "$s")
            if [[ -f $ROOT/$l.log ]]; then cost "$l" "$ROOT/$l.log"; fi
        done
        echo "(the first 40 s of capped_seed1, periodic_seed1 and periodic_seed2 are the 30 s runs: $ROOT/capped.log and periodic.log, with wall time only)"
    } >"$out/results.txt.tmp" && mv -f "$out/results.txt.tmp" "$out/results.txt"
    # The published report (docs/figures/reproduction_*) is replaced only by a complete one:
    # every run at the full measurement (the report's second line says "complete").
    if [[ $(sed -n 2p "$out/results.txt") == complete:* ]]; then
        # Every file copied beside its target first, then all renamed: a failed copy leaves
        # the published set as it was.
        names=()
        stage() { # source, name in docs/figures
            cp -f "$1" "docs/figures/$2.tmp" && names+=("$2")
        }
        stage "$out/results.txt" reproduction_results.txt
        stage "$out/drift_increments.csv" reproduction_drift_increments.csv
        for f in "$out"/fig*.svg; do stage "$f" "reproduction_$(basename "$f")"; done
        for r in $RUNS; do
            l=$(label "${r%:*}" "${r#*:}")
            stage "$out/$l/series.csv" "reproduction_$l.csv"
        done
        for n in "${names[@]}"; do mv -f "docs/figures/$n.tmp" "docs/figures/$n"; done
        echo "complete: published to docs/figures/reproduction_*"
    else
        echo "interim: docs/figures/reproduction_* left as they are (published once every run has measured $MEASURE s)"
    fi
    ;;
pause | cont | stop)
    sig=STOP
    [[ $1 == cont ]] && sig=CONT
    [[ $1 == stop ]] && sig=TERM
    for r in $RUNS; do
        e=${r%:*} s=${r#*:} pf=$(pidfile "$e" "$s")
        if alive "$pf"; then
            if [[ $sig == TERM ]]; then recover_log "$(cat "$pf")" "$ROOT/$(label "$e" "$s").log"; fi
            # A run that ended since the check is not an error; the others still get theirs.
            if kill -s "$sig" "$(cat "$pf")" 2>/dev/null; then
                if [[ $sig == TERM ]]; then kill -s CONT "$(cat "$pf")" 2>/dev/null || true; fi
                echo "$(label "$e" "$s"): SIG$sig sent to $(cat "$pf")"
            else
                echo "$(label "$e" "$s"): had ended"
            fi
            if [[ $sig == TERM ]]; then rm -f "$pf"; fi
        fi
    done
    ;;
*)
    echo "usage: $0 build|start|status|report|pause|cont|stop" >&2
    exit 2
    ;;
esac
