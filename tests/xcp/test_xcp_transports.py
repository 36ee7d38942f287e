"""The slave's transport layers on real sockets and a python-can virtual bus (XCP part 3 framing)."""

from __future__ import annotations

import socket
import struct
import time
import uuid

import can
import pytest

from daq.sim.ecu.a2l_gen import CAN_ID_MASTER, CAN_ID_SLAVE, generate_a2l
from daq.sim.ecu.memory import RAM_BASE, EcuMemory
from daq.sim.ecu.xcp_slave import XcpSlave


def eth(packet: bytes, ctr: int = 0) -> bytes:
    return struct.pack("<HH", len(packet), ctr) + packet


def split(data: bytes) -> list[bytes]:
    packets = []
    while data:
        length = struct.unpack_from("<H", data)[0]
        packets.append(data[4:4 + length])
        data = data[4 + length:]
    return packets


@pytest.fixture
def slave():
    memory = EcuMemory()
    memory.write_values({"IgnAngleAct": 7.5})
    result = XcpSlave(memory, generate_a2l())
    yield result
    result.close()


def daq_setup_packets() -> list[bytes]:
    """FREE_DAQ .. START_STOP_DAQ_LIST(start): one list on event 0 with IgnAngleAct."""
    return [b"\xd6", b"\xd5\x00\x01\x00", b"\xd4\x00\x00\x00\x01", b"\xd3\x00\x00\x00\x00\x01",
            b"\xe2\x00\x00\x00\x00\x00", b"\xe1\xff\x04\x00" + struct.pack("<I", RAM_BASE),
            b"\xe0\x10\x00\x00\x00\x00\x01\x00", b"\xde\x01\x00\x00"]


def test_udp_framing_several_packets_per_datagram_and_dtos(slave: XcpSlave) -> None:
    port = slave.serve_udp("127.0.0.1", 0)
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as sock:
        sock.settimeout(2)
        sock.sendto(eth(b"\xff\x00", 1), ("127.0.0.1", port))
        (connect,) = split(sock.recv(2048))
        assert connect[:2] == b"\xff\x05"
        # three commands in one datagram: three responses, counters counting up
        sock.sendto(b"".join(eth(p, i) for i, p in enumerate((b"\xfd", b"\xc9", b"\xfc"))), ("127.0.0.1", port))
        replies = []
        while len(replies) < 3:
            replies += split(sock.recv(2048))
        assert replies == [b"\xff\x00\x00\x00\x00\x00", b"\xfe\x20", b"\xfe\x00"]
        for packet in daq_setup_packets():
            sock.sendto(eth(packet), ("127.0.0.1", port))
            assert split(sock.recv(2048))[0][0] == 0xFF
        slave.trigger_event(0, 123_000)
        (dto,) = split(sock.recv(2048))
        assert dto == b"\x00" + struct.pack("<If", 123, 7.5)  # PID 0, 123 us, the float


def test_tcp_stream_reassembly_and_reset_closes_the_connection(slave: XcpSlave) -> None:
    port = slave.serve_tcp("127.0.0.1", 0)
    with socket.create_connection(("127.0.0.1", port), timeout=2) as sock:
        framed = eth(b"\xff\x00") + eth(b"\xfd")
        sock.sendall(framed[:3])  # split mid-header: the slave must wait for the rest
        time.sleep(0.05)
        sock.sendall(framed[3:])
        data = b""
        while len(data) < 4 + 8 + 4 + 6:
            data += sock.recv(2048)
        assert [p[0] for p in split(data)] == [0xFF, 0xFF]
        slave.reset()
        assert split(sock.recv(2048)) == [b"\xfd\x07"]  # EV_SESSION_TERMINATED, then the ECU reboots:
        assert sock.recv(2048) == b""  # the connection is gone
    with socket.create_connection(("127.0.0.1", port), timeout=2) as sock:  # and it accepts a new one
        sock.sendall(eth(b"\xff\x00"))
        assert split(sock.recv(2048))[0][:2] == b"\xff\x05"


def test_can_ids_and_one_packet_per_frame(slave: XcpSlave) -> None:
    channel = f"xcp-{uuid.uuid4()}"
    with can.Bus(interface="virtual", channel=channel) as ecu_bus, \
            can.Bus(interface="virtual", channel=channel) as tester:
        slave.serve_can(ecu_bus, CAN_ID_MASTER, CAN_ID_SLAVE)

        def request(data: bytes, can_id: int = CAN_ID_MASTER) -> can.Message | None:
            tester.send(can.Message(arbitration_id=can_id, is_extended_id=False, data=data))
            return tester.recv(0.5)

        assert request(b"\xff\x00", can_id=0x123) is None  # not our id: ignored
        reply = request(b"\xff\x00")
        assert reply.arbitration_id == CAN_ID_SLAVE and bytes(reply.data) == b"\xff\x05\xc0\x08\x08\x00\x01\x01"
        assert bytes(request(b"\xfd\x00\x00\x00\x00\x00\x00\x00").data) == b"\xff\x00\x00\x00\x00\x00"  # padded
        # ODT 0 holds only the timestamp on CAN (8 - PID - 4 = 3 bytes < a float): the float goes to ODT 1
        for packet in (b"\xd6", b"\xd5\x00\x01\x00", b"\xd4\x00\x00\x00\x02", b"\xd3\x00\x00\x00\x00\x00",
                       b"\xd3\x00\x00\x00\x01\x01", b"\xe2\x00\x00\x00\x01\x00",
                       b"\xe1\xff\x04\x00" + struct.pack("<I", RAM_BASE), b"\xe0\x10\x00\x00\x00\x00\x01\x00"):
            assert request(packet).data[0] == 0xFF
        assert bytes(request(b"\xde\x01\x00\x00").data) == b"\xff\x00"
        slave.trigger_event(0, 5_000)
        frames = [tester.recv(0.5), tester.recv(0.5)]
        assert [f.arbitration_id for f in frames] == [CAN_ID_SLAVE, CAN_ID_SLAVE]
        assert [bytes(f.data) for f in frames] == [b"\x00" + struct.pack("<I", 5), b"\x01" + struct.pack("<f", 7.5)]
