#!/usr/bin/env bash
# Cost per particle-step against drum size (issue 19, part 0): `throughput --scale F` for each
# F in SCALES, alternating, REPS times, on THREADS threads, each from the same settled bed.
#
#   REPS=3 THREADS=2 SCALES="1 32" WARM=12000 STEPS=3000 scripts/bench_scale.sh
#
# An entry F:SKIN of SCALES runs that size with the neighbour skin SKIN (m; default 3e-4,
# the reference scene's), e.g. SCALES="1 32 32:6e-4".
# Each size's warm-up (WARM untimed steps from the lattice) runs once and is kept as a
# checkpoint in target/bench_scale/ (`--warm-checkpoint`); every timed run restores it, so the
# timed steps start from the same bits as a run that did its own warm-up (the run is
# deterministic: compare the state hashes), and a repetition costs only its STEPS steps.
# Prints each run's rate and peak RSS in the timed steps, then per repetition the cost per
# particle-step of each size relative to the first size's, and the medians.
# Pause other work on the machine first (the reproduction: scripts/campaign.sh pause).
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-3}
THREADS=${THREADS:-2}
SCALES=${SCALES:-"1 32"}
WARM=${WARM:-12000}
STEPS=${STEPS:-3000}
# shellcheck source=scripts/bench_lib.sh
source scripts/bench_lib.sh
require_count REPS WARM STEPS
[[ $THREADS =~ ^[0-9]+$ ]] || { echo "THREADS must be a whole number (0: every core), got '$THREADS'" >&2; exit 2; }
[[ -n ${SCALES// /} ]] || { echo "SCALES is empty" >&2; exit 2; }
bench_binary
scale() { echo "${1%%:*}"; }
skin() { if [[ $1 == *:* ]]; then echo "${1#*:}"; else echo 3e-4; fi; }
ckpt() { warm_ckpt "$(scale "$1")" "$(skin "$1")" "$WARM"; }
for f in $SCALES; do
    if [[ ! -f $(ckpt "$f") ]]; then
        echo "# warm-up of F = $f ($WARM steps, untimed), saved to $(ckpt "$f")"
        "$BIN" --threads "$THREADS" --scale "$(scale "$f")" --skin "$(skin "$f")" --warm "$WARM" --steps 1 \
            --warm-checkpoint "$(ckpt "$f")" >/dev/null
    fi
done
declare -A RATE
for rep in $(seq 1 "$REPS"); do
    for f in $SCALES; do
        out=$("$BIN" --threads "$THREADS" --scale "$(scale "$f")" --skin "$(skin "$f")" --warm "$WARM" \
            --steps "$STEPS" --hash --warm-checkpoint "$(ckpt "$f")")
        rate=$(awk '/particle-steps\/s$/ {print $1}' <<<"$out")
        n=$(sed -n 's/^scene: \([0-9]*\) particles.*/\1/p' <<<"$out")
        rss=$(sed -n 's/.* in the warm-up, \([0-9n/a]*\) in the timed steps/\1/p' <<<"$out")
        held=$(sed -n 's/^memory: \([0-9]*\) B\/particle held.*/\1/p' <<<"$out")
        reb=$(sed -n 's/^neighbour rebuilds per 1000 steps: //p' <<<"$out")
        hash=$(sed -n 's/^state hash //p' <<<"$out")
        RATE[$rep,$f]=$rate
        echo "rep $rep F $f: $n particles, $rate particle-steps/s, $reb rebuilds/1000 steps, held $held B/particle, peak RSS in the timed steps $rss B/particle, hash $hash"
    done
done
first=${SCALES%% *}
for f in $SCALES; do
    [[ $f == "$first" ]] && continue
    ratios=()
    for rep in $(seq 1 "$REPS"); do
        ratios+=("$(awk -v a="${RATE[$rep,$first]}" -v b="${RATE[$rep,$f]}" 'BEGIN {printf "%.3f", a / b}')")
    done
    med=$(printf '%s\n' "${ratios[@]}" | sort -g | awk '{x[NR]=$1} END {print (NR%2) ? x[(NR+1)/2] : (x[NR/2]+x[NR/2+1])/2}')
    echo "cost per particle-step of F = $f relative to F = $first, pair by pair: ${ratios[*]}; median $med"
done
for f in $SCALES; do
    rates=()
    for rep in $(seq 1 "$REPS"); do rates+=("${RATE[$rep,$f]}"); done
    med=$(printf '%s\n' "${rates[@]}" | sort -g | awk '{x[NR]=$1} END {print (NR%2) ? x[(NR+1)/2] : (x[NR/2]+x[NR/2+1])/2}')
    echo "F = $f: ${rates[*]} particle-steps/s, median $med"
done
