#!/usr/bin/env bash
# Builds the `reppo` Python package (crates/python) into a virtual environment and runs
# its tests. Needs python3 (>= 3.9) with venv + pip, the Rust toolchain, and network
# access to PyPI and crates.io on the first run.
#
#   scripts/test-python.sh            # venv in target/py-venv
#   REPPO_PY_VENV=/some/dir scripts/test-python.sh
#
# Extra arguments go to pytest (e.g. `-k vector`). The PyTorch equivalence test is
# skipped unless torch is installed in the venv.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
venv="${REPPO_PY_VENV:-$root/target/py-venv}"
python="${PYTHON:-python3}"
if [ ! -x "$venv/bin/python" ]; then
    "$python" -m venv "$venv"
fi
# shellcheck disable=SC1091
source "$venv/bin/activate"
python -m pip install --quiet --disable-pip-version-check -r crates/python/requirements-dev.txt
(cd crates/python && maturin develop --release --quiet)
# The CLI for the tests that train a run (cargo test --release built it already).
cargo build --release -q -p reppo-cli
export REPPO_BIN="$root/target/release/reppo"
python -m pytest crates/python/tests -q -p no:cacheprovider "$@"
