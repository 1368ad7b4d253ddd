#!/usr/bin/env bash
# Runs LAMMPS and LIGGGHTS on the reference bed (their inputs in benches/peers/, the lattice from
# benches/peers/make_bed.py), then soilbin's bench on the very same lattice file, one after the other
# on this machine, and prints soilbin/peer ratios. Needs nothing but a clone of soilbin and the codes.
# usage: benches/peers.sh [5k|45k]      needs: apt-get install -y lammps liggghts; python3
# REPEAT=N times every timed case, for each code, and keeps the fastest (the machine is shared: single
# runs move by tens of per cent); the codes take turns repeat by repeat (LAMMPS, LIGGGHTS, soilbin,
# then again), so a drift of the host's speed over the run falls on all three alike; soilbin settles
# its bed once and restores it for the later repeats ($RUNS/soilbin-settled). Each line records the
# hypervisor's steal during its run.
set -euo pipefail
cd "$(dirname "$0")/.."
BED=${1:-5k}
PEERS=$PWD/benches/peers
RUNS=${RUNS:-$(mktemp -d)}
REPEAT=${REPEAT:-1}
mkdir -p "$RUNS"
case $BED in
  5k) LX=0.12; LY=0.05; NB=6000 ;;
  45k) LX=0.5; LY=0.1; NB=2000 ;;
  *) echo "bed must be 5k or 45k" >&2; exit 2 ;;
esac
MPI="mpirun --allow-run-as-root -np"
OUT=$RUNS/peers.jsonl
: > "$OUT"
python3 "$PEERS/make_bed.py" "$RUNS/bed$BED.data" $LX $LY
ticks() { awk '/^cpu /{s=0; for(i=2;i<=9;i++) s+=$i; print s, $9}' /proc/stat; }
loop() { # code np model log ticks_before -> jsonl line from "Loop time of T on P procs for S steps with N atoms"
  local line; line=$(grep -m1 "^Loop time" "$4")
  python3 - "$1" "$2" "$3" "$line" "$BED" "$5" "$(ticks)" >> "$OUT" <<'PY'
import sys, json
code, np_, model, line, bed, t0, t1 = sys.argv[1:8]
w = line.split(); t = float(w[3]); steps = int(w[8]); n = int(w[11])
(a0, s0), (a1, s1) = [tuple(map(int, x.split())) for x in (t0, t1)]
steal = round(100.0 * (s1 - s0) / (a1 - a0), 1) if a1 > a0 else None
print(json.dumps({"code": code, "bed": bed, "n": n, "model": model, "threads": int(np_), "steps": steps,
                  "wall_s": t, "psteps_per_s": n * steps / t, "steal_percent": steal}))
PY
}
rm -f target/bench/reference_bed.jsonl "$RUNS"/soilbin-settled.*   # every run settles its own bed, as the peers do
cargo bench --bench reference_bed --no-run   # built before anything is timed
echo "settling with LAMMPS and LIGGGHTS (2 ranks, 20,000 steps)…"
(cd "$PEERS/lammps" && $MPI 2 lmp -in in.bed -var settle 1 -var data "$RUNS/bed$BED.data" -var Lx $LX -var Ly $LY \
   -var gam 0 -var steps 20000 -var out "$RUNS/lmp_bed$BED" -log "$RUNS/lmp_settle.log" -screen none)
(cd "$PEERS/liggghts" && $MPI 2 liggghts -in in.bed -var settle 1 -var data "$RUNS/bed$BED.data" -var Lx $LX -var Ly $LY \
   -var ced 0 -var steps 20000 -var out "$RUNS/lig_bed$BED" -log "$RUNS/lig_settle.log" -screen none)
for rep in $(seq "$REPEAT"); do
for np in 1 2; do
  for model in coh nocoh; do
    if [ $model = coh ]; then g=1.43; c=4.74e5; else g=0; c=0; fi
    run="lmp"; [ $np -gt 1 ] && run="$MPI $np lmp"
    t0=$(ticks)
    (cd "$PEERS/lammps" && $run -in in.bed -var settle 0 -var out "$RUNS/lmp_bed$BED" -var Lx $LX -var Ly $LY -var gam $g -var steps $NB \
       -log "$RUNS/lmp_$model$np.log" -screen none)
    loop lammps $np $model "$RUNS/lmp_$model$np.log" "$t0"
    run="liggghts"; [ $np -gt 1 ] && run="$MPI $np liggghts"
    t0=$(ticks)
    (cd "$PEERS/liggghts" && $run -in in.bed -var settle 0 -var out "$RUNS/lig_bed$BED" -var Lx $LX -var Ly $LY -var ced $c -var steps $NB \
       -log "$RUNS/lig_$model$np.log" -screen none)
    loop liggghts $np $model "$RUNS/lig_$model$np.log" "$t0"
  done
done
cargo bench --bench reference_bed -- --bed "$BED" --data "$RUNS" --settled "$RUNS/soilbin-settled"
done
python3 benches/ratio.py "$OUT" target/bench/reference_bed.jsonl
echo "peer logs: $RUNS"
