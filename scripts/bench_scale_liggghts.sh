#!/usr/bin/env bash
# drumdem against LIGGGHTS 3.8.0 on a scaled drum (issue 19, part 0): both start from the same
# settled bed of F × 11 220 particles, run WARM untimed steps (to rebuild contact history, as
# scripts/bench_vs_liggghts.sh does) and time STEPS, alternating, REPS times.
#
#   F=16 RANKS=2 REPS=1 WARM=2000 STEPS=3000 scripts/bench_scale_liggghts.sh
#
# The bed is drumdem's lattice after SETTLE (12 000) untimed steps in the drum scaled by
# F^(1/3) (`throughput --scale F`, kept in target/bench_scale/ like scripts/bench_scale.sh),
# written as a LAMMPS data file (`--write-data`); each atom gets the LIGGGHTS size-bin type of
# peers/scripts/params.py. LIGGGHTS runs peers/liggghts/in.drum with the primitive cylinder
# (its fastest setting) of the scaled radius, periodic ends, RANKS ranks along z; drumdem
# runs RANKS threads. Pause other work on the machine first (scripts/campaign.sh pause).
set -euo pipefail
cd "$(dirname "$0")/.."
F=${F:-16}
RANKS=${RANKS:-2}
REPS=${REPS:-1}
WARM=${WARM:-2000}
STEPS=${STEPS:-3000}
SETTLE=${SETTLE:-12000}
# shellcheck source=scripts/bench_lib.sh
source scripts/bench_lib.sh
require_liggghts
require_count RANKS REPS WARM STEPS SETTLE
bench_binary
temp_work
cp -r peers/. "$work/"
chmod -R u+w "$work"
data="$work/data/state_F${F}.data"
"$BIN" --threads "$RANKS" --scale "$F" --warm "$SETTLE" --steps 1 \
    --warm-checkpoint "$(warm_ckpt "$F" 3e-4 "$SETTLE")" --write-data "$data.raw" >/dev/null
# The LIGGGHTS deck's types: size bins 1..10 (peers/scripts/params.py), 12 types in all; the
# scene's density exactly (the file's is mass over volume, which can differ in the last bit).
python3 - "$data.raw" "$data" <<'EOF'
import sys
sys.path.insert(0, "peers/scripts")
from params import NTYPES, RHO, bin_of
src, dst = sys.argv[1], sys.argv[2]
out, section = [], None
for line in open(src):
    words = line.split()
    if line.strip().endswith("atom types"):
        line = f"{NTYPES} atom types\n"
    elif words and words[0][0].isalpha():
        section = words[0]
    elif section == "Atoms" and len(words) == 7:
        words[1] = str(bin_of(float(words[2])) + 1)
        words[3] = repr(float(RHO))
        line = " ".join(words) + "\n"
    out.append(line)
open(dst, "w").writelines(out)
EOF
# The scaled drum: radius and length from the data file's box; the primitive wall's shear
# rate as peers/liggghts/mesh_primitive.in explains (w = omega R / (R - r_nominal)).
read -r R L < <(awk '/xlo xhi/ {r = $2} /zlo zhi/ {l = $2} END {print r, l}' "$data")
W=$(python3 -c "import math; R=$R; print(f'{2*math.pi*10/60*R/(R-1.5e-3):.10f}')")
sed -e "s/zcylinder 0.05 /zcylinder $R /" -e "s/shear x [0-9.]*/shear x $W/" \
    peers/liggghts/mesh_primitive.in >"$work/liggghts/mesh_primitive.in"
N=$(awk '/ atoms$/ {print $1; exit}' "$data")
echo "F = $F: $N particles, R = $R m, L = $L m, wall shear rate $W rad/s; $WARM untimed + $STEPS timed steps"
liggghts_rate() {
    local launch=(liggghts)
    [[ $RANKS -gt 1 ]] && launch=(mpirun --allow-run-as-root -np "$RANKS" liggghts)
    (cd "$work/liggghts" && "${launch[@]}" -in in.drum -var pz "$RANKS" -var nwarm "$WARM" -var nrun "$STEPS" \
        -var thermo 1000 -var ends pbc -var mesh primitive -var init "$data" \
        -var out "$work/last" -log "$work/lg.log" >/dev/null 2>&1)
    local loop
    loop=$(grep "Loop time" "$work/lg.log" | tail -1 | awk '{print $4}')
    python3 -c "print(f'{$N*$STEPS/$loop:.4e}')"
}
drumdem_rate() {
    "$BIN" --threads "$RANKS" --scale "$F" --state "$data" --warm "$WARM" --steps "$STEPS" |
        awk '/particle-steps\/s$/ {print $1}'
}
for rep in $(seq 1 "$REPS"); do
    lg=$(liggghts_rate)
    dd=$(drumdem_rate)
    echo "rep $rep: LIGGGHTS $RANKS ranks $lg, drumdem $RANKS threads $dd particle-steps/s, drumdem / LIGGGHTS $(python3 -c "print(f'{$dd/$lg:.2f}')")"
done
