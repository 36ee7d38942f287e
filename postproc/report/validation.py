"""The report's validation section (``postproc report --validate-against RUN``, postproc/validate.py)."""

from __future__ import annotations

from html import escape
from pathlib import Path
from typing import Any


def validation_section(result: dict[str, Any] | None) -> str:
    if not result:
        return ""
    lo, hi = result["catalyst_interval_pct"]
    dlo, dhi = result["difference_interval_pct"]
    other = escape(Path(result["other_run"]).name)
    calibration = (result.get("other_calibration") or {}).get("parameters") or {}
    settings = ", ".join(f"{escape(k)} = {escape(str(v.get('value')))}" for k, v in calibration.items())
    verdict = "agree within their intervals" if result["agree"] else "do not agree within their intervals"
    return f"""<h2>Validation: the catalyst rows against a test with catalyst heating off</h2>
<table><tr><th>what</th><th>% of the hot bag</th><th>95 % interval</th></tr>
<tr><td>catalyst ignition + EVVT, this run (model)</td><td>{result['catalyst_share_pct']:.2f}</td>
<td>{lo:.2f} .. {hi:.2f}</td></tr>
<tr><td>this run's cold-over-hot increase minus {other}'s (bags)</td><td>{result['measured_difference_pct']:.2f}</td>
<td>{dlo:.2f} .. {dhi:.2f}</td></tr></table>
<p class="note">The two {verdict} (difference {result['gap_pt']:+.2f} pt). {other} was recorded with
{settings or "no calibration snapshot"}. The paper: 4.2 % from the model against 4.0 % measured.
A cold phase without catalyst heating also warms the engine more slowly, so its other effects grow a little:
the measured difference is expected slightly below the catalyst rows.</p>"""
