#!/usr/bin/env bash
# The test command (README: "Run the tests"). On a fresh machine it first makes the
# Python environment the validation tests need (.venv with tests/requirements.txt),
# then runs the whole Rust test suite. Extra arguments go to `cargo test`.
set -euo pipefail
cd "$(dirname "$0")/.."
# an older .venv without rerun is upgraded in place
if ! .venv/bin/python -c "import jsbsim, rerun" >/dev/null 2>&1 || [ ! -x .venv/bin/rerun ]; then
    echo "tests/run.sh: making .venv (tests/requirements.txt)" >&2
    python3 -m venv .venv
    .venv/bin/pip install --quiet --disable-pip-version-check -r tests/requirements.txt
fi
RECON_PYTHON="$PWD/.venv/bin/python" cargo test "$@"
