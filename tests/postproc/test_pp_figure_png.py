"""png(): the same bytes as matplotlib's own tight crop, for one draw of the figure instead of two or three."""

from __future__ import annotations

import io

import pytest

from postproc.report.figure import DPI, PNG_LEVEL, plt, png


def _laid_out_figure() -> plt.Figure:
    """Like the report's panels: tight_layout by hand, a legend and a title that set the crop."""
    figure, axes = plt.subplots(1, 2, figsize=(6, 3))
    for k, axis in enumerate(axes):
        axis.plot([0.0, 1.0, 2.0], [0.0, 1.0 + k, 4.0], label=f"line {k}")
        axis.set_xlabel("time in phase [s]")
        axis.legend(fontsize=8)
    figure.suptitle("two panels", fontsize=10)
    figure.tight_layout()
    return figure


def _matplotlib_tight(figure: plt.Figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, bbox_inches="tight", pil_kwargs={"compress_level": PNG_LEVEL})
    plt.close(figure)
    return buffer.getvalue()


def test_png_draws_a_laid_out_figure_once(monkeypatch: pytest.MonkeyPatch) -> None:
    draws = []
    draw = plt.Figure.draw
    monkeypatch.setattr(plt.Figure, "draw", lambda self, renderer: draws.append(1) or draw(self, renderer))
    reference = _matplotlib_tight(_laid_out_figure())
    assert len(draws) == 2  # matplotlib: one draw to find the crop (tight_layout left an engine), one into the PNG
    draws.clear()
    assert png(_laid_out_figure()) == reference
    assert len(draws) == 1
