#!/usr/bin/env bash
# The blade benchmark in the calibrated soil (docs/validation.md), run session by session into its
# record: the campaign planned (or found) in runs/, the results already recorded in docs/data/ merged
# into it, the beds of the seeds asked for settled where missing (the same scene and seed settle to
# the same bits), then those seeds' trials not yet done, cheapest first (fewest steps: the fastest
# pulls; at one speed the shallowest), JOBS at once on one thread each, each finished trial archived into the record at once
# (`soilbin campaign archive`, logs left out). A session that ends part-way loses only the trials
# running then; commit docs/data/ to keep the rest.
# usage: scenes/validation/blade-campaign.sh WIDTH_MM SEED... [JOBS=2 SOILBIN=target/release/soilbin]
#   scenes/validation/blade-campaign.sh 60 2 3      (the 60 mm blade on beds 2 and 3)
set -euo pipefail
cd "$(dirname "$0")/../.."
[ $# -ge 2 ] || { sed -n 2,10p "$0"; exit 2; }
width=$1; shift
seeds="$*"
jobs=${JOBS:-2}
bin=${SOILBIN:-target/release/soilbin}
[ -x "$bin" ] || cargo build --release -q
name=blade-$width-calibrated
dir=runs/$name
record=docs/data/$name
# a signal to the script reaches its trials too: each ends its log in a checkpoint, to resume later.
# The long steps run in the background under `wait`, which a trapped signal interrupts (bash runs a
# trap only once a foreground command has ended: the whole queue of trials).
child=
trap 'kill -TERM $child 2>/dev/null; pkill -TERM -f "campaign trial $dir --index" || true; exit 143' TERM INT
[ -f "$dir/manifest.json" ] ||
  "$bin" campaign plan "scenes/validation/blade-$width-cases-calibrated.ron" --dir "$dir" --probe-steps 0
[ -f "$record/manifest.json" ] && "$bin" campaign archive "$record" --to "$dir"
mkdir -p out/validation
for s in $seeds; do
  bed=out/validation/blade-bed-calibrated-$s.mcap
  part=out/validation/.settling-$s.mcap   # renamed once whole, so no trial starts from half a bed
  if [ ! -f "$bed" ]; then
    "$bin" run scenes/validation/blade-bed-calibrated.ron --set "seed=$s" \
      --threads "$jobs" --quiet --out "$part" &
    child=$!
    wait $child && mv "$part" "$bed"
  fi
done
# the asked seeds' trials without a result, cheapest first (the pull's end time, then the depth)
todo=$(python3 - "$dir" $seeds <<'PY'
import json, os, re, sys
d, seeds = sys.argv[1], {int(s) for s in sys.argv[2:]}
m = json.load(open(os.path.join(d, "manifest.json")))
rows = []
for t in m["trials"]:
    tdir = os.path.join(d, "trials", t["id"])
    if t["seed"] not in seeds or os.path.exists(os.path.join(tdir, "result.json")):
        continue
    end = float(re.search(r"end: ([0-9.e+-]+)", open(os.path.join(tdir, "scene.ron")).read()).group(1))
    # at one end time the deeper blade costs more (more soil moves): shallowest first
    rows.append((end, -t["values"][0], t["index"]))
print(" ".join(str(i) for *_, i in sorted(rows)))
PY
)
echo "$(date +%T) trials to run: ${todo:-none}"
export bin dir record
printf '%s\n' $todo | xargs -r -P "$jobs" -I{} sh -c '
  RAYON_NUM_THREADS=1 "$bin" campaign trial "$dir" --index {}
  flock "$dir/.archive.lock" "$bin" campaign archive "$dir" --to "$record"
' &
child=$!
wait $child || true
"$bin" campaign status "$dir" | tail -1
