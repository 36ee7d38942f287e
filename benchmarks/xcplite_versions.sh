#!/usr/bin/env bash
# Builds Vector's XCPlite hello_xcp at other commits and in other build configurations than the shared
# 917877c slave, each into BUILD_DIR/NAME/ on a port of its own, writes BUILD_DIR/MANIFEST.tsv (name, commit,
# what was changed, transport, port), then runs the live tests against them (tests/xcp/test_xcplite_versions_live.py)
# and the offline ones on the A2Ls they wrote (tests/xcp/test_xcplite_version_a2ls.py).
#   bash benchmarks/xcplite_versions.sh XCPLITE_GIT [BUILD_DIR]
# XCPLITE_GIT is a clone (or bare git dir) of vectorgrp/XCPlite holding the commits below; it is only read
# (git archive). Needs cmake and a C compiler; builds with one job (-j1, nice 10). The sources are never copied
# into this repository.
set -euo pipefail
cd "$(dirname "$0")/.."
has_commit() { git --git-dir="$1" rev-parse -q --verify 917877c^{commit} >/dev/null 2>&1 \
    || git -C "$1" rev-parse -q --verify 917877c^{commit} >/dev/null 2>&1; }
if [ $# -lt 1 ] || ! has_commit "$1"; then
    echo "usage: bash benchmarks/xcplite_versions.sh XCPLITE_GIT [BUILD_DIR] (a clone of vectorgrp/XCPlite)" >&2
    exit 2
fi
repo=$(cd "$1" && pwd)
build=${2:-/tmp/xcplite-versions}
mkdir -p "$build"
build=$(cd "$build" && pwd)

# name commit transport port what-changed
variants="v092 80c6b31 tcp 25611 V0.9.2_tag_as_released
v100 a94e834 tcp 25612 V1.0.0_as_released
v204_us 917877c udp 25613 OPTION_CLOCK_TICKS_1US_(DAQ_timestamps_in_us_not_ns)
v204_mtu 917877c tcp 25614 OPTION_MTU_1504_(segments_of_1472_bytes,_a_1500-byte_Ethernet_frame)_and_a_4_KiB_queue
v204_calabs 917877c udp 25615 OPTION_CAL_SEGMENTS_ABS_(calibration_segments_absolute_addresses)
v204_refpage 917877c udp 25616 OPTION_CAL_SEGMENTS_START_ON_REFERENCE_PAGE
v204_1page 917877c udp 25617 OPTION_CAL_SEGMENTS_SINGLE_PAGE
v204_ctr 917877c udp 25619 XCPTL_EXCLUDE_CRM_FROM_CTR_(DTOs_and_responses_counted_apart)
v64 e7adc13 udp 25618 V6.4_tag_C_Demo_(the_2024_code_base;_its_port_by_-port_25618)"

patch_tree() {  # $1 source tree, $2 name, $3 transport, $4 port
    local main="$1/examples/hello_xcp/src/main.c" cfg
    cfg=$(ls "$1"/src/xcplib_cfg.h "$1"/src/main_cfg.h 2>/dev/null | head -1 || true)
    [ -f "$main" ] || return 0  # V6's C_Demo: its port is a command-line option
    sed -i -E "s/(#define OPTION_SERVER_PORT) [0-9]+/\1 $4/" "$main"
    if [ "$3" = tcp ]; then use=true; else use=false; fi
    sed -i -E "s/(#define OPTION_USE_TCP) (true|false)/\1 $use/" "$main"
    case "$2" in
    v204_us) sed -i -E 's|^#define OPTION_CLOCK_TICKS_1NS|// &|; s|^// (#define OPTION_CLOCK_TICKS_1US)|\1|' "$cfg" ;;
    v204_mtu)
        sed -i -E 's/(#define OPTION_MTU) [0-9]+/\1 1504/' "$cfg"
        sed -i -E 's/(#define OPTION_QUEUE_SIZE) \(1024 \* 32\)/\1 (1024 * 4)/' "$main" ;;
    v204_calabs) sed -i -E 's|^// (#define OPTION_CAL_SEGMENTS_ABS)|\1|' "$cfg" ;;
    v204_refpage) sed -i -E 's|^// (#define OPTION_CAL_SEGMENTS_START_ON_REFERENCE_PAGE)|\1|' "$cfg" ;;
    v204_1page) sed -i -E 's|^// (#define OPTION_CAL_SEGMENTS_SINGLE_PAGE)|\1|' "$cfg" ;;
    v204_ctr) sed -i -E 's|^// (#define XCPTL_EXCLUDE_CRM_FROM_CTR)|\1|' "$1/src/xcptl_cfg.h" ;;
    esac
}

# XCP_ENABLE_OVERRUN_INDICATION_PID (xcp_cfg.h) was tried too: 917877c does not compile with it (xcplite.c
# writes DaqListState of a const list).
[ -f "$build/MANIFEST.tsv" ] || printf 'name\tcommit\ttransport\tport\tchange\n' >"$build/MANIFEST.tsv"
while read -r name commit transport port change; do
    [ -n "${XCPLITE_VERSIONS_ONLY:-}" ] && [[ " $XCPLITE_VERSIONS_ONLY " != *" $name "* ]] && continue
    sed -i "/^$name\t/d" "$build/MANIFEST.tsv"
    src="$build/src/$name"
    rm -rf "$src" && mkdir -p "$src"
    git --git-dir="$repo" archive "$commit" 2>/dev/null | tar -x -C "$src" \
        || git -C "$repo" archive "$commit" | tar -x -C "$src"
    patch_tree "$src" "$name" "$transport" "$port"
    project=$src target=hello_xcp
    [ -f "$src/C_Demo/CMakeLists.txt" ] && project=$src/C_Demo target=C_Demo  # V6: a CMake project per demo
    nice -n 10 cmake -S "$project" -B "$src/build" -DCMAKE_BUILD_TYPE=Release >"$build/$name.cmake.log" 2>&1 \
        || { echo "xcplite_versions.sh: $name: cmake configure failed, see $build/$name.cmake.log" >&2; exit 1; }
    nice -n 10 cmake --build "$src/build" -j1 --target "$target" >"$build/$name.build.log" 2>&1 \
        || { echo "xcplite_versions.sh: $name: build failed, see $build/$name.build.log" >&2; exit 1; }
    mkdir -p "$build/$name"
    for out in hello_xcp hello_xcp.out C_Demo.out; do  # V0.9.2 and V6 name their executables *.out
        [ -f "$src/build/$out" ] && cp "$src/build/$out" "$build/$name/hello_xcp"
    done
    if [ -f "$src/XCP_104.aml" ]; then cp "$src/XCP_104.aml" "$build/$name/XCP_104.aml"; fi
    printf '%s\t%s\t%s\t%s\t%s\n' "$name" "$(git --git-dir="$repo" rev-parse "$commit" 2>/dev/null \
        || git -C "$repo" rev-parse "$commit")" "$transport" "$port" "${change//_/ }" >>"$build/MANIFEST.tsv"
done <<<"$variants"
[ -n "${XCPLITE_VERSIONS_BUILD_ONLY:-}" ] && exit 0
python=.venv/bin/python
[ -x "$python" ] || python=python3
COLDPHASE_XCPLITE_VERSIONS="$build" "$python" -m pytest -q -p no:cacheprovider -n 0 -rs \
    tests/xcp/test_xcplite_versions_live.py tests/xcp/test_xcplite_version_a2ls.py
