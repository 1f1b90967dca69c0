#!/usr/bin/env bash
# Builds the Python package into a fresh virtual environment and runs its pytest suite against
# the CLI. Run from anywhere; .ci/run calls it after `cargo test`. The package is built with the
# dev profile so that it reuses what `cargo test` compiled (the numbers do not depend on the
# profile: the tests compare them with the CLI bit for bit); users install with
# `pip install ./python`, a release build.
set -euo pipefail
cd "$(dirname "$0")/.."

if ! python3 -c 'import ensurepip, venv' >/dev/null 2>&1; then
  apt-get update -qq
  apt-get install -y -qq python3-venv >/dev/null
fi
venv="$(mktemp -d)/venv"
python3 -m venv "$venv"
"$venv/bin/pip" install -q --disable-pip-version-check maturin numpy pytest mypy

# The CLI the tests compare against: the one `cargo test` just built when .ci/run says so
# (SWARMFIELD_BIN), else a fresh dev build.
if [ -z "${SWARMFIELD_BIN:-}" ]; then
  cargo build -q --bin swarmfield
  SWARMFIELD_BIN="$PWD/target/debug/swarmfield"
fi
if [ -n "${SWARMFIELD_NATIVE:-}" ]; then
  # The extension module cargo already built (.ci/run: `cargo build --workspace --profile
  # test`, which shares every dependency with the Rust tests), beside a copy of the package's
  # Python sources: the same package a wheel holds, without a second build.
  pkg="$(mktemp -d)"
  cp -r python/swarmfield "$pkg/"
  cp "$SWARMFIELD_NATIVE" "$pkg/swarmfield/_native.abi3.so"
  export PYTHONPATH="$pkg${PYTHONPATH:+:$PYTHONPATH}"
else
  # --no-build-isolation: maturin from the venv above, no second download.
  PATH="$venv/bin:$PATH" MATURIN_PEP517_ARGS="--profile dev" \
    "$venv/bin/pip" install -q --disable-pip-version-check --no-build-isolation ./python
fi
# The hand-written stubs must describe the module as built.
"$venv/bin/python" -m mypy.stubtest swarmfield._native
SWARMFIELD_BIN="$SWARMFIELD_BIN" "$venv/bin/python" -m pytest -q python/tests
