#!/usr/bin/env bash
# Builds Vector's XCPlite demos from a checkout of its repository (commit 917877c is the one the A2Ls in
# tests/fixtures/xcplite_demos came from) into a build folder of its own, then runs the live tests against
# them (tests/xcp/test_xcplite_demos_live.py), one demo at a time (all listen on port 5555).
#   bash benchmarks/xcplite_demos.sh XCPLITE_CHECKOUT [BUILD_DIR]
# The checkout is only read. Needs cmake and a C/C++ compiler; builds with one job (-j1, nice 10).
set -euo pipefail
cd "$(dirname "$0")/.."
if [ $# -lt 1 ] || [ ! -f "$1/CMakeLists.txt" ]; then
    echo "usage: bash benchmarks/xcplite_demos.sh XCPLITE_CHECKOUT [BUILD_DIR] (a checkout of vectorgrp/XCPlite)" >&2
    exit 2
fi
src=$(cd "$1" && pwd)
build=${2:-/tmp/xcplite-demos-build}
demos="c_demo struct_demo cpp_demo hello_xcp_cpp multi_thread_demo"
nice -n 10 cmake -S "$src" -B "$build" -DCMAKE_BUILD_TYPE=Release >"$build.cmake.log" 2>&1 \
    || { echo "xcplite_demos.sh: cmake configure failed, see $build.cmake.log" >&2; exit 1; }
# shellcheck disable=SC2086  # the demos are separate targets
nice -n 10 cmake --build "$build" -j1 --target $demos >"$build.build.log" 2>&1 \
    || { echo "xcplite_demos.sh: build failed, see $build.build.log" >&2; exit 1; }
python=.venv/bin/python
[ -x "$python" ] || python=python3
COLDPHASE_XCPLITE_DEMOS="$build" "$python" -m pytest -q -p no:cacheprovider -n 0 -rs \
    tests/xcp/test_xcplite_demos_live.py tests/xcp/test_xcplite_demo_a2ls.py
