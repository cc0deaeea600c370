#!/usr/bin/env bash
# Builds the `reppo` Python package (crates/python) into a virtual environment and runs
# its tests. Needs python3 (>= 3.9) with venv + pip, the Rust toolchain, and network
# access to PyPI and crates.io on the first run.
#
#   scripts/test-python.sh            # venv in target/py-venv
#   REPPO_PY_VENV=/some/dir scripts/test-python.sh
#
# Extra arguments go to pytest (e.g. `-k vector`). The PyTorch equivalence test is
# skipped unless torch is installed in the venv. The viewer test needs chromium, which
# is installed with apt-get when missing (as root).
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
# The viewer test drives a real browser: Debian's chromium (installed here when missing
# and we may; set REPPO_SKIP_BROWSER=1 to skip that test instead).
if [ "${REPPO_SKIP_BROWSER:-0}" != "1" ] && ! command -v chromium >/dev/null 2>&1; then
    if [ "$(id -u)" = "0" ] && command -v apt-get >/dev/null 2>&1; then
        echo "installing chromium for the viewer test (apt-get)"
        apt-get update -qq >/dev/null
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null
    else
        echo "chromium is missing: install it (e.g. apt-get install chromium) or set REPPO_SKIP_BROWSER=1" >&2
        exit 1
    fi
fi
# The CLI for the tests that train a run (cargo test --release built it already).
cargo build --release -q -p reppo-cli
export REPPO_BIN="$root/target/release/reppo"
python -m pytest crates/python/tests -q -p no:cacheprovider "$@"
