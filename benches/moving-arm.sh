#!/usr/bin/env bash
# The moving arm's cost (issue 18): the settled 31,500-sphere bin over the transplanting window
# (200° → 345° at 240 r/min, 5,035 steps) three times in a row from the same checkpoint — with no arm,
# with the block arm and with the duckbill claw, both two-way — and the arm runs' particle-steps/s
# as a fraction of the bed's alone. Each line records the hypervisor's steal during its run.
# usage: benches/moving-arm.sh [THREADS]    (settles the bin first when out/soil-bin-settle.mcap is missing)
set -euo pipefail
cd "$(dirname "$0")/.."
THREADS=${1:-2}
RUNS=${RUNS:-$(mktemp -d)}
mkdir -p "$RUNS"
cargo build --release -q
BIN=target/release/soilbin
[ -f out/soil-bin-settle.mcap ] || $BIN run scenes/soil-bin-settle.ron --quiet
# the bed alone: the block arm's scene without its mechanism block
python3 - scenes/transplanting-240rpm.ron "$RUNS/no-arm.ron" "$PWD" <<'PY'
import re, sys
src, dst, root = sys.argv[1:4]
s = open(src).read()
a = s.index("    mechanism: Some(Mechanism(")
b = s.index("    )),\n", a) + len("    )),\n")
s = s[:a] + s[b:]
s = s.replace('name: "transplanting-240rpm"', 'name: "bed-alone-240rpm-window"')
s = s.replace('"materials/soil.ron"', '"%s/scenes/materials/soil.ron"' % root)
s = s.replace('"../out/soil-bin-settle.mcap"', '"%s/out/soil-bin-settle.mcap"' % root)
s = re.sub(r'mcap: "[^"]*"', 'mcap: "no-arm.mcap"', s)
open(dst, "w").write(s)
PY
ticks() { awk '/^cpu /{s=0; for(i=2;i<=9;i++) s+=$i; print s, $9}' /proc/stat; }
printf "| run | wall (s) | particle-steps/s | of the bed alone | steal %% |\n|---|---|---|---|---|\n"
base=""
engine=""
for case in no-arm block duckbill; do
  case $case in
    no-arm) scene="$RUNS/no-arm.ron"; out="$RUNS/no-arm.mcap" ;;
    block) scene=scenes/transplanting-240rpm.ron; out="$RUNS/block.mcap" ;;
    duckbill) scene=scenes/transplanting-duckbill-240rpm.ron; out="$RUNS/duckbill.mcap" ;;
  esac
  t0=$(ticks)
  all=$($BIN run "$scene" --out "$out" --threads "$THREADS" --quiet 2>&1)
  line=$(echo "$all" | grep -m1 "particle-steps/s")
  engine="$engine$case: $(echo "$all" | grep -m1 "^wall clock")"$'\n'
  t1=$(ticks)
  python3 - "$case" "$line" "$t0" "$t1" "${base:-0}" <<'PY'
import re, sys
case, line, t0, t1, base = sys.argv[1:6]
wall = float(re.search(r"([0-9.]+) s wall", line).group(1))
rate = float(re.search(r"([0-9.e+]+) particle-steps/s", line).group(1))
(a0, s0), (a1, s1) = [tuple(map(int, x.split())) for x in (t0, t1)]
steal = 100.0 * (s1 - s0) / max(a1 - a0, 1)
base = float(base) or rate
print(f"| {case} | {wall:.1f} | {rate:.3e} | {rate / base:.2f} | {steal:.1f} |")
PY
  [ -n "$base" ] || base=$(echo "$line" | sed -E 's/.* ([0-9.e+]+) particle-steps\/s.*/\1/')
done
# where each run's wall clock went (the engine's stage timers, `soilbin run`'s second line)
printf "\n%s" "$engine"
