#!/usr/bin/env bash
# The Python package (python/): builds it into .venv (made by scripts/setup.sh) with maturin,
# runs its pytest suite, then draws Fig. 5 and Fig. 9 with examples/python/ into a temporary
# folder. Uses the target folder of the Rust build (CARGO_TARGET_DIR, or target/).
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
if [ ! -x .venv/bin/maturin ]; then
  scripts/setup.sh
fi
export VIRTUAL_ENV="$root/.venv"
export PATH="$VIRTUAL_ENV/bin:$PATH"
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/target}"
(cd python && maturin develop --profile python --quiet)
python -m pytest -q python/tests
figures=$(mktemp -d)
trap 'rm -rf "$figures"' EXIT
python examples/python/fig5.py "$figures"
python examples/python/fig9.py "$figures"
for figure in fig5.png fig9.png; do
  if [ ! -s "$figures/$figure" ]; then
    echo "python-tests: $figure was not written" >&2
    exit 1
  fi
done
