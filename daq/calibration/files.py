"""A parameter file by its suffix: ``.toml`` (``daq.calibration.params``) or ``.dcm`` (``daq.calibration.dcm``).

Above both formats, so DCM builds on the parameter records without the records' module importing it back.
"""

from __future__ import annotations

from pathlib import Path

from coldphase.errors import BadInputError, DiskFullError, os_reason
from daq.calibration import dcm, dcm_text
from daq.calibration.params import Parameter, toml_dumps, toml_loads


def read_file(path: Path) -> list[Parameter]:
    """A parameter file by its suffix: .dcm or .toml."""
    suffix = path.suffix.lower()
    if suffix == ".dcm":
        return dcm.read(path)
    if suffix != ".toml":
        raise BadInputError(f"{path}: a parameter file is .toml or .dcm")
    try:
        return toml_loads(path.read_text(), str(path))
    except OSError as error:
        raise BadInputError(f"cannot read {path}: {os_reason(error)}") from None


def write_file(path: Path, parameters: list[Parameter], comment: str = "") -> None:
    suffix = path.suffix.lower()
    if suffix not in (".dcm", ".toml"):
        raise BadInputError(f"--save {path}: a parameter file is .toml or .dcm")
    text = dcm.dumps(parameters, comment) if suffix == ".dcm" else toml_dumps(parameters, comment)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text, encoding=dcm_text.encoding(text) if suffix == ".dcm" else "utf-8")
    except OSError as error:
        raise DiskFullError(f"cannot write {path}: {os_reason(error)}") from None
