"""The test suite as a package, so every helper import is explicit: ``from tests.helpers.x import y``
(pytest puts the repo root on sys.path: ``pythonpath`` in pyproject.toml)."""
