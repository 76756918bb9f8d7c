#!/usr/bin/env bash
# Side-by-side throughput of the reference drum with its shell as an STL mesh: LIGGGHTS 3.8.0
# (`fix mesh/surface` + `fix move/mesh rotate`, peers/liggghts/mesh_movemesh.in) and drumdem
# (examples/mesh_drum.rs --bench: `Meshed<DrumEnds<Periodic>>` turning with the shell), both
# reading the same STL file (peers/scripts/gen_stl.py: 240 facets around × 16 along, 7 680
# triangles), and both codes' exact cylinders beside them (LIGGGHTS' primitive zcylinder,
# drumdem's Drum), on this machine, in this run.
#
#   scripts/bench_mesh_vs_liggghts.sh              # 1 and 2 processes/threads, REPS=3 each
#   REPS=1 STEPS=3000 scripts/bench_mesh_vs_liggghts.sh
#
# Both start from the same spun-up state (peers/data/state_spun_pbc.data), run 2000 untimed
# steps, then time STEPS steps (default 10000). LIGGGHTS's figure is its "Loop time";
# drumdem's is printed by mesh_drum --bench (native build). Needs liggghts, mpirun, python3.
set -euo pipefail
cd "$(dirname "$0")/.."
REPS=${REPS:-3}
STEPS=${STEPS:-10000}
N=11220
# shellcheck source=scripts/bench_lib.sh
source scripts/bench_lib.sh
require_liggghts
require_count REPS STEPS
temp_work
cp -r peers/. "$work/"
chmod -R u+w "$work"
python3 "$work/scripts/gen_stl.py" 240 16 >/dev/null
stl="$work/data/drum_wall_240_16.stl"
state="$work/data/state_spun_pbc.data"
cargo build --release --example mesh_drum >/dev/null 2>&1
bin="$work/mesh_drum"
cp target/release/examples/mesh_drum "$bin"

liggghts_rate() { # $1 = ranks, $2 = movemesh | primitive
  local launch=(liggghts)
  [ "$1" -gt 1 ] && launch=(mpirun --allow-run-as-root -np "$1" liggghts)
  (cd "$work/liggghts" && "${launch[@]}" -in in.drum -var pz "$1" -var nwarm 2000 -var nrun "$STEPS" \
      -var thermo 2000 -var ends pbc -var mesh "$2" -var stl "$stl" -var init ../data/state_spun_pbc.data \
      -var out "$work/last" -log "$work/lg_$1_$2.log" >/dev/null 2>&1)
  local loop
  loop=$(grep "Loop time" "$work/lg_$1_$2.log" | tail -1 | awk '{print $4}')
  python3 -c "print(f'{$N*$STEPS/$loop:.4e}')"
}
drumdem_rate() { # $1 = threads, $2 = exact | mesh
  "$bin" --bench "$STEPS" --shells "$2" --threads "$1" --state "$state" --stl "$stl" \
    | awk -F'|' '/^\| (exact|mesh)/ {gsub(/ /, "", $3); print $3}'
}
median() { python3 -c "import sys,statistics; print(f'{statistics.median(float(x) for x in sys.argv[1:]):.4e}')" "$@"; }
ratio() { python3 -c "print(f'{$1/$2:.2f}')"; }

declare -A R
for rep in $(seq "$REPS"); do
  for p in 1 2; do
    R[lm_$p]="${R[lm_$p]:-} $(liggghts_rate $p movemesh)"
    R[dm_$p]="${R[dm_$p]:-} $(drumdem_rate $p mesh)"
    R[lp_$p]="${R[lp_$p]:-} $(liggghts_rate $p primitive)"
    R[de_$p]="${R[de_$p]:-} $(drumdem_rate $p exact)"
  done
done
echo "machine: $(nproc) cores, $(grep -m1 'model name' /proc/cpuinfo | cut -d: -f2 | xargs)"
echo "mesh: $(grep -c 'facet normal' "$stl") triangles ($stl, from peers/scripts/gen_stl.py 240 16)"
echo "| code, shell | processes/threads | particle-steps/s (runs) | median |"
echo "|---|---|---|---|"
for p in 1 2; do
  lm=$(median ${R[lm_$p]}); dm=$(median ${R[dm_$p]}); lp=$(median ${R[lp_$p]}); de=$(median ${R[de_$p]})
  echo "| LIGGGHTS 3.8.0, STL mesh + move/mesh | $p | ${R[lm_$p]} | $lm |"
  echo "| drumdem, the same STL turning with the shell | $p | ${R[dm_$p]} | $dm |"
  echo "| LIGGGHTS 3.8.0, primitive zcylinder | $p | ${R[lp_$p]} | $lp |"
  echo "| drumdem, exact cylinder | $p | ${R[de_$p]} | $de |"
  echo "$p: drumdem mesh / LIGGGHTS mesh $(ratio "$dm" "$lm"); mesh cost over the exact shell: drumdem $(ratio "$de" "$dm"), LIGGGHTS $(ratio "$lp" "$lm")"
done
