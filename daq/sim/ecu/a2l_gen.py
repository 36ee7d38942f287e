"""Writes the simulated ECU's A2L (dbc/ecu.a2l) from the memory table in ``memory`` and the
calibration table in ``calibration``.

The A2L is generated, never hand-edited, so addresses and datatypes cannot drift from
what the slave serves (a test regenerates it and compares). It is self-contained: the
A2ML (the subset of ASAM's XCP 1.x meta-language that our IF_DATA uses) is embedded,
so A2L tools, pya2l included, need no ``.aml`` beside it. Run
``python -m daq.sim.ecu.a2l_gen > dbc/ecu.a2l`` after changing the table, and
``python -m daq.sim.ecu.a2l_gen --image dbc/ecu.hex`` for the calibration image beside it
(``daq/sim/ecu/cal_image.py``).
"""

from __future__ import annotations

import sys
from dataclasses import dataclass

from daq.sim.ecu.cal_struct import INSTANCE_NAME, MEMBERS, STRUCT_NAME, STRUCT_OFFSET, STRUCT_SIZE, CalMember
from daq.sim.ecu.calibration import (
    CAL_BASE,
    CAL_PARAMETERS,
    CAL_SIZE,
    EPK_ADDRESS,
    EPK_TEXT,
    PAGE_REFERENCE,
    PAGE_WORKING,
    CalParameter,
)
from daq.sim.ecu.memory import ECU_VARIABLES, RAM_BASE, RAM_SIZE, EcuVariable

A2L_NAME = "ecu"  # GET_ID type 1 answers this (A2L file name without path and extension)


@dataclass(frozen=True)
class EventSpec:
    """One XCP event channel of the ECU, as the A2L's IF_DATA XCP / DAQ / EVENT says."""

    name: str
    channel: int
    cycle: int
    unit_code: int  # XCP time unit code: 6 = 1 ms
    priority: int

    @property
    def cycle_ns(self) -> int:
        return self.cycle * 10 ** self.unit_code


EVENTS: tuple[EventSpec, ...] = (
    EventSpec("10ms", 0, 10, 6, 0),
    EventSpec("100ms", 1, 100, 6, 1),
)
EVENT_BY_NAME = {e.name: e for e in EVENTS}

# Transport parameters, shared by the slave's defaults and the IF_DATA blocks.
CAN_ID_MASTER = 0x7F0  # CMD/STIM, master -> slave; above every broadcast id of vehicle.dbc
CAN_ID_SLAVE = 0x7F1  # RES/ERR/EV/DAQ, slave -> master
CAN_BAUDRATE = 500_000
ETH_PORT = 5555
ETH_ADDRESS = "127.0.0.1"

# DAQ capabilities the slave reports at run time; written into the A2L too.
TIMESTAMP_TICKS = 1  # one tick = 1 us (UNIT_1US), 4-byte stamps: wraps after 71.6 min
MAX_DAQ = 8

_A2ML = r"""
  /begin A2ML
    block "IF_DATA" taggedunion if_data {
      "XCP" struct {
        taggedstruct {
          block "PROTOCOL_LAYER" struct {
            uint; uint; uint; uint; uint; uint; uint; uint;  /* version, T1..T7 [ms] */
            uchar;  /* MAX_CTO */
            uint;   /* MAX_DTO */
            enum { "BYTE_ORDER_MSB_LAST" = 0, "BYTE_ORDER_MSB_FIRST" = 1 };
            enum { "ADDRESS_GRANULARITY_BYTE" = 1, "ADDRESS_GRANULARITY_WORD" = 2, "ADDRESS_GRANULARITY_DWORD" = 4 };
            taggedstruct {
              ("OPTIONAL_CMD" enum {
                "GET_COMM_MODE_INFO" = 251, "GET_ID" = 250, "SET_MTA" = 246, "UPLOAD" = 245,
                "SHORT_UPLOAD" = 244, "SET_DAQ_PTR" = 226, "WRITE_DAQ" = 225,
                "SET_DAQ_LIST_MODE" = 224, "START_STOP_DAQ_LIST" = 222, "START_STOP_SYNCH" = 221,
                "GET_DAQ_CLOCK" = 220, "GET_DAQ_PROCESSOR_INFO" = 218, "GET_DAQ_RESOLUTION_INFO" = 217,
                "GET_DAQ_EVENT_INFO" = 215, "FREE_DAQ" = 214, "ALLOC_DAQ" = 213, "ALLOC_ODT" = 212,
                "ALLOC_ODT_ENTRY" = 211, "DOWNLOAD" = 240, "DOWNLOAD_NEXT" = 239, "SHORT_DOWNLOAD" = 237,
                "BUILD_CHECKSUM" = 243, "SET_CAL_PAGE" = 235, "GET_CAL_PAGE" = 234,
                "GET_PAG_PROCESSOR_INFO" = 233, "COPY_CAL_PAGE" = 228
              })*;
              "COMMUNICATION_MODE_SUPPORTED" taggedunion {
                "BLOCK" taggedstruct { "SLAVE"; "MASTER" struct { uchar; uchar; }; };
                "INTERLEAVED" uchar;
              };
            };
          };
          block "DAQ" struct {
            enum { "STATIC" = 0, "DYNAMIC" = 1 };
            uint;   /* MAX_DAQ */
            uint;   /* MAX_EVENT_CHANNEL */
            uchar;  /* MIN_DAQ */
            enum { "OPTIMISATION_TYPE_DEFAULT" = 0, "OPTIMISATION_TYPE_ODT_TYPE_16" = 1,
                   "OPTIMISATION_TYPE_ODT_TYPE_32" = 2, "OPTIMISATION_TYPE_ODT_TYPE_64" = 3,
                   "OPTIMISATION_TYPE_ODT_TYPE_ALIGNMENT" = 4, "OPTIMISATION_TYPE_MAX_ENTRY_SIZE" = 5 };
            enum { "ADDRESS_EXTENSION_FREE" = 0, "ADDRESS_EXTENSION_ODT" = 1, "ADDRESS_EXTENSION_DAQ" = 3 };
            enum { "IDENTIFICATION_FIELD_TYPE_ABSOLUTE" = 0, "IDENTIFICATION_FIELD_TYPE_RELATIVE_BYTE" = 1,
                   "IDENTIFICATION_FIELD_TYPE_RELATIVE_WORD" = 2,
                   "IDENTIFICATION_FIELD_TYPE_RELATIVE_WORD_ALIGNED" = 3 };
            enum { "GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE" = 1, "GRANULARITY_ODT_ENTRY_SIZE_DAQ_WORD" = 2,
                   "GRANULARITY_ODT_ENTRY_SIZE_DAQ_DWORD" = 4, "GRANULARITY_ODT_ENTRY_SIZE_DAQ_DLONG" = 8 };
            uchar;  /* MAX_ODT_ENTRY_SIZE_DAQ */
            enum { "NO_OVERLOAD_INDICATION" = 0, "OVERLOAD_INDICATION_PID" = 1, "OVERLOAD_INDICATION_EVENT" = 2 };
            taggedstruct {
              "PRESCALER_SUPPORTED";
              "RESUME_SUPPORTED";
              block "TIMESTAMP_SUPPORTED" struct {
                uint;  /* TIMESTAMP_TICKS */
                enum { "NO_TIME_STAMP" = 0, "SIZE_BYTE" = 1, "SIZE_WORD" = 2, "SIZE_DWORD" = 4 };
                enum { "UNIT_1NS" = 0, "UNIT_10NS" = 1, "UNIT_100NS" = 2, "UNIT_1US" = 3, "UNIT_10US" = 4,
                       "UNIT_100US" = 5, "UNIT_1MS" = 6, "UNIT_10MS" = 7, "UNIT_100MS" = 8, "UNIT_1S" = 9 };
                taggedstruct { "TIMESTAMP_FIXED"; };
              };
              "PID_OFF_SUPPORTED";
              (block "EVENT" struct {
                char[101];  /* name */
                char[9];    /* short name */
                uint;       /* channel number */
                enum { "DAQ" = 1, "STIM" = 2, "DAQ_STIM" = 3 };
                uchar;      /* MAX_DAQ_LIST */
                uchar;      /* TIME_CYCLE */
                uchar;      /* TIME_UNIT */
                uchar;      /* PRIORITY */
              })*;
            };
          };
          block "DAQ_EVENT" taggedunion {
            "FIXED_EVENT_LIST" taggedstruct { ("EVENT" uint)*; };
            "VARIABLE" taggedstruct {
              block "AVAILABLE_EVENT_LIST" taggedstruct { ("EVENT" uint)*; };
              block "DEFAULT_EVENT_LIST" taggedstruct { ("EVENT" uint)*; };
            };
          };
          block "SEGMENT" struct {
            uchar;  /* SEGMENT_NUMBER */
            uchar;  /* number of pages */
            uchar;  /* ADDRESS_EXTENSION */
            uchar;  /* COMPRESSION_METHOD */
            uchar;  /* ENCRYPTION_METHOD */
            taggedstruct {
              (block "PAGE" struct {
                uchar;  /* PAGE_NUMBER */
                enum { "ECU_ACCESS_NOT_ALLOWED" = 0, "ECU_ACCESS_WITHOUT_XCP_ONLY" = 1,
                       "ECU_ACCESS_WITH_XCP_ONLY" = 2, "ECU_ACCESS_DONT_CARE" = 3 };
                enum { "XCP_READ_ACCESS_NOT_ALLOWED" = 0, "XCP_READ_ACCESS_WITHOUT_ECU_ONLY" = 1,
                       "XCP_READ_ACCESS_WITH_ECU_ONLY" = 2, "XCP_READ_ACCESS_DONT_CARE" = 3 };
                enum { "XCP_WRITE_ACCESS_NOT_ALLOWED" = 0, "XCP_WRITE_ACCESS_WITHOUT_ECU_ONLY" = 1,
                       "XCP_WRITE_ACCESS_WITH_ECU_ONLY" = 2, "XCP_WRITE_ACCESS_DONT_CARE" = 3 };
              })*;
            };
          };
          block "XCP_ON_CAN" struct {
            uint;  /* XCP on CAN version */
            taggedstruct {
              "CAN_ID_BROADCAST" ulong;
              "CAN_ID_MASTER" ulong;
              "CAN_ID_SLAVE" ulong;
              "BAUDRATE" ulong;
              "SAMPLE_POINT" uchar;
              "MAX_DLC_REQUIRED";
            };
          };
          block "XCP_ON_UDP_IP" struct {
            uint;  /* XCP on UDP_IP version */
            uint;  /* PORT */
            taggedunion { "HOST_NAME" char[256]; "ADDRESS" char[15]; };
          };
          block "XCP_ON_TCP_IP" struct {
            uint;  /* XCP on TCP_IP version */
            uint;  /* PORT */
            taggedunion { "HOST_NAME" char[256]; "ADDRESS" char[15]; };
          };
        };
      };
    };
  /end A2ML
"""

_OPTIONAL_CMDS = (
    "GET_COMM_MODE_INFO", "GET_ID", "SET_MTA", "UPLOAD", "SHORT_UPLOAD", "SET_DAQ_PTR", "WRITE_DAQ",
    "SET_DAQ_LIST_MODE", "START_STOP_DAQ_LIST", "START_STOP_SYNCH", "GET_DAQ_CLOCK",
    "GET_DAQ_PROCESSOR_INFO", "GET_DAQ_RESOLUTION_INFO", "GET_DAQ_EVENT_INFO", "FREE_DAQ",
    "ALLOC_DAQ", "ALLOC_ODT", "ALLOC_ODT_ENTRY", "DOWNLOAD", "DOWNLOAD_NEXT", "SHORT_DOWNLOAD", "BUILD_CHECKSUM",
    "SET_CAL_PAGE", "GET_CAL_PAGE", "GET_PAG_PROCESSOR_INFO", "COPY_CAL_PAGE",
)

# Physical limits per datatype, for LOWER_LIMIT / UPPER_LIMIT.
_LIMITS = {"FLOAT32_IEEE": (-1e6, 1e6), "UBYTE": (0, 255), "UWORD": (0, 65535), "ULONG": (0, 4294967295)}


def _compu_method_name(var: EcuVariable) -> str:
    return f"CM_{var.name}"


def _measurement(var: EcuVariable) -> str:
    low, high = _LIMITS[var.datatype]
    event = EVENT_BY_NAME[var.raster]
    return f"""
    /begin MEASUREMENT {var.name} "{var.description}"
      {var.datatype} {_compu_method_name(var)} 0 0 {low} {high}
      ECU_ADDRESS 0x{var.address:08X}
      PHYS_UNIT "{var.unit}"
      /begin IF_DATA XCP
        /begin DAQ_EVENT VARIABLE
          /begin DEFAULT_EVENT_LIST EVENT 0x{event.channel:04X} /end DEFAULT_EVENT_LIST
        /end DAQ_EVENT
      /end IF_DATA
    /end MEASUREMENT"""


def _compu_method(var: EcuVariable) -> str:
    # Every contract variable is stored in physical units: the identity, written as
    # RAT_FUNC (the ASAM form tools evaluate most uniformly), so the recorder's
    # conversion path is always taken rather than special-cased.
    fmt = '"%8.3"' if var.datatype.startswith("FLOAT") else '"%3.0"'
    return f"""
    /begin COMPU_METHOD {_compu_method_name(var)} "{var.name} (identity)"
      RAT_FUNC {fmt} "{var.unit}"
      COEFFS 0 1 0 0 0 1
    /end COMPU_METHOD"""


def _characteristic(p: CalParameter) -> str:
    return f"""
    /begin CHARACTERISTIC {p.name} "{p.description}"
      VALUE 0x{p.address:08X} RL_{p.datatype} 0 CM_{p.name} {p.lower:g} {p.upper:g}
      PHYS_UNIT "{p.unit}"
    /end CHARACTERISTIC"""


def _cal_compu_method(p: CalParameter) -> str:
    # LINEAR: physical = factor * raw + offset, the conversion most ECU parameters have.
    digits = max(0, -int(f"{p.factor:e}".split("e")[1])) if p.datatype != "FLOAT32_IEEE" else 3
    return f"""
    /begin COMPU_METHOD CM_{p.name} "{p.name}: {p.factor:g} {p.unit} per bit, offset {p.phys_offset:g}"
      LINEAR "%8.{digits}" "{p.unit}"
      COEFFS_LINEAR {p.factor:g} {p.phys_offset:g}
    /end COMPU_METHOD"""


def _axis(axis: tuple[int, int, int]) -> str:
    offset, distance, points = axis
    return (f"""
        /begin AXIS_DESCR FIX_AXIS NO_INPUT_QUANTITY NO_COMPU_METHOD {points} {offset} \
{offset + distance * (points - 1)}
          FIX_AXIS_PAR_DIST {offset} {distance} {points}
        /end AXIS_DESCR""")


def _structure() -> str:
    """TYPEDEF_CHARACTERISTICs, the TYPEDEF_STRUCTURE of them and its INSTANCE (``cal_struct``)."""
    typedefs = "".join(f"""
    /begin COMPU_METHOD CM_{STRUCT_NAME}.{m.member} "{m.member}: {m.factor:g} {m.unit} per bit"
      LINEAR "%8.2" "{m.unit}"
      COEFFS_LINEAR {m.factor:g} 0
    /end COMPU_METHOD
    /begin TYPEDEF_CHARACTERISTIC {STRUCT_NAME}.{m.member} "{m.description}"
      {m.kind} RL_{m.datatype} 0 CM_{STRUCT_NAME}.{m.member} {m.lower:g} {m.upper:g}{_axes(m)}
    /end TYPEDEF_CHARACTERISTIC""" for m in MEMBERS)
    components = "".join(f"""
      /begin STRUCTURE_COMPONENT {m.member} {STRUCT_NAME}.{m.member} 0x{m.offset:X} /end STRUCTURE_COMPONENT"""
                         for m in MEMBERS)
    return f"""{typedefs}
    /begin TYPEDEF_STRUCTURE {STRUCT_NAME} "warm-up data (not read by the simulated strategy)" \
0x{STRUCT_SIZE:X}{components}
    /end TYPEDEF_STRUCTURE
    /begin INSTANCE {INSTANCE_NAME} "warm-up data" {STRUCT_NAME} 0x{CAL_BASE + STRUCT_OFFSET:08X} /end INSTANCE"""


def _axes(m: CalMember) -> str:
    return "".join(_axis(a) for a in (m.x_axis, m.y_axis) if a is not None)


def _record_layouts() -> str:
    types = sorted({p.datatype for p in CAL_PARAMETERS} | {m.datatype for m in MEMBERS})
    return "".join(f"""
    /begin RECORD_LAYOUT RL_{t}
      FNC_VALUES 1 {t} COLUMN_DIR DIRECT
    /end RECORD_LAYOUT""" for t in types)


def _event(event: EventSpec) -> str:
    return (f'        /begin EVENT "{event.name}" "{event.name}" 0x{event.channel:04X} DAQ 0xFF '
            f"{event.cycle} {event.unit_code} {event.priority} /end EVENT")


def _if_data_xcp() -> str:
    optional = "\n".join(f"          OPTIONAL_CMD {cmd}" for cmd in _OPTIONAL_CMDS)
    events = "\n".join(_event(e) for e in EVENTS)
    return f"""
    /begin IF_DATA XCP
      /begin PROTOCOL_LAYER
        0x0104 1000 2000 0 0 0 0 0 0xFF 0x05C4 BYTE_ORDER_MSB_LAST ADDRESS_GRANULARITY_BYTE
{optional}
          COMMUNICATION_MODE_SUPPORTED BLOCK SLAVE
      /end PROTOCOL_LAYER
      /begin DAQ
        DYNAMIC {MAX_DAQ} {len(EVENTS)} 0 OPTIMISATION_TYPE_DEFAULT ADDRESS_EXTENSION_FREE
        IDENTIFICATION_FIELD_TYPE_ABSOLUTE GRANULARITY_ODT_ENTRY_SIZE_DAQ_BYTE 0xFF NO_OVERLOAD_INDICATION
        PRESCALER_SUPPORTED
        /begin TIMESTAMP_SUPPORTED {TIMESTAMP_TICKS} SIZE_DWORD UNIT_1US TIMESTAMP_FIXED /end TIMESTAMP_SUPPORTED
{events}
      /end DAQ
      /begin XCP_ON_CAN
        0x0100
        CAN_ID_MASTER 0x{CAN_ID_MASTER:X}
        CAN_ID_SLAVE 0x{CAN_ID_SLAVE:X}
        BAUDRATE {CAN_BAUDRATE}
      /end XCP_ON_CAN
      /begin XCP_ON_UDP_IP 0x0100 {ETH_PORT} ADDRESS "{ETH_ADDRESS}" /end XCP_ON_UDP_IP
      /begin XCP_ON_TCP_IP 0x0100 {ETH_PORT} ADDRESS "{ETH_ADDRESS}" /end XCP_ON_TCP_IP
    /end IF_DATA"""


def generate_a2l(variables: tuple[EcuVariable, ...] = ECU_VARIABLES,
                 parameters: tuple[CalParameter, ...] = CAL_PARAMETERS) -> str:
    """The whole A2L text: MOD_PAR memory, IF_DATA XCP, compu methods, measurements, characteristics."""
    measurements = "".join(_measurement(v) for v in variables)
    compu_methods = "".join(_compu_method(v) for v in variables) + "".join(_cal_compu_method(p) for p in parameters)
    characteristics = _record_layouts() + "".join(_characteristic(p) for p in parameters) + _structure()
    return f"""ASAP2_VERSION 1 71
/* Generated by daq/sim/ecu/a2l_gen.py from daq/sim/ecu/memory.py: do not edit. */
/begin PROJECT coldphase "Simulated engine ECU of the coldphase test vehicle"
  /begin HEADER "XCP view of the simulated ECU"
    VERSION "1.0"
  /end HEADER
  /begin MODULE ColdphaseEcu "Engine control unit (simulated)"
{_A2ML}
    /begin MOD_COMMON ""
      BYTE_ORDER MSB_LAST
      ALIGNMENT_BYTE 1
      ALIGNMENT_WORD 1
      ALIGNMENT_LONG 1
      ALIGNMENT_FLOAT32_IEEE 1
    /end MOD_COMMON
    /begin MOD_PAR ""
      EPK "{EPK_TEXT}"
      ADDR_EPK 0x{EPK_ADDRESS:08X}
      /begin MEMORY_SEGMENT EcuRam "ECU RAM image"
        DATA RAM INTERN 0x{RAM_BASE:08X} 0x{RAM_SIZE:X} -1 -1 -1 -1 -1
      /end MEMORY_SEGMENT
      /begin MEMORY_SEGMENT EcuCal "calibration data: reference page 0 (flash), working page 1 (RAM)"
        DATA FLASH INTERN 0x{CAL_BASE:08X} 0x{CAL_SIZE:X} -1 -1 -1 -1 -1
        /begin IF_DATA XCP
          /begin SEGMENT 0 2 0 0 0
            /begin PAGE {PAGE_REFERENCE} ECU_ACCESS_DONT_CARE XCP_READ_ACCESS_DONT_CARE \
XCP_WRITE_ACCESS_NOT_ALLOWED /end PAGE
            /begin PAGE {PAGE_WORKING} ECU_ACCESS_DONT_CARE XCP_READ_ACCESS_DONT_CARE \
XCP_WRITE_ACCESS_DONT_CARE /end PAGE
          /end SEGMENT
        /end IF_DATA
      /end MEMORY_SEGMENT
      /begin MEMORY_SEGMENT EcuEpk "the EPK: the version of the calibration layout"
        DATA FLASH INTERN 0x{EPK_ADDRESS:08X} 0x{len(EPK_TEXT):X} -1 -1 -1 -1 -1
      /end MEMORY_SEGMENT
    /end MOD_PAR
{_if_data_xcp()}
{compu_methods}
{measurements}
{characteristics}
  /end MODULE
/end PROJECT
"""


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    if args[:1] == ["--image"] and len(args) == 2:
        from daq.sim.ecu.cal_image import write_image

        write_image(args[1])
        return 0
    sys.stdout.write(generate_a2l())
    return 0


if __name__ == "__main__":
    sys.exit(main())
