"""The module's ``IF_DATA XCP``, parsed by pya2l through the A2L's own A2ML (needs its ORM session)."""

from __future__ import annotations

from typing import Any

from coldphase.errors import BadInputError


def module_if_data(session: Any) -> dict[str, Any]:
    """The XCP blocks of the first MODULE's IF_DATA, merged into one dict ({} when there are none)."""
    from pya2l import model

    module = session.query(model.Module).first()
    if module is None:
        raise BadInputError("the A2L has no MODULE")
    for parsed in session.parse_ifdata(module.if_data) or []:
        if isinstance(parsed, dict) and "XCP" in parsed:
            merged: dict[str, Any] = {}
            for block in parsed["XCP"]:
                merged.update(block)
            return merged
    return {}
