"""XCP error codes (ASAM MCD-1 XCP part 2, ERR packet) and the exception a command raises."""

from __future__ import annotations

ERR_CMD_SYNCH = 0x00
ERR_CMD_BUSY = 0x10
ERR_DAQ_ACTIVE = 0x11
ERR_CMD_UNKNOWN = 0x20
ERR_CMD_SYNTAX = 0x21
ERR_OUT_OF_RANGE = 0x22
ERR_WRITE_PROTECTED = 0x23
ERR_ACCESS_DENIED = 0x24
ERR_ACCESS_LOCKED = 0x25
ERR_PAGE_NOT_VALID = 0x26
ERR_MODE_NOT_VALID = 0x27
ERR_SEGMENT_NOT_VALID = 0x28
ERR_SEQUENCE = 0x29
ERR_DAQ_CONFIG = 0x2A
ERR_MEMORY_OVERFLOW = 0x30
ERR_GENERIC = 0x31


class XcpCommandError(Exception):
    """A command the slave refuses: answered with ERR (0xFE) and ``code``."""

    def __init__(self, code: int, reason: str = "") -> None:
        super().__init__(f"XCP error 0x{code:02X}: {reason}")
        self.code = code
