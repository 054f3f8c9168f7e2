#!/usr/bin/env bash
# Runs every test of texkit on a fresh machine: formatting, lints, the
# library's documentation links, a check
# that the workspace builds for aarch64, unit, property, integration (CLI,
# HTTP, the server's load test, the fuzz corpus replay) and documentation
# tests (again on the portable lookup path, TEXKIT_SIMD=off), a short run
# of the CLI mutation driver, then the
# Python package (built by maturin into a virtual environment under
# target/, reusing cargo test's artifacts) and its pytest suite (with
# texkit.distributed on a Dask LocalCluster on loopback), the tiled
# texture files against OpenImageIO's tools, then the playground in
# headless chromium driven by Selenium. Needs a Rust toolchain (cargo) and
# Python 3.9+ with venv; crates and Python packages come from their
# registries on the first run, and openimageio-tools, chromium and
# chromium-driver from apt-get when missing (as root).
set -euo pipefail
cd "$(dirname "$0")"

if ! command -v cargo >/dev/null 2>&1; then
  echo "test.sh: cargo not found; install Rust (rustup) first" >&2
  exit 1
fi

step() { printf '\n== %s\n' "$*"; }

if cargo fmt --version >/dev/null 2>&1; then
  step "cargo fmt --check"
  cargo fmt --all -- --check
else
  echo "test.sh: rustfmt is not installed; skipping the format check" >&2
fi

if cargo clippy --version >/dev/null 2>&1; then
  step "cargo clippy (all targets, warnings are errors)"
  cargo clippy --workspace --all-targets --locked -- -D warnings
else
  echo "test.sh: clippy is not installed; skipping the lint check" >&2
fi

step "cargo doc for the library (broken or private intra-doc links are errors)"
RUSTDOCFLAGS="-D warnings" cargo doc --no-deps --locked -p texkit

step "cargo check for aarch64 (the library and its front ends build off x86)"
ARM=aarch64-unknown-linux-gnu
if command -v rustup >/dev/null 2>&1 && ! rustup target list --installed | grep -qx "$ARM"; then
  rustup target add "$ARM" || echo "test.sh: rustup could not add $ARM" >&2
fi
if [ -d "$(rustc --print sysroot)/lib/rustlib/$ARM" ]; then
  cargo check --workspace --locked --target "$ARM"
else
  echo "test.sh: the $ARM standard library is missing (rustup target add $ARM); skipping" >&2
fi

step "cargo test (unit, property, CLI and doc tests)"
cargo test --workspace --locked

step "cargo test on the portable path (TEXKIT_SIMD=off)"
# Every filter, wrap mode and LOD rule on the scalar definitions, the
# renderer's goldens and the CLI included: the path every CPU without AVX2
# takes. The whole workspace, so that the build above is reused.
TEXKIT_SIMD=off cargo test --workspace --locked --lib --tests

step "CLI mutation driver, a short fixed-seed run (docs/RELIABILITY.md has the full one)"
# Mutated scenes, models, textures, tables and arguments under a memory cap
# and a timeout: any panic, abort, hang, damaged output or multi-line error
# fails the run (failing inputs are kept in target/fuzz-cli/failures).
cargo build --workspace --locked --bins  # the workspace, as cargo test built it: no rebuild
"${PYTHON:-python3}" scripts/fuzz_cli.py --runs 300 --jobs 2 --seed 7 --timeout 60

step "Python package: maturin develop into target/py-venv, then pytest"
PYTHON="${PYTHON:-python3}"
if ! "$PYTHON" -c 'import sys, venv; sys.exit(sys.version_info < (3, 9))' 2>/dev/null; then
  echo "test.sh: Python 3.9+ with venv is needed for the Python tests ($PYTHON)" >&2
  exit 1
fi
VENV=target/py-venv
[ -x "$VENV/bin/python" ] || "$PYTHON" -m venv "$VENV"
# Dask and pyarrow for texkit.distributed (the package's `dask` extra),
# PyTorch and JAX for texkit.torch and texkit.jax (the `torch` and `jax`
# extras; torch brings its CUDA packages, about 5 GB, even for the CPU),
# pinned to the versions their tests ran on.
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "maturin>=1.9,<2" "numpy>=1.21" "pytest>=7" \
  "dask[distributed,dataframe]==2026.8.0" "pyarrow==26.0.1" "jax==0.10.2" "torch==2.16.0"
VIRTUAL_ENV="$PWD/$VENV" "$VENV/bin/maturin" develop --quiet --locked -m crates/texkit-py/Cargo.toml
TEXKIT_REQUIRE_ALL=1 TEXKIT_BIN="$PWD/target/debug/texkit" "$VENV/bin/python" -m pytest -q crates/texkit-py/tests

step "Tiled texture files against OpenImageIO (oiiotool, maketx)"
# texkit maketx's files as OpenImageIO sees them, and OpenImageIO's maketx
# files as texkit reads them (tests/oiio.rs, #[ignore]d without the tools).
if ! command -v oiiotool >/dev/null 2>&1 || ! command -v maketx >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq openimageio-tools >/dev/null
  else
    echo "test.sh: the OpenImageIO tests need oiiotool and maketx; as root: apt-get install openimageio-tools" >&2
    exit 1
  fi
fi
cargo test --workspace --locked --test oiio -- --ignored  # the workspace build above: no rebuild

step "Playground in headless chromium (Selenium)"
if ! command -v chromium >/dev/null 2>&1 || ! command -v chromedriver >/dev/null 2>&1; then
  if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null 2>&1; then
    apt-get update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium chromium-driver >/dev/null
  else
    echo "test.sh: the browser test needs chromium and chromium-driver; as root: apt-get install chromium chromium-driver" >&2
    exit 1
  fi
fi
"$VENV/bin/python" -m pip install --quiet --disable-pip-version-check "selenium>=4.20,<5"
TEXKIT_BIN="$PWD/target/debug/texkit" TEXKIT_TEST_OUT="$PWD/target/test-output" \
  "$VENV/bin/python" -m pytest -q crates/texkit-cli/tests/browser
