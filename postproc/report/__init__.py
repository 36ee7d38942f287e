"""Rendering an Analysis: figures (``plots``, ``residual_plots``), the self-contained page (``html``,
with the residual loop's section from ``residual``), ``summary.json`` and the CSVs of the aligned time
series (``summary``); ``render`` holds what they all draw with. Rendering is the last step and reads
nothing but the Analysis: it computes nothing and runs no loop."""
