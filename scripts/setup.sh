#!/usr/bin/env bash
# Installs what constrained-servo needs on Debian 12, only what is missing (idempotent).
# Root runs apt-get directly; another user goes through sudo. The Python package's tools go into
# the virtual environment .venv at the repository's root (python/requirements-dev.txt, pinned),
# created and filled only when missing or when that file has changed.
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(libvisp-dev libopencv-dev libapriltag-dev libclang-dev clang g++ pkg-config visp-images-data fonts-dejavu-core python3-venv python3-dev)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done

if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}"
  if [ "$(id -u)" -eq 0 ]; then
    as_root=()
  elif command -v sudo >/dev/null 2>&1; then
    as_root=(sudo)
  else
    echo "setup: missing packages (${missing[*]}) and neither root nor sudo: install them as root" >&2
    exit 1
  fi
  "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
  "${as_root[@]}" env DEBIAN_FRONTEND=noninteractive apt-get install -y -q "${missing[@]}"
fi

if ! command -v cargo >/dev/null 2>&1; then
  echo "setup: cargo not found. Install Rust 1.89 or newer (https://rustup.rs), then run this again." >&2
  exit 1
fi
rust_minor=$(rustc --version | sed -E 's/^rustc 1\.([0-9]+).*/\1/')
if [ "${rust_minor:-0}" -lt 89 ]; then
  echo "setup: $(rustc --version) is too old: nalgebra 0.35 needs Rust 1.89 or newer (rustup update)." >&2
  exit 1
fi

# The Python package (python/): Debian's python3 in .venv, with maturin, numpy, pytest, matplotlib.
python=${PYTHON:-/usr/bin/python3}
requirements=python/requirements-dev.txt
installed=.venv/requirements-installed.txt
if ! cmp -s "$requirements" "$installed" || ! .venv/bin/python -c "" 2>/dev/null; then
  echo "setup: Python environment .venv from $requirements"
  if ! .venv/bin/python -c "" 2>/dev/null; then
    rm -rf .venv
    "$python" -m venv .venv
  fi
  .venv/bin/python -m pip install -q --disable-pip-version-check -r "$requirements"
  cp "$requirements" "$installed"
fi
