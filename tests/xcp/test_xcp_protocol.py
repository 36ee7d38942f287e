"""The slave's protocol layer, byte by byte against ASAM MCD-1 XCP 1.x part 2."""

from __future__ import annotations

import struct

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from daq.sim.ecu.a2l_gen import generate_a2l
from daq.sim.ecu.memory import ECU_VARIABLES, RAM_BASE, RAM_SIZE, EcuMemory
from daq.sim.ecu.xcp_slave.clock import EcuClock
from daq.sim.ecu.xcp_slave.protocol import ProtocolSession, SessionLimits

ERR_CMD_SYNCH, ERR_DAQ_ACTIVE, ERR_CMD_UNKNOWN, ERR_CMD_SYNTAX = 0x00, 0x11, 0x20, 0x21
ERR_OUT_OF_RANGE, ERR_ACCESS_DENIED, ERR_SEQUENCE, ERR_DAQ_CONFIG, ERR_MEMORY_OVERFLOW = 0x22, 0x24, 0x29, 0x2A, 0x30
VAR = {v.name: v for v in ECU_VARIABLES}


def err(code: int) -> list[bytes]:
    return [bytes((0xFE, code))]


OK = [b"\xff"]


@pytest.fixture
def memory() -> EcuMemory:
    memory = EcuMemory()
    memory.write_values({"IgnAngleAct": 12.5, "IgnAngleMbt": 30.0, "ExhValveOpen": -4.0, "LambdaAct": 1.0,
                         "InjFuelMassFlow": 0.75, "CatHeatActive": 1})
    return memory


def session(memory: EcuMemory, limits: SessionLimits = SessionLimits.for_ethernet()) -> ProtocolSession:
    return ProtocolSession(memory, generate_a2l(), EcuClock(), limits)


@pytest.fixture
def s(memory: EcuMemory) -> ProtocolSession:
    result = session(memory)
    assert result.handle(b"\xff\x00")[0][0] == 0xFF
    return result


def cmd(code: int, fmt: str = "", *args: int) -> bytes:
    return bytes((code,)) + struct.pack("<" + fmt, *args)


def configure(s: ProtocolSession, entries: list[tuple[int, int]], event: int = 0, prescaler: int = 1) -> None:
    """One DAQ list, one ODT holding ``entries`` (address, size), on ``event``."""
    assert s.handle(cmd(0xD6)) == OK  # FREE_DAQ
    assert s.handle(cmd(0xD5, "BH", 0, 1)) == OK  # ALLOC_DAQ 1
    assert s.handle(cmd(0xD4, "BHB", 0, 0, 1)) == OK  # ALLOC_ODT list 0: 1
    assert s.handle(cmd(0xD3, "BHBB", 0, 0, 0, len(entries))) == OK  # ALLOC_ODT_ENTRY
    assert s.handle(cmd(0xE2, "BHBB", 0, 0, 0, 0)) == OK  # SET_DAQ_PTR 0/0/0
    for address, size in entries:
        assert s.handle(cmd(0xE1, "BBBI", 0xFF, size, 0, address)) == OK  # WRITE_DAQ
    assert s.handle(cmd(0xE0, "BHHBB", 0x10, 0, event, prescaler, 0)) == OK  # SET_DAQ_LIST_MODE, timestamps


def test_connect_response_layout(memory: EcuMemory) -> None:
    fresh = session(memory)
    # RES, RESOURCE=CAL/PAG|DAQ, COMM_MODE_BASIC=optional|slave block|Intel|byte, MAX_CTO, MAX_DTO (LE), versions
    assert fresh.handle(b"\xff\x00") == [bytes([0xFF, 0x05, 0xC0, 255]) + struct.pack("<H", 1468) + b"\x01\x01"]
    can = session(memory, SessionLimits.for_can())
    assert can.handle(b"\xff\x00") == [bytes([0xFF, 0x05, 0xC0, 8, 8, 0, 1, 1])]


def test_silent_while_disconnected(memory: EcuMemory) -> None:
    fresh = session(memory)
    assert fresh.handle(cmd(0xFD)) == []  # GET_STATUS before CONNECT: no answer at all
    assert fresh.handle(b"\x00") == []
    fresh.handle(b"\xff\x00")
    assert fresh.handle(cmd(0xFE)) == OK  # DISCONNECT
    assert fresh.handle(cmd(0xFD)) == []


def test_error_codes(s: ProtocolSession) -> None:
    ign = VAR["IgnAngleAct"].address
    assert s.handle(b"\xc9") == err(ERR_CMD_UNKNOWN)  # not implemented
    assert s.handle(cmd(0xFC)) == err(ERR_CMD_SYNCH)  # SYNCH is answered with ERR_CMD_SYNCH
    assert s.handle(b"\xf4\x04") == err(ERR_CMD_SYNTAX)  # SHORT_UPLOAD without address
    assert s.handle(cmd(0xF4, "BBBI", 4, 0, 0, RAM_BASE + RAM_SIZE - 2)) == err(ERR_ACCESS_DENIED)
    assert s.handle(cmd(0xF4, "BBBI", 4, 0, 0, 0x100)) == err(ERR_ACCESS_DENIED)
    assert s.handle(cmd(0xF4, "BBBI", 255, 0, 0, ign)) == err(ERR_OUT_OF_RANGE)  # > MAX_CTO - 1
    assert s.handle(cmd(0xF4, "BBBI", 4, 0, 1, ign)) == err(ERR_OUT_OF_RANGE)  # address extension 1
    assert s.handle(cmd(0xFA, "B", 3)) == err(ERR_OUT_OF_RANGE)  # GET_ID URL: not offered
    assert s.handle(cmd(0xF5, "B", 0)) == err(ERR_OUT_OF_RANGE)  # UPLOAD of nothing
    assert s.handle(cmd(0xD7, "BH", 0, 2)) == err(ERR_OUT_OF_RANGE)  # event 2 does not exist


def test_short_upload_and_upload_read_memory(s: ProtocolSession, memory: EcuMemory) -> None:
    ign = VAR["IgnAngleAct"].address
    assert s.handle(cmd(0xF4, "BBBI", 4, 0, 0, ign)) == [b"\xff" + struct.pack("<f", 12.5)]
    assert s.handle(cmd(0xF6, "BBBI", 0, 0, 0, ign + 4)) == OK  # SET_MTA
    assert s.handle(cmd(0xF5, "B", 8)) == [b"\xff" + struct.pack("<ff", 30.0, -4.0)]
    assert s.handle(cmd(0xF5, "B", 4)) == [b"\xff" + struct.pack("<f", 1.0)]  # MTA post-incremented


def test_get_id_uploads_the_a2l_in_block_mode(memory: EcuMemory) -> None:
    can = session(memory, SessionLimits.for_can())
    can.handle(b"\xff\x00")
    assert can.handle(cmd(0xFA, "B", 1)) == [b"\xff\x00\x00\x00" + struct.pack("<I", 3)]
    assert can.handle(cmd(0xF5, "B", 3)) == [b"\xffecu"]
    a2l = generate_a2l().encode("latin-1")
    (response,) = can.handle(cmd(0xFA, "B", 4))
    assert struct.unpack_from("<I", response, 4)[0] == len(a2l)
    received = b""
    while len(received) < len(a2l):
        packets = can.handle(cmd(0xF5, "B", min(255, len(a2l) - len(received))))
        assert all(p[0] == 0xFF and len(p) <= 8 for p in packets)  # block mode: MAX_CTO-sized RES packets
        received += b"".join(p[1:] for p in packets)
    assert received == a2l


def test_status_and_info_commands(s: ProtocolSession) -> None:
    assert s.handle(cmd(0xFD)) == [bytes([0xFF, 0, 0, 0, 0, 0])]
    # COMM_MODE_INFO: master block mode (DOWNLOAD_NEXT), MAX_BS 32, MIN_ST 0, queue 0, driver 1.0
    assert s.handle(cmd(0xFB)) == [bytes([0xFF, 0, 0x01, 0, 32, 0, 0, 0x10])]
    # DAQ_PROPERTIES dynamic|prescaler|timestamps, MAX_DAQ 8, 2 events, MIN_DAQ 0, key byte 0
    assert s.handle(cmd(0xDA)) == [bytes([0xFF, 0x13]) + struct.pack("<HHBB", 8, 2, 0, 0)]
    # granularity 1, MAX_ODT_ENTRY_SIZE 255, STIM 1/0, TIMESTAMP_MODE 1us|fixed|4 bytes, 1 tick
    assert s.handle(cmd(0xD9)) == [bytes([0xFF, 1, 255, 1, 0, 0x3C]) + struct.pack("<H", 1)]
    # event 1: DAQ, consistency per DAQ list, MAX_DAQ_LIST 0xFF, name length 5, cycle 100, unit 1 ms, priority 1
    assert s.handle(cmd(0xD7, "BH", 0, 1)) == [bytes([0xFF, 0x44, 0xFF, 5, 100, 6, 1])]
    assert s.handle(cmd(0xF5, "B", 5)) == [b"\xff100ms"]


def test_max_daq_can_count_the_allocated_lists(memory: EcuMemory) -> None:
    """The standard's reading for dynamic DAQ: MAX_DAQ = MIN_DAQ + lists allocated so far."""
    s = session(memory, SessionLimits(max_cto=255, max_dto=1468, max_daq=3, max_daq_counts_allocated=True))
    s.handle(b"\xff\x00")
    assert s.handle(cmd(0xDA)) == [bytes([0xFF, 0x13]) + struct.pack("<HHBB", 0, 2, 0, 0)]  # MAX_DAQ = MIN_DAQ = 0
    assert s.handle(cmd(0xD6)) == OK and s.handle(cmd(0xD5, "BH", 0, 2)) == OK  # FREE_DAQ, ALLOC_DAQ 2
    assert s.handle(cmd(0xDA)) == [bytes([0xFF, 0x13]) + struct.pack("<HHBB", 2, 2, 0, 0)]
    assert s.handle(cmd(0xD6)) == OK and s.handle(cmd(0xD5, "BH", 0, 4)) == err(ERR_MEMORY_OVERFLOW)  # > 3


def test_allocation_sequence_errors(s: ProtocolSession) -> None:
    assert s.handle(cmd(0xD6)) == OK
    assert s.handle(cmd(0xD4, "BHB", 0, 0, 1)) == err(ERR_SEQUENCE)  # ALLOC_ODT before ALLOC_DAQ
    assert s.handle(cmd(0xD5, "BH", 0, 9)) == err(ERR_MEMORY_OVERFLOW)  # > MAX_DAQ 8
    assert s.handle(cmd(0xD5, "BH", 0, 2)) == OK
    assert s.handle(cmd(0xD3, "BHBB", 0, 0, 0, 1)) == err(ERR_SEQUENCE)  # entries before ODTs
    assert s.handle(cmd(0xD4, "BHB", 0, 2, 1)) == err(ERR_OUT_OF_RANGE)  # no list 2
    assert s.handle(cmd(0xD4, "BHB", 0, 0, 2)) == OK
    assert s.handle(cmd(0xD3, "BHBB", 0, 0, 0, 3)) == OK
    assert s.handle(cmd(0xD4, "BHB", 0, 1, 1)) == err(ERR_SEQUENCE)  # ODTs after entries
    assert s.handle(cmd(0xD5, "BH", 0, 1)) == err(ERR_SEQUENCE)  # ALLOC_DAQ without FREE_DAQ
    assert s.handle(cmd(0xD3, "BHBB", 0, 0, 5, 1)) == err(ERR_OUT_OF_RANGE)  # no ODT 5
    assert s.handle(cmd(0xE1, "BBBI", 0xFF, 4, 0, RAM_BASE)) == err(ERR_SEQUENCE)  # WRITE_DAQ without pointer
    assert s.handle(cmd(0xE2, "BHBB", 0, 0, 0, 3)) == err(ERR_OUT_OF_RANGE)  # entry 3 of 3
    assert s.handle(cmd(0xE2, "BHBB", 0, 0, 0, 0)) == OK
    assert s.handle(cmd(0xE1, "BBBI", 0xFF, 4, 0, RAM_BASE + RAM_SIZE)) == err(ERR_ACCESS_DENIED)
    assert s.handle(cmd(0xE1, "BBBI", 0x03, 1, 0, RAM_BASE)) == err(ERR_OUT_OF_RANGE)  # bit-wise entry
    assert s.handle(cmd(0xE0, "BHHBB", 0x10, 0, 7, 1, 0)) == err(ERR_OUT_OF_RANGE)  # no event 7
    assert s.handle(cmd(0xE0, "BHHBB", 0x10, 0, 0, 0, 0)) == err(ERR_OUT_OF_RANGE)  # prescaler 0
    assert s.handle(cmd(0xDE, "BH", 1, 1)) == err(ERR_DAQ_CONFIG)  # list 1: no ODTs, no event


def test_odt_capacity_is_enforced(memory: EcuMemory) -> None:
    can = session(memory, SessionLimits.for_can())
    can.handle(b"\xff\x00")
    for packet in (cmd(0xD5, "BH", 0, 1), cmd(0xD4, "BHB", 0, 0, 2), cmd(0xD3, "BHBB", 0, 0, 0, 1),
                   cmd(0xD3, "BHBB", 0, 0, 1, 2), cmd(0xE2, "BHBB", 0, 0, 0, 0)):
        assert can.handle(packet) == OK
    # ODT 0 on CAN: 8 bytes - PID - 4-byte timestamp = 3 bytes
    assert can.handle(cmd(0xE1, "BBBI", 0xFF, 4, 0, RAM_BASE)) == err(ERR_DAQ_CONFIG)
    assert can.handle(cmd(0xE1, "BBBI", 0xFF, 3, 0, RAM_BASE)) == OK
    assert can.handle(cmd(0xE2, "BHBB", 0, 0, 1, 0)) == OK
    assert can.handle(cmd(0xE1, "BBBI", 0xFF, 8, 0, RAM_BASE)) == err(ERR_OUT_OF_RANGE)  # > MAX_ODT_ENTRY_SIZE 7
    assert can.handle(cmd(0xE1, "BBBI", 0xFF, 4, 0, RAM_BASE)) == OK
    assert can.handle(cmd(0xE1, "BBBI", 0xFF, 4, 0, RAM_BASE + 4)) == err(ERR_DAQ_CONFIG)  # 8 > 7 bytes


def test_dto_layout_timestamps_and_prescaler(s: ProtocolSession, memory: EcuMemory) -> None:
    ign, cat = VAR["IgnAngleAct"], VAR["CatHeatActive"]
    configure(s, [(ign.address, 4), (cat.address, 1)], event=1, prescaler=2)
    assert s.handle(cmd(0xDE, "BH", 2, 0)) == [b"\xff\x00"]  # select; FIRST_PID 0
    assert s.sample(1, 0) == []  # selected, not started
    assert s.handle(cmd(0xDD, "B", 1)) == OK  # START_STOP_SYNCH start selected
    assert s.handle(cmd(0xFD))[0][1] & 0x40  # GET_STATUS: DAQ running
    assert s.sample(0, 1000) == []  # another event
    assert s.sample(1, 1000) == []  # prescaler 2: every second occurrence
    expected = b"\x00" + struct.pack("<I", 2000) + struct.pack("<f", 12.5) + b"\x01"
    assert s.sample(1, 2000) == [expected]
    assert s.handle(cmd(0xE2, "BHBB", 0, 0, 0, 0)) == err(ERR_DAQ_ACTIVE)
    assert s.handle(cmd(0xDD, "B", 0)) == OK
    assert s.sample(1, 4000) == []


def test_reset_drops_connection_and_daq(s: ProtocolSession) -> None:
    configure(s, [(RAM_BASE, 4)])
    s.handle(cmd(0xDE, "BH", 1, 0))
    assert len(s.sample(0, 5)) == 1
    s.reset()
    assert s.sample(0, 6) == []
    assert s.handle(cmd(0xFD)) == []
    s.handle(b"\xff\x00")
    assert s.handle(cmd(0xDE, "BH", 1, 0)) == err(ERR_OUT_OF_RANGE)  # the configuration is gone


@settings(max_examples=60, deadline=None)
@given(st.lists(st.tuples(st.integers(0, RAM_SIZE - 8), st.integers(1, 8)), min_size=1, max_size=12),
       st.binary(min_size=RAM_SIZE, max_size=RAM_SIZE), st.integers(0, 2**32 - 1))
def test_dto_payload_is_the_memory_at_the_entries(entries, image, stamp) -> None:
    memory = EcuMemory()
    memory._image[:] = image  # arbitrary RAM contents
    s = session(memory)
    s.handle(b"\xff\x00")
    configure(s, [(RAM_BASE + offset, size) for offset, size in entries])
    s.handle(cmd(0xDE, "BH", 1, 0))
    (dto,) = s.sample(0, stamp)
    assert dto[0] == 0 and struct.unpack_from("<I", dto, 1)[0] == stamp
    assert dto[5:] == b"".join(image[o:o + n] for o, n in entries)
