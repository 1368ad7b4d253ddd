#!/usr/bin/env bash
# Rolling resistance in bulk, three codes on one lattice: the peers' jittered lattice (20 layers,
# 300 x 160 mm, make_bed.py seed 12345) settled 20,000 steps of 2.5e-5 s without cohesion, in LAMMPS
# (no rolling; sds), LIGGGHTS (no rolling; cdt; epsd) and soilbin (no rolling; Standard; Standard
# without the at-rest limiter; RelativeSpin; Epsd), then the bed's surface and solid fraction of each
# by one script (bed_stats.py). Every model is set to EDEM's mu_r = 0.1 (lever R_i): 0.1 for soilbin's
# per-body Standard, 0.2 particle-particle and 0.1 at walls for the pairwise models, which cap at mu R*.
# usage: benches/cross-code/pour.sh [CASE...]   (default: all; e.g. lmp-sds soilbin-Standard)
# needs: apt-get install -y lammps liggghts; python3; RUNS (default target/cross-code/pour); NP ranks (2)
set -euo pipefail
cd "$(dirname "$0")/../.."
HERE=benches/cross-code
RUNS=${RUNS:-target/cross-code/pour}
NP=${NP:-2}
LX=0.3; LY=0.16; NZ=20; NSETTLE=${NSETTLE:-20000}
mkdir -p "$RUNS"; RUNS=$(cd "$RUNS" && pwd)
CASES=${*:-"lmp-none lmp-sds lig-none lig-cdt lig-epsd soilbin-none soilbin-Standard soilbin-StandardNoLimiter soilbin-RelativeSpin soilbin-Epsd"}
python3 benches/peers/make_bed.py "$RUNS/lattice.data" $LX $LY $NZ
MPI="mpirun --allow-run-as-root -np $NP"
cargo build --release --quiet
for c in $CASES; do
  code=${c%%-*}; roll=${c#*-}
  t0=$(date +%s.%N)
  case $code in
    lmp) (cd $HERE && $MPI lmp -in in.pour -var data "$RUNS/lattice.data" -var Lx $LX -var Ly $LY -var roll "$roll" \
            -var nsettle $NSETTLE -var out "$RUNS/$c" -log "$RUNS/$c.log" -screen none) ;;
    lig) if [ "$roll" = none ]; then r=cdt; pp=0; pw=0; else r=$roll; pp=0.2; pw=0.1; fi
         (cd $HERE && $MPI liggghts -in in.pour.lig -var data "$RUNS/lattice.data" -var Lx $LX -var Ly $LY -var roll $r \
            -var mupp $pp -var mupw $pw \
            -var nsettle $NSETTLE -var out "$RUNS/$c" -log "$RUNS/$c.log" -screen none) ;;
    soilbin)
      case $roll in
        none) model=Standard; pp=0.0; pw=0.0 ;;
        Standard|StandardNoLimiter) model=$roll; pp=0.1; pw=0.1 ;;
        RelativeSpin) model=$roll; pp=0.2; pw=0.1 ;;
        Epsd) model="Epsd(damping_ratio: 0.3)"; pp=0.2; pw=0.1 ;;
        *) echo "unknown soilbin case $roll" >&2; exit 2 ;;
      esac
      sed -e "s/ROLLING)/$model)/; s/-ROLLING/-$roll/g; s/MU_PP/$pp/; s/MU_PW/$pw/" $HERE/pour.ron > "$RUNS/$c.ron"
      target/release/soilbin run "$RUNS/$c.ron" --quiet --end $(python3 -c "print($NSETTLE*2.5e-5)") \
        --threads "$NP" --out "$RUNS/$c.mcap" > "$RUNS/$c.log"
      target/release/soilbin replay "$RUNS/$c.mcap" --lammps-dump "$RUNS/$c.dump" >> "$RUNS/$c.log" ;;
    *) echo "unknown case $c" >&2; exit 2 ;;
  esac
  echo "{\"case\": \"$c\", \"wall_s\": $(python3 -c "print(round($(date +%s.%N) - $t0, 1))")}" >> "$RUNS/times.jsonl"
  python3 $HERE/bed_stats.py $LX $LY "$RUNS/$c.dump" | tee -a "$RUNS/stats.jsonl"
done
echo "runs in $RUNS (stats.jsonl, times.jsonl)"
