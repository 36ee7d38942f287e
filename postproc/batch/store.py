"""DIR on disk: one Parquet part per finished run, the options, the consolidated table.

Each part is written to a temporary name and renamed into DIR/results/, so a part is
there complete or not at all, whenever the batch is stopped; a resumed batch lists the
parts and skips runs whose part says ``ok`` for the same file size and time. A run's
part is named after its path, so a run retried or re-run replaces its row, never adds one.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import pyarrow as pa
import pyarrow.parquet as pq

from coldphase.errors import BadInputError, DiskFullError
from postproc.batch.runs import RunRef
from postproc.batch.schema import SCHEMA
from postproc.batch.task import BatchOptions

RESULTS = "results"
OPTIONS_NAME = "batch.json"
TABLE_NAME = "fleet.parquet"


class ResultStore:
    def __init__(self, out: Path, options: BatchOptions) -> None:
        """Open (or start) the batch in ``out``; a batch there with other options is refused."""
        self.out, self.results = out, out / RESULTS
        try:
            self.results.mkdir(parents=True, exist_ok=True)
            options_path = out / OPTIONS_NAME
            if options_path.exists():
                kept = json.loads(options_path.read_text()).get("options")
                if kept != options.as_dict():
                    raise BadInputError(f"{out} holds a batch run with other options ({kept}); "
                                        "use another --out, or the same options to resume it")
            else:
                self._replace(options_path, json.dumps({"options": options.as_dict()}, indent=1).encode())
        except OSError as error:
            raise DiskFullError(f"cannot use {out} for the batch: {error.strerror or error}") from None
        except json.JSONDecodeError:
            raise BadInputError(f"{out / OPTIONS_NAME} is not a batch's options file; use another --out") from None

    def _replace(self, path: Path, data: bytes) -> None:
        temporary = path.with_name(f".{path.name}.tmp")
        with open(temporary, "wb") as file:
            file.write(data)
            file.flush()
            os.fsync(file.fileno())
        os.replace(temporary, path)

    def row(self, run: RunRef) -> dict[str, Any] | None:
        """The run's stored row, or None when there is none (or an unreadable one)."""
        try:
            rows = pq.read_table(self.results / run.part_name).to_pylist()
        except (OSError, pa.ArrowException):
            return None
        return rows[0] if len(rows) == 1 else None

    def done(self, run: RunRef) -> bool:
        """Finished before, on the same file: a resumed batch skips it (failures are tried again)."""
        row = self.row(run)
        return (row is not None and row["status"] == "ok" and row["file_size"] == run.size
                and row["file_mtime_ns"] == run.mtime_ns)

    def write(self, run: RunRef, row: dict[str, Any]) -> None:
        sink = pa.BufferOutputStream()
        pq.write_table(pa.Table.from_pylist([row], schema=SCHEMA), sink)
        try:
            self._replace(self.results / run.part_name, sink.getvalue().to_pybytes())
        except OSError as error:
            raise DiskFullError(f"cannot write {run.part_name} into {self.results}: "
                                f"{error.strerror or error}") from None

    def consolidate(self, runs: Iterable[RunRef]) -> tuple[pa.Table, Path]:
        """DIR/fleet.parquet: the batch's rows, one per run, in the order of the runs."""
        rows = [row for row in map(self.row, runs) if row is not None]
        table = pa.Table.from_pylist(rows, schema=SCHEMA)
        sink = pa.BufferOutputStream()
        pq.write_table(table, sink)
        path = self.out / TABLE_NAME
        try:
            self._replace(path, sink.getvalue().to_pybytes())
        except OSError as error:
            raise DiskFullError(f"cannot write {path}: {error.strerror or error}") from None
        return table, path
