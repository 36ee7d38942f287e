"""Reading a user's TOML file (engine file, channel map) with every failure as one line; the TOML parser
every module reads with."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

if sys.version_info >= (3, 11):
    from tomllib import TOMLDecodeError, loads
else:  # Python 3.10 (Ubuntu 22.04's) has no tomllib: tomli is the same parser, published before it
    from tomli import TOMLDecodeError, loads

from coldphase.errors import BadInputError


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The parsed file; a missing, unreadable or malformed one is a ``BadInputError`` naming ``what`` it is."""
    try:
        return loads(path.read_text())
    except FileNotFoundError:
        raise BadInputError(f"{what} {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise BadInputError(f"cannot read {what} {path}: {error}") from None
    except TOMLDecodeError as error:
        raise BadInputError(f"{what} {path}: not valid TOML: {error}") from None
