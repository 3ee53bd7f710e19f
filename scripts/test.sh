#!/usr/bin/env bash
# The project's one test command: the Rust workspace's tests, then the Python
# package's (built into a virtual environment of its own, .venv-test/).
#
#   scripts/test.sh           everything (what CI runs)
#   scripts/test.sh --python  only the Python part (the Rust tests passed already)
#
# PYTHON names the interpreter to build the environment with (default python3).
set -euo pipefail
cd "$(dirname "$0")/.."

if [ "${1:-}" != "--python" ]; then
  cargo test --workspace
fi

start=$(date +%s)
venv=.venv-test
if [ ! -x "$venv/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$venv"
fi
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  "maturin>=1.9.4,<2" "numpy>=1.21" pytest "dask[distributed]>=2024.1"
# The command line the tests compare with: the one `cargo test` built (in
# target/debug, with the test profile); built so if it is missing.
cargo build --quiet --profile test -p stochray-cli
(cd python && VIRTUAL_ENV="$PWD/../$venv" PATH="$PWD/../$venv/bin:$PATH" \
  maturin develop --quiet --profile python)
STOCHRAY_CLI="${CARGO_TARGET_DIR:-$PWD/target}/debug/stochray" "$venv/bin/python" -m pytest python/tests -q
echo "python tests: $(($(date +%s) - start)) s"
