"""The figures' backend and PNG export, apart from the pages' HTML helpers (render.py).

A process that writes a report's text while its figures are drawn elsewhere (postproc/figure_worker.py) imports
render.py without matplotlib (~0.45 s); whoever draws imports this module, which chooses the backend once (Agg:
no display needed, a PNG per figure).
"""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402  # after use("Agg"): pyplot's backend is chosen when it loads
from matplotlib.backends.backend_agg import FigureCanvasAgg  # noqa: E402  # (as above)
from matplotlib.layout_engine import PlaceHolderLayoutEngine  # noqa: E402  # (as above)
from matplotlib.transforms import Bbox  # noqa: E402  # (as above)

DPI = 110
PNG_LEVEL = 1  # zlib's fastest: 0.06 s less over a report's figures (of 0.18 s at 6), 7 % more bytes, same pixels

__all__ = ["DPI", "PNG_LEVEL", "plt", "png", "warm_up"]


def png(figure: plt.Figure) -> bytes:
    """The figure as PNG bytes, cropped to what it draws, closed (a report draws many and keeps none).

    ``bbox_inches="tight"`` would draw the figure once without output to find the crop and then again into the
    PNG; the crop comes from the artists' extents at the PNG's dpi as well, so it is measured without that first
    draw (the same box, the same pixels) and the figure is drawn once."""
    canvas = figure.canvas
    assert isinstance(canvas, FigureCanvasAgg)  # pyplot's canvas on the Agg backend chosen above
    figure.set_dpi(DPI)
    if isinstance(figure.get_layout_engine(), PlaceHolderLayoutEngine):  # what tight_layout() leaves behind
        figure.set_layout_engine(None)  # it places nothing, but savefig() would draw once more for any engine
    crop: Bbox | str = "tight"  # a layout engine places the axes in a draw, so that first draw is needed
    if figure.get_layout_engine() is None:  # every figure here: tight_layout() ran once, by hand, if at all
        crop = figure.get_tightbbox(canvas.get_renderer()).padded(matplotlib.rcParams["savefig.pad_inches"])
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=DPI, bbox_inches=crop, pil_kwargs={"compress_level": PNG_LEVEL})
    plt.close(figure)
    return buffer.getvalue()


def warm_up() -> None:
    """Draws one text on a small figure and discards it: the font file loaded and the text machinery's caches
    filled before a figure drawer's work arrives (postproc/figure_worker.py), so neither drawer pays for it in
    its first figure (increase_over_time: 0.215 s CPU without, 0.202 s with, 0.006 s for this; a whole small
    figure with ticks, a legend, tight_layout and a PNG gave the first figure no more and cost 0.1 s). Nothing
    it leaves changes a later figure's pixels (bench_report.py compares the PNGs' bytes)."""
    figure = plt.figure(figsize=(1, 1))
    figure.text(0.5, 0.5, "0.5 x")
    figure.canvas.draw()
    plt.close(figure)
