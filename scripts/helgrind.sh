#!/usr/bin/env bash
# Data races under helgrind: a small images campaign on 2 threads (workers share the shim's
# tracker construction, ViSP's messages and the rows channel), once with the edge tracker and
# once with the edge + KLT hybrid (OpenCV and TBB underneath). Suppresses only what
# scripts/helgrind.supp names (Rust std's futex/atomics synchronisation, which helgrind cannot
# see, and library finalizers at exit). Exits 1 on any other report, 0 when both are clean.
# Not in CI (about 2 minutes on 2 cores). Usage: scripts/helgrind.sh [OUT] (default target/helgrind).
set -euo pipefail
cd "$(dirname "$0")/.."

out=${1:-target/helgrind}
if ! command -v valgrind > /dev/null; then
  echo "helgrind.sh: valgrind not found: apt-get install valgrind" >&2
  exit 1
fi
# The release code without LTO (Cargo.toml's `valgrind` profile): with LTO, std's channel is
# inlined into its callers and helgrind.supp's frames no longer name it.
# Without the default mimalloc: valgrind replaces glibc's malloc to watch every allocation.
cargo build --profile valgrind --bin cservo --no-default-features --features visp
rm -rf "$out"
mkdir -p "$out"
failed=0
for tracker in edge hybrid; do
  log=$out/helgrind-$tracker.log
  if valgrind --tool=helgrind --suppressions=scripts/helgrind.supp --error-exitcode=3 \
    --log-file="$log" target/valgrind/cservo campaign --perception images --tracker "$tracker" --poses 3 \
    --threads 2 --max-iterations 20 --out "$out/campaign-$tracker" > "$out/campaign-$tracker.stdout"; then
    echo "helgrind.sh: $tracker: $(grep -o 'ERROR SUMMARY.*' "$log")"
  else
    status=$?
    failed=1
    grep 'ERROR SUMMARY' "$log" || true
    if [[ $status -eq 3 ]]; then
      echo "helgrind.sh: $tracker: helgrind reported errors: see $log" >&2
    else
      echo "helgrind.sh: $tracker: the campaign failed (status $status): see $out/campaign-$tracker.stdout and $log" >&2
    fi
  fi
done
if [[ $failed -ne 0 ]]; then
  exit 1
fi
echo "helgrind.sh: clean"
