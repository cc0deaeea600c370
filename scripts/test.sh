#!/usr/bin/env bash
# The project's tests, as the README gives them and `.ci/run` runs them:
#   1. every Rust crate (unit, property, golden, CLI integration, the fast learning test),
#      in the release profile because the learning and grid tests train real policies;
#   2. the Python package (crates/python) built into a virtual environment, with pytest;
#   3. the lints: `cargo fmt --check` first (seconds), clippy with warnings as errors last.
# Set REPPO_SKIP_PYTHON=1 to run only the Rust part (e.g. on a machine without python3).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
cargo fmt --all -- --check
cargo test --release
if [ "${REPPO_SKIP_PYTHON:-0}" = "1" ]; then
    echo "REPPO_SKIP_PYTHON=1: skipping the Python package tests"
else
    bash scripts/test-python.sh
fi
cargo clippy --workspace --all-targets --release -- -D warnings
