"""What to measure over XCP: ``--measure`` options or a measurement file (INCA's "experiment").

``--measure IgnAngleAct,IgnAngleMbt@10ms``: the names before ``@`` share that raster (an
XCP event of the A2L, by name or number); without ``@`` each variable uses its A2L
default event (IF_DATA XCP DAQ_EVENT). Repeat the option for other rasters.

A measurement file is TOML::

    [xcp]                      # optional; command-line options win
    transport = "udp"          # can | udp | tcp
    host = "127.0.0.1"
    port = 5555

    [[measure]]
    name = "IgnAngleAct"       # or names = ["IgnAngleAct", "IgnAngleMbt"]
    raster = "10ms"            # optional
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from coldphase.tomlfile import TOMLDecodeError, loads as toml_loads
from coldphase.errors import BadInputError, os_reason

TRANSPORTS = ("can", "udp", "tcp")


@dataclass(frozen=True)
class MeasureRequest:
    name: str
    raster: str | None = None  # None: the A2L's default event for the variable


@dataclass
class Experiment:
    measures: list[MeasureRequest]
    xcp: dict[str, Any] = field(default_factory=dict)  # transport, host, port


def parse_measure_option(value: str) -> list[MeasureRequest]:
    """``A,B@10ms`` -> [A@10ms, B@10ms]; ``A,B`` -> default rasters."""
    names_part, at, after = value.partition("@")
    raster = after.strip() if at else None
    if at and not raster:
        raise BadInputError(f"--measure {value!r}: nothing after '@' (give a raster such as 10ms)")
    names = [n.strip() for n in names_part.split(",") if n.strip()]
    if not names:
        raise BadInputError(f"--measure {value!r}: no variable names")
    return [MeasureRequest(name, raster) for name in names]


def _measure_entries(data: dict[str, Any], origin: str) -> list[MeasureRequest]:
    entries = data.get("measure")
    if not isinstance(entries, list) or not entries:
        raise BadInputError(f"{origin}: no [[measure]] entries")
    requests: list[MeasureRequest] = []
    for index, entry in enumerate(entries, 1):
        if not isinstance(entry, dict):
            raise BadInputError(f"{origin}: measure #{index} is not a table")
        names = entry.get("names", [entry["name"]] if "name" in entry else [])
        raster = entry.get("raster")
        if not names or not all(isinstance(n, str) and n for n in names):
            raise BadInputError(f"{origin}: measure #{index} needs name = \"...\" or names = [...]")
        if raster is not None and not (isinstance(raster, str) and raster):
            raise BadInputError(f"{origin}: measure #{index}: raster must be a string such as \"10ms\"")
        requests.extend(MeasureRequest(n, raster) for n in names)
    return requests


def _xcp_table(data: dict[str, Any], origin: str) -> dict[str, Any]:
    xcp = data.get("xcp", {})
    if not isinstance(xcp, dict):
        raise BadInputError(f"{origin}: [xcp] must be a table")
    unknown = set(xcp) - {"transport", "host", "port", "seed_key"}
    if unknown:
        raise BadInputError(f"{origin}: unknown [xcp] keys: {', '.join(sorted(unknown))}")
    if "transport" in xcp and xcp["transport"] not in TRANSPORTS:
        raise BadInputError(f"{origin}: [xcp] transport must be one of {', '.join(TRANSPORTS)}")
    if "port" in xcp and not (isinstance(xcp["port"], int) and 0 < xcp["port"] < 65536):
        raise BadInputError(f"{origin}: [xcp] port must be an integer 1..65535")
    if "seed_key" in xcp and not isinstance(xcp["seed_key"], str):
        raise BadInputError(f"{origin}: [xcp] seed_key must be a library's path or module:function")
    return dict(xcp)


def load_experiment(path: str | Path) -> Experiment:
    """Read a measurement file; any problem with it is a one-line BadInputError."""
    path = Path(path)
    try:
        data = toml_loads(path.read_text())
    except OSError as error:
        raise BadInputError(f"cannot read measurement file {path}: {os_reason(error)}") from error
    except UnicodeDecodeError:
        raise BadInputError(f"{path}: not a text file") from None
    except TOMLDecodeError as error:
        raise BadInputError(f"{path}: not valid TOML: {error}") from error
    return Experiment(_measure_entries(data, str(path)), _xcp_table(data, str(path)))
