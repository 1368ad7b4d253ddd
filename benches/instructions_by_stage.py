"""The table row of benches/instructions.sh: cg_annotate's per-function counts of the difference of
two runs (on stdin) over steps × particles, the functions grouped by stage. Inlining merges the
gather, the kicks and the drift into the rayon closures that run them, so they are one column.
usage: cg_annotate ... | python3 benches/instructions_by_stage.py NAME STEPS LOG"""
import re
import sys

name, steps, log = sys.argv[1], int(sys.argv[2]), sys.argv[3]
# the bench's table row: | 45k | N | ...
n = next(int(m.group(1)) for m in (re.match(r"\| 45k \| (\d+) \|", l) for l in open(log)) if m)
stages = {"pairs": 0, "walls": 0, "rest": 0}
total, body = 0, False
for line in sys.stdin:
    if "file:function" in line:
        body = True
        continue
    if not body:
        continue
    if line.startswith("--") and total:
        break
    m = re.match(r"\s*([0-9,]+)\s+(\S.*)$", line)
    if not m:
        continue
    count, where = int(m.group(1).replace(",", "")), m.group(2)
    fn = where.split(":", 1)[1] if ":" in where else where
    total += count
    if "step::pairs::" in fn:
        stages["pairs"] += count
    elif "step::walls::" in fn:
        stages["walls"] += count
    else:
        stages["rest"] += count
per = lambda c: c / steps / n
print(f"| {name} | {per(total):.1f} | {per(stages['pairs']):.1f} | {per(stages['rest']):.1f} | "
      f"{per(stages['walls']):.1f} |")
