#!/usr/bin/env bash
# Sets up (the repo's .venv with the test extras, and the Debian packages and kernel image of the
# SocketCAN VM suite) and runs the whole test suite in that .venv. Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --with-vm
exec .venv/bin/python -m pytest -q -p no:cacheprovider "$@"
