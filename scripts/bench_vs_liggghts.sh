#!/usr/bin/env bash
# Side-by-side throughput on the reference drum: LIGGGHTS 3.8.0 (the fastest peer setting,
# exact primitive cylinder, periodic ends) and drumdem, on this machine, in this session.
#
#   scripts/bench_vs_liggghts.sh            # 1 and 2 processes/threads, REPS=3 repetitions each
#   REPS=1 STEPS=5000 scripts/bench_vs_liggghts.sh
#   BASELINE=path/to/throughput scripts/bench_vs_liggghts.sh   # also an older build, same run
#   LAW=hertz scripts/bench_vs_liggghts.sh  # Hertz–Mindlin: peers/liggghts/in.drum_hertz against
#                                           # throughput --law hertz (the same materials)
#   LAMMPS=0 scripts/bench_vs_liggghts.sh   # without LAMMPS 2025 (run by default where `lmp` is found)
#
# Both codes start from the same spun-up state (peers/data/state_spun_pbc.data, shipped in the repository), run
# 2000 untimed steps, then time STEPS steps (default 10000). LIGGGHTS's figure is its own
# "Loop time" of the timed run; drumdem's is printed by examples/throughput.rs, built twice:
# as the repository builds it (.cargo/config.toml: target-cpu=native) and portable
# (target-cpu=x86-64, in target/portable), which gives the same bits.
# Needs liggghts and mpirun (apt-get install -y --no-install-recommends liggghts).
#
# LAMMPS 22 Jul 2025 runs beside them where `lmp` is on PATH (`pip install lammps`: GRANULAR
# and OPENMP; it needs MPICH's libmpi.so.12: apt-get install -y --no-install-recommends mpich,
# whose libmpich.so.12 this script links under that name, and whose mpiexec.mpich runs its
# ranks). Linear law: peers/lammps/in.drum with gran/hooke/history and with pair granular
# (1 and 2 ranks) and gran/hooke/history with OPENMP on 2 threads (-sf omp -pk omp 2); Hertz:
# pair granular hertz/material (peers/lammps/model_hertz.in), 1 and 2 ranks and OPENMP on 2.
# The last lines compare drumdem with the fastest peer at each count.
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
# shellcheck source=scripts/bench_lib.sh
source scripts/bench_lib.sh
require_liggghts
require_count REPS STEPS
temp_work
cp -r "$PEERS"/. "$work/"
chmod -R u+w "$work"
state="$work/data/state_spun_pbc.data"
cargo build --release --example throughput >/dev/null 2>&1
RUSTFLAGS="-C target-cpu=x86-64" CARGO_TARGET_DIR=target/portable cargo build --release --example throughput >/dev/null 2>&1

LMP_LIB=""
if [[ ${LAMMPS:-1} == 1 ]] && command -v lmp >/dev/null; then
  mpich=$(ls /usr/lib/x86_64-linux-gnu/libmpich.so.12 2>/dev/null || true)
  if [[ -n $mpich ]] && command -v mpiexec.mpich >/dev/null; then
    LMP_LIB="$work/mpilib"
    mkdir -p "$LMP_LIB"
    ln -s "$mpich" "$LMP_LIB/libmpi.so.12"
  else
    echo "note: lmp found but not MPICH (apt-get install -y --no-install-recommends mpich): no LAMMPS rows" >&2
  fi
fi
# LAMMPS runs: name, model, ranks, OPENMP threads (0: none).
if [[ $LAW == hertz ]]; then
  LMP_RUNS=("granular-hertz hertz 1 0" "granular-hertz hertz 2 0" "granular-hertz+omp hertz 1 2")
else
  LMP_RUNS=("gran/hooke/history hookehist 1 0" "gran/hooke/history hookehist 2 0" "granular granular 1 0"
    "granular granular 2 0" "gran/hooke/history+omp hookehist 1 2")
fi
lammps_rate() { # $1 = model, $2 = ranks, $3 = OPENMP threads
  local launch=(lmp) acc=()
  [ "$2" -gt 1 ] && launch=(mpiexec.mpich -np "$2" lmp)
  [ "$3" -gt 0 ] && acc=(-sf omp -pk omp "$3")
  (cd "$work/lammps" && LD_LIBRARY_PATH="$LMP_LIB${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" OMP_NUM_THREADS=$(( $3 > 0 ? $3 : 1 )) \
      "${launch[@]}" "${acc[@]}" -in in.drum -var pz "$2" -var model "$1" -var nwarm 2000 -var nrun "$STEPS" \
      -var thermo 2000 -var ends pbc -var init ../data/state_spun_pbc.data -var out "$work/lmp_last" \
      -log "$work/lmp_$1_$2_$3.log" >/dev/null 2>&1)
  local loop
  loop=$(grep "Loop time" "$work/lmp_$1_$2_$3.log" | tail -1 | awk '{print $4}')
  python3 -c "print(f'{$N*$STEPS/$loop:.4e}')"
}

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
    if [[ -n $LMP_LIB ]]; then
      for k in "${!LMP_RUNS[@]}"; do
        read -r name model ranks omp <<<"${LMP_RUNS[$k]}"
        (( ranks * (omp > 0 ? omp : 1) == p )) && R[lm_$k]="${R[lm_$k]:-} $(lammps_rate "$model" "$ranks" "$omp")"
      done
    fi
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
if [[ -n $LMP_LIB ]]; then
  for k in "${!LMP_RUNS[@]}"; do
    read -r name model ranks omp <<<"${LMP_RUNS[$k]}"
    p=$(( ranks * (omp > 0 ? omp : 1) ))
    lm=$(median ${R[lm_$k]})
    how="$ranks rank(s)"; (( omp > 0 )) && how="$ranks rank, $omp OpenMP threads"
    echo "| LAMMPS 2025 $name ($how) | $p | ${R[lm_$k]} | $lm | drumdem native / this: $(python3 -c "print(f'{$(median ${R[dd_$p]})/$lm:.2f}')"), portable: $(python3 -c "print(f'{$(median ${R[dp_$p]})/$lm:.2f}')") |"
  done
fi
for p in 1 2; do
  best=$(median ${R[lg_$p]}); who="LIGGGHTS 3.8.0"
  if [[ -n $LMP_LIB ]]; then
    for k in "${!LMP_RUNS[@]}"; do
      read -r name model ranks omp <<<"${LMP_RUNS[$k]}"
      (( ranks * (omp > 0 ? omp : 1) == p )) || continue
      lm=$(median ${R[lm_$k]})
      if python3 -c "import sys; sys.exit(0 if $lm > $best else 1)"; then best=$lm; who="LAMMPS 2025 $name"; fi
    done
  fi
  echo "fastest peer on $p: $who at $best; drumdem native / it: $(python3 -c "print(f'{$(median ${R[dd_$p]})/$best:.2f}')"), portable / it: $(python3 -c "print(f'{$(median ${R[dp_$p]})/$best:.2f}')")"
done
lg1=$(median ${R[lg_1]}); dd1=$(median ${R[dd_1]}); dd2=$(median ${R[dd_2]})
echo "drumdem 2 threads / 1 thread: $(python3 -c "print(f'{$dd2/$dd1:.2f}')")"
