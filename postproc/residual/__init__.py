"""The residual loop: what the paper's model leaves of the measured curve, and what explains it.

``curve`` (measured minus model, per row and cumulative) -> ``candidates`` (one module per
effect the paper's model lacks, each an extra fuel flow from recorded signals with one
physically bounded coefficient) -> ``fit`` (bounded least squares on 10 s increments,
blocked cross-validation) -> ``select`` (greedy forward selection on out-of-sample error)
-> ``loop.close_loop`` (the ``ResidualResult``); ``shape`` describes what is left when
nothing explains it. Reads nothing but an ``Analysis``; ``pipeline.analyse`` runs it once
and stores the result in the Analysis, and ``report/residual.py`` renders it.
"""
