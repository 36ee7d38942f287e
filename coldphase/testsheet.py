"""The test metadata file (``NAME.test.toml``): what a run is and what the emissions lab's bags measured.

Python reads TOML (tomllib) but cannot write it; the metadata is two levels of plain
keys, so a few lines here write it rather than another dependency.
"""

from __future__ import annotations

from pathlib import Path

from coldphase.tomlfile import TOMLDecodeError, loads as toml_loads
from coldphase.errors import BadInputError


def _value(v: object) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, (int, float)):
        return repr(v)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_value(x) for x in v) + "]"
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def dumps(meta: dict[str, dict]) -> str:
    lines = []
    for table, values in meta.items():
        lines.append(f"[{table}]")
        lines.extend(f"{key} = {_value(value)}" for key, value in values.items())
        lines.append("")
    return "\n".join(lines)


def loads(text: str, where: str = "test metadata") -> dict:
    try:
        return toml_loads(text)
    except TOMLDecodeError as error:
        raise BadInputError(f"malformed TOML in {where}: {error}") from None


JOURNAL_SUFFIX = ".journal.mcap"  # NAME.mf4.journal.mcap: the .mf4 writer's crash-safe journal


def run_stem(run_path: str | Path) -> Path:
    """``runs/NAME.mcap``, ``runs/NAME.mf4`` or its journal ``runs/NAME.mf4.journal.mcap`` -> ``runs/NAME``."""
    p = Path(run_path)
    name = p.name[: -len(JOURNAL_SUFFIX)] if p.name.lower().endswith(JOURNAL_SUFFIX) else p.name
    return p.with_name(name.rsplit(".", 1)[0])


def sidecar_path(run_path: str | Path) -> Path:
    """The test sheet beside a run: ``runs/NAME.test.toml``."""
    return run_stem(run_path).with_name(run_stem(run_path).name + ".test.toml")


def truth_path(run_path: str | Path) -> Path:
    """The simulator's truth beside a run: ``runs/NAME.truth.json``."""
    return run_stem(run_path).with_name(run_stem(run_path).name + ".truth.json")
