#!/usr/bin/env bash
# The C++ shim under AddressSanitizer: builds `cservo` with the shim compiled with
# -fsanitize=address (GCC's runtime, preloaded) into target/asan, then runs `track` on all of
# ViSP's mbt/cube sequence, a small images campaign on 2 threads and case 3 of the experiment
# with images. Exits 1 on any ASan report or failed run, naming it; 0 when all ran clean.
# Leak detection is off: the libraries the shim calls keep allocations until exit.
# Not in CI (a build of its own and slow runs). Usage: scripts/asan.sh [OUT] (default target/asan/runs).
set -euo pipefail
cd "$(dirname "$0")/.."

target=target/asan
out=${1:-$target/runs}
mbt=/usr/share/visp-images-data/ViSP-images/mbt
runtime=$(gcc -print-file-name=libasan.so)
if [[ ! -e $runtime ]]; then
  echo "asan.sh: GCC's AddressSanitizer runtime (libasan.so) was not found: install gcc" >&2
  exit 1
fi
if [[ ! -d $mbt/cube ]]; then
  echo "asan.sh: $mbt/cube not found: run scripts/setup.sh (visp-images-data)" >&2
  exit 1
fi

# A first build starts from the release build's dependencies: only the shim and what links it
# are compiled again.
if [[ ! -d $target/release && -d target/release ]]; then
  mkdir -p "$target"
  cp -a target/release "$target/"
fi
# Without the default mimalloc: ASan must see every allocation, which it does through malloc.
VISP_SYS_SANITIZE=address cargo build --release --bin cservo --no-default-features --features visp --target-dir "$target"
bin=$target/release/cservo
if ! readelf -d "$bin" | grep -q 'libasan'; then
  echo "asan.sh: $bin does not link libasan: the sanitized build did not take effect" >&2
  exit 1
fi

rm -rf "$out"
reports=$out/asan-reports
mkdir -p "$reports"
failed=()

# Runs `cservo ARGS` under ASan; its output goes to OUT/NAME.log, a report to OUT/asan-reports/NAME.PID.
run() {
  local name=$1
  shift
  local start=$SECONDS status=0
  LD_PRELOAD=$runtime ASAN_OPTIONS="detect_leaks=0:abort_on_error=0:exitcode=86:log_path=$reports/$name" \
    "$bin" "$@" >"$out/$name.log" 2>&1 || status=$?
  if compgen -G "$reports/$name.*" >/dev/null; then
    echo "asan.sh: $name: AddressSanitizer report in $(echo "$reports/$name".*)" >&2
    failed+=("$name")
  elif [[ $status -ne 0 ]]; then
    echo "asan.sh: $name exited $status (log: $out/$name.log)" >&2
    tail -n 20 "$out/$name.log" >&2
    failed+=("$name")
  else
    echo "asan.sh: $name clean ($((SECONDS - start)) s)"
  fi
}

run track track --images "$mbt/cube/image%04d.pgm" --model "$mbt/cube.cao" --camera "$mbt/cube.xml" \
  --init "$mbt/cube.0.pos" --out "$out/track" --overlay
run campaign campaign --perception images --poses 2 --threads 2 --out "$out/campaign"
run campaign_fused campaign --perception images --tracker hybrid --object-fusion on --poses 2 --threads 2 \
  --out "$out/campaign_fused"
run experiment experiment --case 3 --perception images --out "$out/experiment" --quiet

if [[ ${#failed[@]} -gt 0 ]]; then
  echo "asan.sh: FAILED: ${failed[*]}" >&2
  exit 1
fi
echo "asan.sh: no AddressSanitizer report in track, campaign (edge; hybrid with fusion) and experiment case 3"
