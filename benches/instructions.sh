#!/usr/bin/env bash
# Instructions per particle-step on the settled 45k reference bed (JKR γ = 1.43 J/m², Standard
# rolling, one thread), in all and by stage, counted by valgrind's cachegrind: every instruction the
# process retires, so the count does not move with the shared host's load, its memory system or the
# steal that make wall-clock A/Bs here need many alternated repeats. It is not a time — a change that
# removes instructions but waits longer on memory can still lose — so a change kept on its count is
# timed as well (docs/performance.md, "Instructions per particle-step").
# The step's count is the difference of two runs from one settled state (20 and 120 timed steps), so
# the restore, the list build and the bench's set-up cancel.
# usage: benches/instructions.sh [BENCH_BINARY...]   (default: this checkout's reference_bed bench)
#   RUNS=DIR keeps the lattice and the settled bed (settled once, natively, 20,000 steps) between calls.
#   needs: apt-get install -y valgrind; python3
set -euo pipefail
cd "$(dirname "$0")/.."
command -v valgrind >/dev/null || { echo "valgrind is not installed (apt-get install -y valgrind)" >&2; exit 2; }
RUNS=${RUNS:-$(mktemp -d)}
mkdir -p "$RUNS"
[ -f "$RUNS/bed45k.data" ] || python3 benches/peers/make_bed.py "$RUNS/bed45k.data" 0.5 0.1
if [ $# -eq 0 ]; then
  bin=$(cargo bench --bench reference_bed --no-run --message-format=json 2>/dev/null |
    python3 -c 'import json, sys
for l in sys.stdin:
    m = json.loads(l)
    if m.get("reason") == "compiler-artifact" and m["target"]["name"] == "reference_bed" and m.get("executable"):
        print(m["executable"])')
  set -- "$bin"
fi
args=(--bed 45k --data "$RUNS" --settled "$RUNS/settled" --model coh --rolling Standard --threads 1)
# the settled bed, natively (a cache every binary of checkpoint layout 8 reads)
[ -f "$RUNS/settled.45k.v8" ] || "$1" "${args[@]}" --steps 10 > /dev/null
echo "| binary | instructions / particle-step | pair forces | gather, kicks and drift | walls |"
echo "|---|---|---|---|---|"
for b in "$@"; do
  for s in 20 120; do
    valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file="$RUNS/cg.$s" \
      "$b" "${args[@]}" --steps $s > "$RUNS/cg.$s.log" 2>&1
  done
  cg_diff "$RUNS/cg.20" "$RUNS/cg.120" > "$RUNS/cg.diff" 2> /dev/null
  cg_annotate --show-percs=no --threshold=0 --auto=no "$RUNS/cg.diff" 2> /dev/null |
    python3 benches/instructions_by_stage.py "$(basename "$b")" 100 "$RUNS/cg.120.log"
done
