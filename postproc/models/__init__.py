"""One module per phenomenon of the paper's cold-phase model, each with its equations.

``hot_map`` (the hot simulation), ``lubricant`` (eqs. 1-3), ``catalyst`` (eq. 9),
``hardware`` (eq. 10); ``cold_phase`` chains them cumulatively in the paper's order
(``run_model(inputs, engine, options)``); ``options`` is the frozen ``ModelOptions`` every
model, the intervals and the residual candidates are given whole.
"""
