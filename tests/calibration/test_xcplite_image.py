"""Images against Vector's XCPlite ``hello_xcp`` (a real subprocess, an ECU this project did not write): its
working page uploaded into an image (its EPK "200" with it), a parameter changed offline in that image, the
image downloaded and checked by BUILD_CHECKSUM as XCPlite computes it (XCP_CRC_16_CITT), read back, and
``--diff`` against the ECU; an A2L of another version refused by the EPK the slave holds."""

from __future__ import annotations

import pytest

from tests.helpers.processes import daq
from tests.helpers.xcplite import running_slave

pytestmark = pytest.mark.xdist_group("xcplite")


@pytest.fixture(scope="module")
def slave(tmp_path_factory):
    with running_slave("udp", tmp_path_factory.mktemp("xcplite-image")) as s:
        yield s


def test_upload_change_offline_download_and_diff(slave, tmp_path):
    up = tmp_path / "xcplite.hex"
    done = daq("calibrate", *slave.xcp_args, "--upload-image", str(up))
    assert done.returncode == 0, done.stderr
    a2l = ["--a2l", str(slave.a2l)]
    read = daq("calibrate", *a2l, "--image", str(up), "--get", "params.counter_max")
    assert read.returncode == 0 and read.stdout.strip() == "params.counter_max = 1024", read.stderr

    new = tmp_path / "counter-600.s19"
    changed = daq("calibrate", *a2l, "--image", str(up), "--set", "params.counter_max=600", "--out", str(new))
    assert changed.returncode == 0, changed.stderr
    down = daq("calibrate", *slave.xcp_args, "--download", str(new), "--get", "params.counter_max")
    assert down.returncode == 0, down.stderr
    assert "downloaded segment params (12 bytes at 0x80010000) to the working page: BUILD_CHECKSUM " \
           "XCP_CRC_16_CITT" in down.stderr
    assert down.stdout.strip() == "params.counter_max = 600"

    same = daq("calibrate", *slave.xcp_args, "--diff", str(new), "ecu")
    assert same.returncode == 0 and same.stdout == "", same.stderr
    other = daq("calibrate", *slave.xcp_args, "--diff", str(up), "ecu")
    assert other.returncode == 1 and other.stdout.splitlines() == [
        "params.counter_max: A 1024, B 600, B - A -424"], other.stderr
    restore = daq("calibrate", *slave.xcp_args, "--download", str(up))
    assert restore.returncode == 0, restore.stderr


def test_another_a2l_version_is_refused_by_the_slaves_epk(slave, tmp_path):
    newer = tmp_path / slave.a2l.name
    newer.write_text(slave.a2l.read_text(encoding="latin-1").replace('EPK "200"', 'EPK "201"'), encoding="latin-1")
    (tmp_path / "XCP_104.aml").write_bytes((slave.folder / "XCP_104.aml").read_bytes())
    args = [a if a != str(slave.a2l) else str(newer) for a in slave.xcp_args]
    refused = daq("calibrate", *args, "--set", "params.counter_max=700")
    assert refused.returncode == 3 and refused.stderr.count("\n") == 1, refused.stderr
    assert "EPK mismatch at 0x80000000: hello_xcp_200.a2l says '201', the ECU (UDP 127.0.0.1:25555) holds '200'" \
        in refused.stderr
    read = daq("calibrate", *slave.xcp_args, "--get", "params.counter_max")
    assert read.stdout.strip() != "params.counter_max = 700"
