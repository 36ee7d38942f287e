"""Reading a user's TOML file (engine file, channel map) with every failure as one line."""

from __future__ import annotations

import tomllib
from pathlib import Path
from typing import Any

from coldphase.errors import BadInputError


def read_toml(path: Path, what: str) -> dict[str, Any]:
    """The parsed file; a missing, unreadable or malformed one is a ``BadInputError`` naming ``what`` it is."""
    try:
        return tomllib.loads(path.read_text())
    except FileNotFoundError:
        raise BadInputError(f"{what} {path}: no such file") from None
    except (OSError, UnicodeDecodeError) as error:
        raise BadInputError(f"cannot read {what} {path}: {error}") from None
    except tomllib.TOMLDecodeError as error:
        raise BadInputError(f"{what} {path}: not valid TOML: {error}") from None
