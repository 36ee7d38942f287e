"""What the residual loop found: the residual before and after, each effect added, what is left.

"Before" is the paper's model as the report's Table 1 has it (Fig. 7: the operating-points row is
not in it), "after" the model under the reading the joint fit chose (``joint``: its open readings
with their operating-points rows, fitted whether or not a candidate enters) with the effects it let in.
One verdict for every run: unexplained when what is left exceeds the tolerances, or when the readings
had to move further from Table 1's central one than runs without an effect outside the library need
(``absorbed_pct``). Shares are in points of the hot bag, the unit of Table 1.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pandas as pd

from postproc.residual.candidates import Candidate
from postproc.residual.curve import Residual
from postproc.residual.bins import bin_grams, bin_starts
from postproc.residual.lookalike import WindowShape
from postproc.residual.separable import Separability
from postproc.residual.window import WindowTest


@dataclass(frozen=True, kw_only=True)
class AddedEffect:
    candidate: Candidate
    coefficient: float
    sigma: float  # delete-one-block jackknife of the curve fit
    flow_g_s: np.ndarray  # coefficient x signature, per row
    share_pct: float  # of the hot bag: the points it adds to the cold-phase penalty
    share_sigma_pct: float
    in_row_pct: float = 0.0  # of share_pct, what is already in the operating-points row (a lock-up held off)
    separability: Separability | None = None  # its profile, for one without direct evidence (residual/separable.py)

    def pair_entry(self) -> dict:
        """summary.json's interval and, where the data cannot tell it from a look-alike, the pair's sum."""
        s = self.separability
        if s is None:
            return {}
        out: dict = {"share_interval_pct": [round(v, 4) for v in s.share_interval_pct], "separable": s.separable}
        if not s.separable and s.joint_interval_pct is not None and s.joint_pct is not None:
            out |= {"not_separable_from": s.partner, "joint_share_pct": round(s.joint_pct, 4),
                    "joint_interval_pct": [round(v, 4) for v in s.joint_interval_pct]}
        if s.lacks_open_pct is not None:
            out |= {"not_separable_from": s.partner, "lacks_open_pct": round(s.lacks_open_pct, 4)}
        return out

    @property
    def reading(self) -> str:
        return self.candidate.read(self.coefficient, self.sigma)

    def share_text(self) -> str:
        """Its share as the report and the command line print it: with its profile's interval where it has one, and
        the pair's sum where the data cannot tell it from a look-alike, never a bare +- sigma that is narrower."""
        s = self.separability
        if s is None:
            return f"{self.share_pct:+.2f} +- {self.share_sigma_pct:.2f} pt"
        lo, hi = s.share_interval_pct
        text = f"{self.share_pct:+.2f} pt [{lo:+.2f}, {hi:+.2f}]"
        if s.lacks_open_pct is not None:
            return text + f", not told from {s.partner} ({s.lacks_open_pct:.2f} pt open)"
        if s.separable or s.joint_interval_pct is None or s.joint_pct is None:
            return text
        jlo, jhi = s.joint_interval_pct
        return text + f", not separable from {s.partner}: their sum {s.joint_pct:+.2f} [{jlo:+.2f}, {jhi:+.2f}] pt"


@dataclass(frozen=True)
class CandidateOutcome:
    """One library entry in this run: added, or why not."""

    candidate: Candidate
    status: str  # "added", "not added", "not recorded", "no signal"
    reason: str


@dataclass(frozen=True)
class Metrics:
    """RMS over the phase and end-of-phase value of a cumulative residual, points of the hot bag."""

    rms_pct: float
    final_pct: float

    @classmethod
    def of(cls, cumulative_pct: np.ndarray) -> Metrics:
        return cls(float(np.sqrt(np.mean(cumulative_pct ** 2))), float(cumulative_pct[-1]))


@dataclass(frozen=True, kw_only=True)
class ResidualResult:
    residual: Residual
    operating_points_g_s: np.ndarray  # Table 1's operating-points row: still in the residual "before"
    model_shift_g_s: np.ndarray  # the joint fit's reading of the model minus the paper's rows (0 when nothing is added)
    added: list[AddedEffect]
    outcomes: list[CandidateOutcome]
    gains: dict[str, float]  # candidate in play -> share of the held-out error it removes (joint.JointFit.gains)
    min_gain: float
    max_rms_pct: float
    max_final_pct: float
    max_absorbed_pct: float = float("inf")
    max_drift: float = float("inf")
    max_move: float = float("inf")
    window: WindowTest | None = None  # the probe while the ECU heats the catalyst (residual/window.py)
    max_window: float = float("inf")
    window_shapes: dict[str, WindowShape] = field(default_factory=dict)  # chosen, no direct evidence -> split test
    max_lookalike: float = float("inf")
    intervals_pct: dict[str, tuple[float, float]] = field(default_factory=dict)  # Table 1's 95 % [lo, hi] per row
    lack_sigma_g: float = 0.0  # what the engine file's lacks leave open on the cumulative excess (facts.py), g
    reading: dict[str, float] = field(default_factory=dict)  # scenario -> weight in the model's reading
    reading_shares_pct: dict[str, float] = field(default_factory=dict)  # Table 1's rows under that reading
    central_shares_pct: dict[str, float] = field(default_factory=dict)  # the same rows under Table 1's own reading
    absorbed_where: list[str] = field(default_factory=list)  # when and at which operating points the readings moved
    notes: list[str] = field(default_factory=list)  # direct evidence (joint.py, loop.py)
    shape: list[str] = field(default_factory=list)  # sentences on what is left, when something is

    @property
    def after_g_s(self) -> np.ndarray:
        effects = sum((e.flow_g_s for e in self.added), np.zeros_like(self.model_shift_g_s))
        return self.residual.flow_g_s - self.model_shift_g_s - effects

    @property
    def before(self) -> Metrics:
        return Metrics.of(self.residual.cumulative_pct())

    @property
    def after(self) -> Metrics:
        return Metrics.of(self.residual.cumulative_pct(self.after_g_s))

    @property
    def operating_points_pct(self) -> float:
        return float(self.residual.cumulative_pct(self.operating_points_g_s)[-1])

    @property
    def absorbed_terms_pct(self) -> dict[str, float]:
        """Each row of Table 1 under the fitted reading minus under the central one, points of the hot bag."""
        return {k: v - self.central_shares_pct.get(k, v) for k, v in self.reading_shares_pct.items()}

    @property
    def absorbed_pct(self) -> float:
        """Points of the cold excess the model's readings took beyond the central reading."""
        return float(sum(self.absorbed_terms_pct.values()))

    @property
    def absorbed_move(self) -> float:
        """The readings' move (``absorbed_pct``) in units of the 95 % half-width Table 1's rows give their sum, each
        row's half-width in quadrature: a thin engine file's wide-open rows let the readings move further. Above 1
        the readings left what the report itself says it cannot tell. Zero without intervals."""
        half = [0.5 * (hi - lo) for lo, hi in self.intervals_pct.values()]
        spread = float(np.sqrt(np.sum(np.square(half)))) if half else 0.0
        return abs(self.absorbed_pct) / spread if spread > 0 else 0.0

    @property
    def absorbed(self) -> bool:
        """The readings moved beyond what the rows' own intervals leave open (or beyond a pt bar, where one is set)."""
        return self.absorbed_move > self.max_move or abs(self.absorbed_pct) > self.max_absorbed_pct

    @property
    def drift(self) -> float:
        """How far what is left strays from noise: the largest excursion of its cumulative over the bins, in units
        of the bins' own scatter times the square root of their number (a CUSUM; the scatter from bin-to-bin
        differences, which a slow shape does not inflate) and, in quadrature, of what the engine file's lacks leave
        open on the cumulative (a thin file's model has a shape no reading pins down; zero for a full file). Noise
        stays near 1 or below; a shape the model's readings and the effects cannot follow (an effect outside the
        library) drives it up."""
        bins = bin_grams(self.after_g_s, self.residual.dt_s)
        scatter = float(np.std(np.diff(bins))) / np.sqrt(2.0) if bins.size > 2 else 0.0
        unit = float(np.hypot(scatter * np.sqrt(bins.size), self.lack_sigma_g))
        return float(np.abs(np.cumsum(bins)).max() / unit) if scatter > 0 else 0.0

    @property
    def window_fires(self) -> bool:
        """What is left holds fuel while the ECU heats the catalyst that the readings beside it cannot place, where
        the engine file leaves them open (with one that lacks nothing they are pinned: what they cannot take shows in
        the drift, and the model's own floor in the window, which they cannot take either, inflates this test)."""
        return self.lack_sigma_g > 0 and self.window is not None and self.window.statistic > self.max_window

    @property
    def left_over(self) -> bool:
        after = self.after
        return after.rms_pct > self.max_rms_pct or abs(after.final_pct) > self.max_final_pct

    @property
    def outside_library(self) -> bool:
        """What the readings took or what is left is more than runs without an effect outside the library show."""
        return self.absorbed or self.drift > self.max_drift or self.window_fires

    @property
    def unexplained(self) -> bool:
        """Something is left that the model's fitted reading and the added effects do not account for, or the
        reading had to move too far to account for it: the same rule whether a candidate entered or not."""
        return self.left_over or self.outside_library

    def absorbed_sentence(self) -> str:
        """The user's warning when the readings took more than the bar or what is left drifts: how much the readings
        took, by which terms, and why the loop says so."""
        ranked = sorted(self.absorbed_terms_pct.items(), key=lambda kv: -abs(kv[1]))
        terms = ", ".join(f"{k} {v:+.2f}" for k, v in ranked if abs(v) >= 0.05) or "no single term"
        why = [f"{self.absorbed_move:.2f} x the 95 % half-width Table 1's rows leave it (bar {self.max_move:g})"] * (
            self.absorbed_move > self.max_move)
        why += [f"beyond the {self.max_absorbed_pct:g} pt bar"] * (abs(self.absorbed_pct) > self.max_absorbed_pct)
        why += [f"what is left drifts {self.drift:.2f} x its noise (bar {self.max_drift:g})"] * (
            self.drift > self.max_drift)
        if self.window is not None and self.window_fires:
            w = self.window
            why += [f"{w.share_pct:+.2f} pt while the ECU heats the catalyst ({w.seconds:.0f} s) that the readings "
                    f"beside it cannot place: {w.statistic:.1f} x the bins' noise (bar {self.max_window:g})"]
        return (f"{self.absorbed_pct:+.2f} pt absorbed by the model's readings: an effect outside the library may be "
                f"present ({'; '.join(why)}; taken by {terms})")

    def curves(self) -> pd.DataFrame:
        """Per row: cumulative residual before and after (% of the hot bag), the move of the model's reading,
        each added effect's cumulative, and the instantaneous residual before and after (g/s)."""
        r = self.residual
        table = {"time_in_phase_s": r.time_in_phase_s, "cold_distance_km": r.distance_km,
                 "before_cum_pct": r.cumulative_pct(),
                 "operating_points_cum_pct": r.cumulative_pct(self.operating_points_g_s),
                 "model_shift_cum_pct": r.cumulative_pct(self.model_shift_g_s),
                 "after_cum_pct": r.cumulative_pct(self.after_g_s)}
        table |= {f"{e.candidate.name}_cum_pct": r.cumulative_pct(e.flow_g_s) for e in self.added}
        table |= {"before_g_s": r.flow_g_s, "after_g_s": self.after_g_s}
        return pd.DataFrame(table)

    def binned_g_s(self, flow_g_s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Mean flow over each fitting bin and the bins' mid-times: the instantaneous residual without the jitter."""
        dt = self.residual.dt_s
        starts = bin_starts(flow_g_s.size, dt)
        seconds = np.diff(np.append(starts, flow_g_s.size)) * dt
        return starts * dt + seconds / 2.0, bin_grams(flow_g_s, dt) / seconds

    def _shape_entry(self, name: str) -> dict:
        """summary.json's split test at the catalyst-heating window (residual/lookalike.py), where it ran."""
        w = self.window_shapes.get(name)
        if w is None:
            return {}
        return {"window_shape": {"statistic": round(w.statistic, 4), "inside_pct": round(w.inside_pct, 4),
                                 "predicted_pct": round(w.predicted_pct, 4),
                                 "lookalike": w.statistic > self.max_lookalike}}

    def summary(self) -> dict:
        """The ``"residual"`` entry of summary.json."""
        before, after = self.before, self.after
        return {
            "rms_before_pct": round(before.rms_pct, 4), "rms_after_pct": round(after.rms_pct, 4),
            "final_error_before_pct": round(before.final_pct, 4), "final_error_after_pct": round(after.final_pct, 4),
            "added_effects": [e.candidate.name for e in self.added],
            "unexplained": self.unexplained, "verdict": "unexplained" if self.unexplained else "explained",
            "absorbed_pct": round(self.absorbed_pct, 4), "outside_library_flagged": self.outside_library,
            "drift": round(self.drift, 4), "absorbed_move": round(self.absorbed_move, 4),
            "window_statistic": None if self.window is None else round(self.window.statistic, 4),
            "window_pct": None if self.window is None else round(self.window.share_pct, 4),
            "absorbed_terms_pct": {k: round(v, 4) for k, v in self.absorbed_terms_pct.items()},
            "absorbed_where": self.absorbed_where,
            "operating_points_pct": round(self.operating_points_pct, 4),
            "effects": [{"name": e.candidate.name, "coefficient": round(e.coefficient, 5),
                         "sigma": round(e.sigma, 5), "coefficient_is": e.candidate.coefficient,
                         "reading": e.reading, "share_pct": round(e.share_pct, 4),
                         "share_sigma_pct": round(e.share_sigma_pct, 4),
                         "in_operating_points_pct": round(e.in_row_pct, 4)} | e.pair_entry()
                        | self._shape_entry(e.candidate.name) for e in self.added],
            "candidates": {o.candidate.name: {"status": o.status, "reason": o.reason,
                                              "gain": None if o.candidate.name not in self.gains
                                              else round(self.gains[o.candidate.name], 4)}
                           for o in self.outcomes},
            "model_reading": {k: round(v, 4) for k, v in self.reading.items() if v > 1e-3},
            "shares_under_reading_pct": {k: round(v, 4) for k, v in self.reading_shares_pct.items()},
            "notes": self.notes, "shape": self.shape,
        }
