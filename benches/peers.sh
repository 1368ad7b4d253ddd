#!/usr/bin/env bash
# Runs LAMMPS and LIGGGHTS on the reference bed (shared/peers, their own inputs), then soilbin's bench on
# the very same lattice file, one after the other on this machine, and prints soilbin/peer ratios.
# usage: benches/peers.sh [5k|45k]      needs: apt-get install -y lammps liggghts; python3
set -euo pipefail
cd "$(dirname "$0")/.."
BED=${1:-5k}
PEERS=${PEERS:-$(cd ../shared/peers && pwd)}
RUNS=${RUNS:-$(mktemp -d)}
case $BED in
  5k) LX=0.12; LY=0.05; NB=6000 ;;
  45k) LX=0.5; LY=0.1; NB=2000 ;;
  *) echo "bed must be 5k or 45k" >&2; exit 2 ;;
esac
MPI="mpirun --allow-run-as-root -np"
OUT=$RUNS/peers.jsonl
: > "$OUT"
python3 "$PEERS/tools/make_bed.py" "$RUNS/bed$BED.data" $LX $LY
loop() { # code np model log -> jsonl line from "Loop time of T on P procs for S steps with N atoms"
  local line; line=$(grep -m1 "^Loop time" "$4")
  python3 - "$1" "$2" "$3" "$line" "$BED" >> "$OUT" <<'PY'
import sys, json
code, np_, model, line, bed = sys.argv[1:6]
w = line.split(); t = float(w[3]); steps = int(w[8]); n = int(w[11])
print(json.dumps({"code": code, "bed": bed, "n": n, "model": model, "threads": int(np_), "steps": steps,
                  "wall_s": t, "psteps_per_s": n * steps / t}))
PY
}
echo "settling with LAMMPS and LIGGGHTS (2 ranks, 20,000 steps)…"
(cd "$PEERS/lammps" && $MPI 2 lmp -in in.settle -var data "$RUNS/bed$BED.data" -var Lx $LX -var Ly $LY -var gam 0 \
   -var nsettle 20000 -var out "$RUNS/lmp_bed$BED" -log "$RUNS/lmp_settle.log" -screen none)
(cd "$PEERS/liggghts" && $MPI 2 liggghts -in in.settle -var data "$RUNS/bed$BED.data" -var Lx $LX -var Ly $LY -var ced 0 \
   -var nsettle 20000 -var out "$RUNS/lig_bed$BED" -log "$RUNS/lig_settle.log" -screen none)
for np in 1 2; do
  for model in coh nocoh; do
    if [ $model = coh ]; then g=1.43; c=4.74e5; else g=0; c=0; fi
    run="lmp"; [ $np -gt 1 ] && run="$MPI $np lmp"
    (cd "$PEERS/lammps" && $run -in in.bench -var in "$RUNS/lmp_bed$BED" -var Lx $LX -var Ly $LY -var gam $g -var nbench $NB \
       -log "$RUNS/lmp_$model$np.log" -screen none)
    loop lammps $np $model "$RUNS/lmp_$model$np.log"
    run="liggghts"; [ $np -gt 1 ] && run="$MPI $np liggghts"
    (cd "$PEERS/liggghts" && $run -in in.bench -var in "$RUNS/lig_bed$BED" -var Lx $LX -var Ly $LY -var ced $c -var nbench $NB \
       -log "$RUNS/lig_$model$np.log" -screen none)
    loop liggghts $np $model "$RUNS/lig_$model$np.log"
  done
done
rm -f target/bench/reference_bed.jsonl
cargo bench --bench reference_bed -- --bed "$BED" --data "$RUNS"
python3 benches/ratio.py "$OUT" target/bench/reference_bed.jsonl
echo "peer logs: $RUNS"
