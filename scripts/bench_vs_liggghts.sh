#!/usr/bin/env bash
# Side-by-side throughput on the reference drum: LIGGGHTS 3.8.0 (the fastest peer setting,
# exact primitive cylinder, periodic ends) and drumdem, on this machine, in this session.
#
#   scripts/bench_vs_liggghts.sh            # 1 and 2 processes/threads, REPS=3 repetitions each
#   REPS=1 STEPS=5000 scripts/bench_vs_liggghts.sh
#   BASELINE=path/to/throughput scripts/bench_vs_liggghts.sh   # also an older build, same run
#   LAW=hertz scripts/bench_vs_liggghts.sh  # Hertz–Mindlin: peers/liggghts/in.drum_hertz against
#                                           # throughput --law hertz (the same materials)
#
# Both codes start from the same spun-up state (peers/data/state_spun_pbc.data, shipped in the repository), run
# 2000 untimed steps, then time STEPS steps (default 10000). LIGGGHTS's figure is its own
# "Loop time" of the timed run; drumdem's is printed by examples/throughput.rs, built twice:
# as the repository builds it (.cargo/config.toml: target-cpu=native) and portable
# (target-cpu=x86-64, in target/portable), which gives the same bits.
# Needs liggghts and mpirun (apt-get install -y --no-install-recommends liggghts).
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-3}
STEPS=${STEPS:-10000}
PEERS=${PEERS:-peers}
LAW=${LAW:-linear}
case "$LAW" in
  linear) DECK=in.drum ;;
  hertz) DECK=in.drum_hertz ;;
  *) echo "LAW must be linear or hertz, got $LAW" >&2; exit 2 ;;
esac
N=11220
if ! command -v liggghts >/dev/null; then
  echo "liggghts not found: apt-get install -y --no-install-recommends liggghts" >&2
  exit 1
fi
# shellcheck source=scripts/bench_lib.sh
source scripts/bench_lib.sh
require_count REPS STEPS
temp_work
cp -r "$PEERS"/. "$work/"
chmod -R u+w "$work"
state="$work/data/state_spun_pbc.data"
cargo build --release --example throughput >/dev/null 2>&1
RUSTFLAGS="-C target-cpu=x86-64" CARGO_TARGET_DIR=target/portable cargo build --release --example throughput >/dev/null 2>&1

liggghts_rate() { # $1 = ranks
  local launch=(liggghts)
  [ "$1" -gt 1 ] && launch=(mpirun --allow-run-as-root -np "$1" liggghts)
  (cd "$work/liggghts" && "${launch[@]}" -in "$DECK" -var pz "$1" -var nwarm 2000 -var nrun "$STEPS" \
      -var thermo 2000 -var ends pbc -var mesh primitive -var init ../data/state_spun_pbc.data \
      -var out "$work/last" -log "$work/lg_$1.log" >/dev/null 2>&1)
  local loop
  loop=$(grep "Loop time" "$work/lg_$1.log" | tail -1 | awk '{print $4}')
  python3 -c "print(f'{$N*$STEPS/$loop:.4e}')"
}
drumdem_rate() { # $1 = threads, $2 = target dir
  "./$2/release/examples/throughput" --law "$LAW" --threads "$1" --steps "$STEPS" --warm 2000 --state "$state" \
    | awk '/particle-steps\/s/ {print $1}'
}
median() { python3 -c "import sys,statistics; print(f'{statistics.median(float(x) for x in sys.argv[1:]):.4e}')" "$@"; }

declare -A R
for rep in $(seq "$REPS"); do
  for p in 1 2; do
    R[lg_$p]="${R[lg_$p]:-} $(liggghts_rate $p)"
    R[dd_$p]="${R[dd_$p]:-} $(drumdem_rate $p target)"
    R[dp_$p]="${R[dp_$p]:-} $(drumdem_rate $p target/portable)"
    if [ -n "${BASELINE:-}" ]; then
      # The baseline runs the same law (an older build without --law knows only the linear one).
      law_arg=()
      [ "$LAW" != linear ] && law_arg=(--law "$LAW")
      R[db_$p]="${R[db_$p]:-} $("$BASELINE" ${BASELINE_ARGS:-} "${law_arg[@]}" --threads "$p" --steps "$STEPS" --warm 2000 --state "$state" \
        | awk '/particle-steps\/s/ {print $1}')"
    fi
  done
done
echo "law: $LAW (LIGGGHTS deck $DECK)"
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "| code | processes/threads | particle-steps/s (runs) | median | drumdem / LIGGGHTS |"
echo "|---|---|---|---|---|"
for p in 1 2; do
  lg=$(median ${R[lg_$p]}); dd=$(median ${R[dd_$p]}); dp=$(median ${R[dp_$p]})
  echo "| LIGGGHTS 3.8.0 primitive, pbc | $p | ${R[lg_$p]} | $lg | |"
  echo "| drumdem (target-cpu=native) | $p | ${R[dd_$p]} | $dd | $(python3 -c "print(f'{$dd/$lg:.2f}')") |"
  echo "| drumdem (portable x86-64) | $p | ${R[dp_$p]} | $dp | $(python3 -c "print(f'{$dp/$lg:.2f}')") |"
  if [ -n "${BASELINE:-}" ]; then
    db=$(median ${R[db_$p]})
    echo "| baseline $BASELINE | $p | ${R[db_$p]} | $db | $(python3 -c "print(f'{$db/$lg:.2f}')") |"
    echo "drumdem native / baseline, $p: $(python3 -c "print(f'{$dd/$db:.3f}')")"
  fi
done
lg1=$(median ${R[lg_1]}); dd1=$(median ${R[dd_1]}); dd2=$(median ${R[dd_2]})
echo "drumdem 2 threads / 1 thread: $(python3 -c "print(f'{$dd2/$dd1:.2f}')")"
