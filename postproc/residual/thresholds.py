"""The residual loop's bars, in a module that imports nothing heavy (the CLI shows them in --help)."""

from __future__ import annotations

from dataclasses import dataclass

ADD_BAR = 0.2  # share of the held-out error one more effect must remove to enter the joint fit: between the gains
#                absent (<= 0.00) and present (>= 0.36) candidates get on the simulator (seeds 1-3,
#                benchmarks/calibrate_joint_bar.py); never set on the external set, which only validates it
MAX_RMS_PCT = 1.0  # a residual inside both is within the paper's model's own accuracy and the bags'
MAX_FINAL_PCT = 1.5
# Beyond either bar below the loop says an effect outside the library may be present. Both are judged against how
# open the run leaves the model (issue 30: a fixed pt bar flagged runs of a thin engine file, whose readings are
# wider open, though nothing was outside the library), and both were set on the simulator, never on the external set.
MAX_DRIFT = 1.2  # residual/result.py's drift of what is left: a CUSUM in units of its noise and, in quadrature, of
#                  what the engine file's lacks leave open (zero for a full file). Between the simulator's runs without
#                  an effect outside the library (bench_residual_matrix.py, 72 runs: <= 1.02) and with post_injection
#                  (1.25-2.45). With the lacks' term, thin files (ua-i, disp-fuel-ua) without one stay <= 0.36 on the
#                  simulator (before it: 1.0-3.7, nearly all flagged)
MAX_MOVE = 1.0  # the readings' move beyond the central one, summed over Table 1's rows, in units of the 95 %
#                 half-width the rows' own intervals give that sum in quadrature: 1 is the edge of what the report
#                 itself says it cannot tell (simulator without such an effect, full and thin files: <= 0.42)
MAX_WINDOW = 11.0  # residual/window.py's statistic, judged where the engine file lacks something: the drop of the
#                    bins' squared error a share of the fuel burned while the ECU heats the catalyst brings beside the
#                    readings, in units of the bins' noise variance. The simulator's thin-file runs without an effect
#                    outside the library (bench_residual_matrix.py --engine-variant ua-i / disp-fuel-ua, 72 runs each)
#                    reach 0.49 / 5.38, with post_injection 2.3-57.9 / 0.4-17.5; the bar is twice the larger null,
#                    rounded up, as an engine the model was not built with has more floor in the window (the external
#                    set only validates it, docs/residual.md). With a full file not judged: the pinned readings
#                    cannot take the model's own floor there either (up to 12.4 on the simulator without any effect)
MAX_LOOKALIKE = 11.0  # residual/lookalike.py's split test, judged in a run flagged above: how far splitting an added
#                       candidate's column at the catalyst-heating window lowers the bins' squared error, in units of
#                       their noise variance. The simulator's runs without an effect outside the library
#                       (bench_residual_matrix.py, full file, 36 runs with drag added) reach 5.4, the 4 with drag added
#                       beside post_injection 18.4-82.1; the bar is twice the null rounded up, as for MAX_WINDOW
MAX_ABSORBED_PCT = float("inf")  # a fixed bar on that move in pt of the cold excess: off unless --max-absorbed sets
#                                  one (it ignores how open each row is)


@dataclass(frozen=True)
class LoopOptions:
    """The bars one run of the loop is held to (``postproc residual`` sets them, the report takes these)."""

    min_gain: float = ADD_BAR
    max_rms_pct: float = MAX_RMS_PCT
    max_final_pct: float = MAX_FINAL_PCT
    max_absorbed_pct: float = MAX_ABSORBED_PCT
    max_drift: float = MAX_DRIFT
    max_move: float = MAX_MOVE
    max_window: float = MAX_WINDOW
    max_lookalike: float = MAX_LOOKALIKE
