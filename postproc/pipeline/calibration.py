"""The ECU parameters in force when a run was recorded: the ``calibration`` event ``daq record``
stores (an UPLOAD of the CHARACTERISTICs asked for), or None when the run has none."""

from __future__ import annotations

import json
from typing import Any

CALIBRATION_EVENT = "calibration"  # as daq.calibration.snapshot writes it (postproc never imports daq)


def calibration_snapshot(events: list[dict[str, Any]]) -> dict[str, Any] | None:
    for event in events:
        if event.get("kind") == CALIBRATION_EVENT:
            try:
                detail = json.loads(event.get("detail") or "{}")
            except (TypeError, ValueError):
                return None
            return detail if isinstance(detail, dict) else None
    return None
