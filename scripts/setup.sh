#!/usr/bin/env bash
# Sets coldphase up on a fresh machine in the repo's own virtual environment (.venv, made without
# system site packages, so nothing the machine's Python happens to have can hide a missing
# dependency): the package (editable) with its test extras, with --with-vm the Debian packages and
# kernel image of the SocketCAN VM suite (QEMU, busybox), and with --with-browser Debian's Chromium and
# poppler-utils for the browser test of the report (tests/browser). Afterwards: `source .venv/bin/activate`.
set -euo pipefail
cd "$(dirname "$0")/.."
with_vm=0
with_browser=0
extras=test
for arg in "$@"; do
    case "$arg" in
        --with-vm) with_vm=1 ;;
        --with-browser) with_browser=1 ;;
        --runtime) extras="" ;;   # only what `daq` and `postproc` need (the demo)
        *) echo "setup.sh: unknown option $arg (use --with-vm, --with-browser, --runtime)" >&2; exit 2 ;;
    esac
done
if [ ! -x .venv/bin/python ]; then
    if ! python3 -m venv .venv 2>/dev/null; then
        # Debian and Ubuntu ship venv in a package of its own.
        if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
            apt-get update -qq
            DEBIAN_FRONTEND=noninteractive apt-get install -y -qq python3-venv >/dev/null
            rm -rf .venv
            python3 -m venv .venv
        else
            echo "setup.sh: python3 cannot make a virtual environment: install python3-venv" >&2
            exit 1
        fi
    fi
fi
spec="."
[ -n "$extras" ] && spec=".[${extras}]"
.venv/bin/python -m pip install --quiet --disable-pip-version-check --upgrade pip
.venv/bin/python -m pip install --quiet --disable-pip-version-check -e "$spec"
# An editable install leaves the sources uncompiled (pip compiles a wheel's modules when it installs it); where
# PYTHONDONTWRITEBYTECODE is set, every command would compile its ~150 modules again (~0.15 s of a report).
.venv/bin/python -m compileall -q coldphase daq postproc >/dev/null
if [ "$with_vm" = 1 ] && [ -x tests/vm/ci-setup.sh ]; then
    bash tests/vm/ci-setup.sh
fi
if [ "$with_browser" = 1 ]; then
    bash tests/browser/ci-setup.sh
fi
