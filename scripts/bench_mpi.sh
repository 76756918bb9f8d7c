#!/usr/bin/env bash
# Ranks against threads against LIGGGHTS, side by side in one run on this machine
# (docs/scaling.md):
#
#   scripts/bench_mpi.sh              # REPS=3 alternating repetitions, STEPS=10000
#   REPS=1 STEPS=3000 LONG=0 scripts/bench_mpi.sh
#
# 1. The reference drum from the peers' spun-up state (peers/data/state_spun_pbc.data), 2000
#    untimed steps then STEPS timed: LIGGGHTS 3.8.0 on 2 ranks (its fastest setting, the deck
#    of scripts/bench_vs_liggghts.sh), drumdem on 2 threads (default build), drumdem on 2
#    ranks of 1 thread (`--features mpi`, mpirun). The state hashes of the two drumdem runs
#    are printed: they must be equal.
# 2. With LONG=1 (the default): a drum ten times longer (1.52 m, 112 200 particles, from the
#    lattice, LONG_WARM untimed steps then LONG_STEPS timed) on 1 and 2 ranks: cost per
#    particle-step, ghosts per slab, halo bytes per step, time in the exchanges.
#
# Needs liggghts, mpirun and the mpi feature's packages:
#   apt-get install -y --no-install-recommends liggghts libopenmpi-dev openmpi-bin libclang-dev
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-3}
STEPS=${STEPS:-10000}
LONG=${LONG:-1}
[[ $LONG == 0 || $LONG == 1 ]] || { echo "LONG must be 0 or 1, got '$LONG'" >&2; exit 2; }
LONG_WARM=${LONG_WARM:-3000}
LONG_STEPS=${LONG_STEPS:-3000}
N=11220
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
MPIRUN=(mpirun --oversubscribe --bind-to none)
# shellcheck source=scripts/bench_lib.sh
source scripts/bench_lib.sh
require_count REPS STEPS LONG_WARM LONG_STEPS
temp_work
cp -r peers/. "$work/"
chmod -R u+w "$work"
state="$work/data/state_spun_pbc.data"
cargo build --release --example throughput >/dev/null 2>&1
cp target/release/examples/throughput "$work/tp_threads"
cargo build --release --features mpi --example throughput >/dev/null 2>&1
cp target/release/examples/throughput "$work/tp_mpi"

liggghts_rate() { # $1 = ranks
  (cd "$work/liggghts" && "${MPIRUN[@]}" -np "$1" liggghts -in in.drum -var pz "$1" -var nwarm 2000 \
      -var nrun "$STEPS" -var thermo 2000 -var ends pbc -var mesh primitive -var init ../data/state_spun_pbc.data \
      -var out "$work/last" -log "$work/lg_$1.log" >/dev/null 2>&1)
  local loop
  loop=$(grep "Loop time" "$work/lg_$1.log" | tail -1 | awk '{print $4}')
  python3 -c "print(f'{$N*$STEPS/$loop:.4e}')"
}
rate() { awk '/particle-steps\/s/ {print $1}' "$1"; }
median() { python3 -c "import sys,statistics; print(f'{statistics.median(float(x) for x in sys.argv[1:]):.4e}')" "$@"; }

declare -A R
for rep in $(seq "$REPS"); do
  R[lg]="${R[lg]:-} $(liggghts_rate 2)"
  "$work/tp_threads" --threads 2 --steps "$STEPS" --warm 2000 --state "$state" --hash >"$work/thr.txt"
  R[thr]="${R[thr]:-} $(rate "$work/thr.txt")"
  "${MPIRUN[@]}" -np 2 "$work/tp_mpi" --threads 1 --steps "$STEPS" --warm 2000 --state "$state" --hash >"$work/rk.txt"
  R[rk]="${R[rk]:-} $(rate "$work/rk.txt")"
  h_thr=$(grep 'state hash' "$work/thr.txt" | awk '{print $3}')
  h_rk=$(grep 'state hash' "$work/rk.txt" | awk '{print $3}')
  echo "rep $rep: hashes $h_thr (2 threads) $h_rk (2 ranks)"
  if [ -z "$h_thr" ] || [ "$h_thr" != "$h_rk" ]; then
    echo "the state hashes of 2 threads and 2 ranks differ: the ranks did not reproduce one process" >&2
    exit 1
  fi
  grep '^rank' "$work/rk.txt" | sed 's/^/  /'
done
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "reference drum, $N particles, periodic, $STEPS timed steps"
echo "| code | layout | particle-steps/s (runs) | median | / LIGGGHTS 2 ranks |"
echo "|---|---|---|---|---|"
lg=$(median ${R[lg]})
for k in lg thr rk; do
  m=$(median ${R[$k]})
  case $k in lg) name="LIGGGHTS 3.8.0 primitive" lay="2 ranks";; thr) name=drumdem lay="2 threads";; rk) name="drumdem --features mpi" lay="2 ranks x 1 thread";; esac
  echo "| $name | $lay | ${R[$k]} | $m | $(python3 -c "print(f'{$m/$lg:.2f}')") |"
done
if [ "$LONG" = 1 ]; then
  echo "long drum: --long 10 (1.52 m, 112 200 particles), $LONG_WARM untimed + $LONG_STEPS timed steps from the lattice"
  "$work/tp_threads" --threads 1 --long 10 --warm "$LONG_WARM" --steps "$LONG_STEPS" --hash >"$work/l1.txt"
  "${MPIRUN[@]}" -np 2 "$work/tp_mpi" --threads 1 --long 10 --warm "$LONG_WARM" --steps "$LONG_STEPS" --hash >"$work/l2.txt"
  echo "1 rank:  $(rate "$work/l1.txt") particle-steps/s, $(grep 'state hash' "$work/l1.txt")"
  echo "2 ranks: $(rate "$work/l2.txt") particle-steps/s, $(grep 'state hash' "$work/l2.txt")"
  grep -E '^rank|rebuilds per' "$work/l2.txt" | sed 's/^/  /'
fi
