#!/usr/bin/env bash
# The main job: set-up, then the run whose results the README shows (written under out/).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup.sh
data=/usr/share/visp-images-data/ViSP-images/mbt
cargo run --release -- track --images "$data/cube/image%04d.pgm" --model "$data/cube.cao" \
  --camera "$data/cube.xml" --init "$data/cube.0.pos" --out out/track --overlay
