#!/usr/bin/env bash
# The cross-code blade: one bed, settled once by LAMMPS from the peers' lattice (26 layers on 300 x 160 mm,
# 20,000 steps, sds rolling, no cohesion) and written as a data file, read by both codes; then a 60 mm
# blade pulled 200 mm at 0.5 m/s at two depths, without and with cohesion (JKR 1.43 J/m^2), in LAMMPS
# (in.blade) and soilbin (blade.ron, EPSD rolling against sds); steady draft = mean over 100-200 mm of
# travel, compared by blade_compare.py.
# usage: benches/cross-code/blade.sh [CASE...]  CASE = CODE-gGAM-dDEPTHMM (default: lmp and soilbin,
#        g0 and g1.43, d40 and d60); RUNS (default target/cross-code/blade), NP ranks/threads (2)
# needs: apt-get install -y lammps; python3
set -euo pipefail
cd "$(dirname "$0")/../.."
HERE=benches/cross-code
RUNS=${RUNS:-target/cross-code/blade}
NP=${NP:-2}
LX=0.3; LY=0.16; NZ=26; Y0=0.05; Y1=0.11; VB=0.5; NRUN=${NRUN:-16000}
mkdir -p "$RUNS"; RUNS=$(cd "$RUNS" && pwd)
MPI="mpirun --allow-run-as-root -np $NP"
cargo build --release --quiet
if [ ! -f "$RUNS/bed.data" ]; then
  python3 benches/peers/make_bed.py "$RUNS/lattice.data" $LX $LY $NZ
  (cd $HERE && $MPI lmp -in in.pour -var data "$RUNS/lattice.data" -var Lx $LX -var Ly $LY -var roll sds \
     -var nsettle 20000 -var out "$RUNS/settle" -log "$RUNS/settle.log" -screen none)
  cp "$RUNS/settle.data" "$RUNS/bed.data"
fi
SURFACE=$(python3 $HERE/bed_stats.py $LX $LY "$RUNS/settle.dump" | tee "$RUNS/bed.json" \
  | python3 -c "import json,sys; print(json.load(sys.stdin)['surface_mm'])")
echo "bed surface $SURFACE mm"
TEND=$(python3 -c "print($NRUN*2.5e-5)")
CASES=${*:-"lmp-g0-d40 soilbin-g0-d40 lmp-g0-d60 soilbin-g0-d60 lmp-g1.43-d40 soilbin-g1.43-d40 lmp-g1.43-d60 soilbin-g1.43-d60"}
for c in $CASES; do
  IFS=- read -r code g d <<< "$c"
  gam=${g#g}; depth=${d#d}
  ztip=$(python3 -c "print(round(($SURFACE - $depth) * 1e-3, 5))")
  t0=$(date +%s.%N)
  case $code in
    lmp) (cd $HERE && $MPI lmp -in in.blade -var bed "$RUNS/bed.data" -var Lx $LX -var Ly $LY -var gam "$gam" \
            -var y0 $Y0 -var y1 $Y1 -var ztip "$ztip" -var vb $VB -var nrun $NRUN -var out "$RUNS/$c" \
            -log "$RUNS/$c.log" -screen none) ;;
    soilbin)
      sed -e "s/TEND/$TEND/; s/GAM/$gam/; s/(LX, LY,/($LX, $LY,/; s/Y0/$Y0/; s/Y1/$Y1/; s/ZTIP/$ztip/; s/VB/$VB/; s/blade.mcap/$c.mcap/" \
        $HERE/blade.ron > "$RUNS/$c.ron"
      target/release/soilbin run "$RUNS/$c.ron" --quiet --threads "$NP" > "$RUNS/$c.log"
      target/release/soilbin replay "$RUNS/$c.mcap" --topic /geometry/blade/wrench --csv "$RUNS/$c.csv" >> "$RUNS/$c.log" ;;
    *) echo "unknown case $c" >&2; exit 2 ;;
  esac
  echo "{\"case\": \"$c\", \"wall_s\": $(python3 -c "print(round($(date +%s.%N) - $t0, 1))")}" >> "$RUNS/times.jsonl"
done
python3 $HERE/blade_compare.py "$RUNS" $VB | tee "$RUNS/compare.md"
