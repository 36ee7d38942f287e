"""The A2L (ASAM MCD-2 MC) through pya2ldb, its modules importing in one direction.

``errors``, ``scan``, ``ifdata``, ``segments`` and ``background`` import nothing of the package;
``compu`` builds on ``errors``, ``cache`` on ``errors``, ``ifdata``, ``scan`` and ``background``,
``symbols`` on ``compu``, ``database`` (the loaded A2L) on ``cache`` and ``symbols``, ``cal`` and
``cal_names`` on ``symbols``, ``segments`` and ``cal_tables`` (their tables, read once, on ``compu``);
``listing`` and ``full_parse`` (the background process, started by its name) sit on top. Importers
name the module they need; this file loads nothing.
"""
