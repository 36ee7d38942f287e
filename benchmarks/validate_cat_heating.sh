#!/usr/bin/env bash
# The paper's validation of its catalyst model, end to end on the simulated car (about 10 minutes):
# record an FTP-75 with the ECU's own calibration; switch catalyst heating off with `daq calibrate
# --set CatHeatEnable=0` while the car waits for the recorder; record again; compare the first
# report's catalyst rows with the measured difference of the two cold phases
# (`postproc report --validate-against`). Output: out/validation/{on,off}/ and the figures on stderr.
# FROM_IMAGE=1: as the paper did it in INCA, on a dataset: catalyst heating switched off offline in the
# ECU's image (`daq calibrate --image dbc/ecu.hex --set CatHeatEnable=0 --out heating-off.hex`), and that
# image downloaded to the waiting car (`--download`, checked by BUILD_CHECKSUM).
set -euo pipefail
cd "$(dirname "$0")/.."
export PATH="$PWD/.venv/bin:$PATH"
SPEEDUP=${SPEEDUP:-10}
free_port() { .venv/bin/python -c 'import socket; s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM); s.bind(("", 0)); print(s.getsockname()[1])'; }
OUT=out/validation
mkdir -p "$OUT"
trap 'kill $(jobs -p) 2>/dev/null || true' EXIT

record() {  # record NAME [daq calibrate options...]: one FTP-75, the calibration applied before it starts
    local name=$1; shift
    local group=239.74.163.$((30 + RANDOM % 200)) port xcp
    xcp=$(free_port)
    export CAN_CONFIG="{\"port\": $(free_port)}"
    daq simulate --interface udp_multicast --channel "$group" --speedup "$SPEEDUP" --xcp udp --xcp-port "$xcp" \
        --start-delay 300 --truth "$OUT/$name.mcap" --test-sheet "$OUT/$name.test.toml" --quiet &
    local car=$!
    for _ in $(seq 600); do grep -qi ":$(printf %04X "$xcp") " /proc/net/udp && break; kill -0 "$car"; sleep 0.1; done
    if [ $# -gt 0 ]; then daq calibrate --a2l dbc/ecu.a2l --xcp udp --xcp-port "$xcp" "$@"; fi
    daq record --interface udp_multicast --channel "$group" --dbc dbc/vehicle.dbc --out "$OUT/$name.mcap" --force \
        --time-scale "$SPEEDUP" --a2l dbc/ecu.a2l --xcp udp --xcp-port "$xcp" --calibration-snapshot all \
        --measure IgnAngleAct,IgnAngleMbt,ExhValveOpen,LambdaAct,InjFuelMassFlow@10ms --measure CatHeatActive@100ms \
        --quiet &
    local recorder=$!
    wait "$car"
    sleep 2
    kill -TERM "$recorder"
    wait "$recorder" || [ $? -eq 130 ]
}

record on --get CatHeatEnable
if [ "${FROM_IMAGE:-0}" = 1 ]; then
    daq calibrate --a2l dbc/ecu.a2l --image dbc/ecu.hex --set CatHeatEnable=0 --out "$OUT/heating-off.hex" --force
    record off --download "$OUT/heating-off.hex" --get CatHeatEnable --save "$OUT/off.dcm"
else
    record off --set CatHeatEnable=0 --save "$OUT/off.dcm"
fi
postproc report "$OUT/off.mcap" --out "$OUT/off" --quiet --force
postproc report "$OUT/on.mcap" --out "$OUT/on" --force --validate-against "$OUT/off.mcap"
.venv/bin/python - "$OUT" <<'PY'
import json, sys
out = sys.argv[1]
v = json.load(open(f"{out}/on/summary.json"))["validation"]
on, off = (json.load(open(f"{out}/{n}.truth.json")) for n in ("on", "off"))
true_share = on["share_pct"]["catalyst_ignition"] + on["share_pct"]["catalyst_evvt"]
true_diff = on["increase_pct"] - off["increase_pct"]
print(f"truth: catalyst share {true_share:.2f} %, difference of the true cold-phase increases {true_diff:.2f} %")
print(f"report catalyst rows {v['catalyst_share_pct']:.2f} % {v['catalyst_interval_pct']} "
      f"(truth {v['catalyst_share_pct'] - true_share:+.2f} pt); measured difference {v['measured_difference_pct']:.2f} % "
      f"{v['difference_interval_pct']} (against the true share {v['measured_difference_pct'] - true_share:+.2f} pt, "
      f"against the true difference {v['measured_difference_pct'] - true_diff:+.2f} pt); agree: {v['agree']}")
json.dump({"validation": v, "true_catalyst_share_pct": true_share, "true_difference_pct": true_diff},
          open(f"{out}/validation.json", "w"), indent=1)
PY
