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

venv=.venv-test
if [ ! -x "$venv/bin/python" ]; then
  "${PYTHON:-python3}" -m venv "$venv"
fi
# pyoidn ships Intel Open Image Denoise, which the denoising tests (Rust and
# Python) use; without it (no wheel for this machine) they skip with a message.
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check \
  "maturin>=1.9.4,<2" "numpy>=1.21" pytest "dask[distributed]>=2024.1"
"$venv/bin/python" -m pip install --quiet --disable-pip-version-check "pyoidn>=2.3,<3" ||
  echo "scripts/test.sh: pyoidn did not install; the denoising tests will skip"
oidn=$("$venv/bin/python" -c "import importlib.util as u, os; s = u.find_spec('pyoidn'); print(os.path.dirname(s.origin) if s else '')")
if [ -n "$oidn" ] && [ -z "${STOCHRAY_OIDN_LIB:-}" ]; then
  export STOCHRAY_OIDN_LIB="$oidn/oidn/lib"
fi

if [ "${1:-}" != "--python" ]; then
  cargo test --workspace
fi

start=$(date +%s)
# The command line the tests compare with: the one `cargo test` built (in
# target/debug, with the test profile); built so if it is missing.
cargo build --quiet --profile test -p stochray-cli
(cd python && VIRTUAL_ENV="$PWD/../$venv" PATH="$PWD/../$venv/bin:$PATH" \
  maturin develop --quiet --profile python)
STOCHRAY_CLI="${CARGO_TARGET_DIR:-$PWD/target}/debug/stochray" "$venv/bin/python" -m pytest python/tests -q
echo "python tests: $(($(date +%s) - start)) s"
