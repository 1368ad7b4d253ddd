#!/usr/bin/env bash
# Bounded fuzzing (issue 17): builds the AFL++ harness (fuzz/, cargo-afl on stable Rust) and runs each
# target for SECONDS (default 20) from its corpus, then reports the executions and any new crash or
# hang per target. A find never fails this script — it is copied to target/ci/fuzz-finds/<target>/
# and printed (hex), to become a fixed regression input in fuzz/regressions/<target>/, which
# `cargo test` replays and which does gate the build. Fails only when the harness cannot be built or
# a fuzzer cannot run.
#   .ci/fuzz.sh [SECONDS] [TARGET ...]
set -euo pipefail
cd "$(dirname "$0")/.."
secs=${1:-20}
shift || true
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(scene campaign stl log csv)

if ! cargo afl --version >/dev/null 2>&1; then
  echo "installing cargo-afl (builds AFL++ for this toolchain)"
  cargo install cargo-afl --locked --version 0.18.2 --quiet
fi
# AFL++ and its runtime for this rustc: built by the install; rebuilt here when the toolchain changed
cargo afl config --build >/dev/null 2>&1 || true
(cd fuzz && cargo afl build --release --quiet)

export AFL_NO_UI=1 AFL_SKIP_CPUFREQ=1 AFL_NO_AFFINITY=1 AFL_I_DONT_CARE_ABOUT_MISSING_CRASHES=1
export AFL_SKIP_CRASHES=1 AFL_QUIET=1
root=target/ci/fuzz
finds=target/ci/fuzz-finds
rm -rf "$root" "$finds"
mkdir -p "$root"
printf '%-9s %10s %9s %8s %6s %6s\n' target execs "execs/s" corpus crashes hangs
for t in "${targets[@]}"; do
  out=$root/$t
  # -t: 5 s an input (the slowest seed takes about 0.1 s); -V: the time budget
  if ! cargo afl fuzz -V "$secs" -t 5000 -i "fuzz/corpus/$t" -o "$out" "fuzz/target/release/$t" \
      >"$out.log" 2>&1; then
    echo "afl-fuzz could not run the $t target:" >&2
    tail -30 "$out.log" >&2
    exit 1
  fi
  stats=$out/default/fuzzer_stats
  val() { awk -v k="$1" '$1 == k { print $3 }' "$stats"; }
  printf '%-9s %10s %9s %8s %6s %6s\n' "$t" "$(val execs_done)" "$(val execs_per_sec)" \
    "$(val corpus_count)" "$(val saved_crashes)" "$(val saved_hangs)"
  for kind in crashes hangs; do
    for f in "$out/default/$kind"/id:*; do
      [ -e "$f" ] || continue
      mkdir -p "$finds/$t"
      cp "$f" "$finds/$t/$kind-$(basename "$f" | tr ':,' '__')"
      echo "new $kind input for $t ($(wc -c <"$f") bytes), kept in $finds/$t:"
      head -c 512 "$f" | od -A d -c | head -12
    done
  done
done
