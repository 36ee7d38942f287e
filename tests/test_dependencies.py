"""Every third-party module the code imports is declared in pyproject.toml, and every declared
dependency is used.

CI once passed on a machine whose Python already had scipy while a fresh machine's
``postproc report`` died on ``import scipy``: this test reads the imports themselves (every
``import`` statement, at module level or inside a function) instead of trusting what the
machine has. Modules in ``coldphase/``, ``daq/`` and ``postproc/`` must be covered by the runtime
dependencies or an optional extra they name in one line; ``tests/`` and ``benchmarks/`` may
also use the test extras. A runtime requirement for another Python (``tomli; python_version < '3.11'``)
is not installed here: it must be imported behind a ``sys.version_info`` check.
"""

from __future__ import annotations

import ast
import re
import sys
import tomllib
from importlib.metadata import packages_distributions
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PRODUCT = ("coldphase", "daq", "postproc")
DEVELOPMENT = ("tests", "benchmarks")

# Declared dependencies that are used without an import statement of their own, each with the
# text in the repo that uses it: removing one from pyproject.toml must still fail this test.
USED_WITHOUT_IMPORT = {
    "msgpack": ("python-can's udp_multicast interface", "daq/commands/simulate.py", "udp_multicast"),
    "pytest-timeout": ("the suite's per-test timeout", "pyproject.toml", "timeout = "),
    "pytest": ("the test runner", "scripts/test.sh", "pytest"),
    "pytest-xdist": ("the suite on 2 workers", "scripts/test.sh", "-n "),
    "ruff": ("the linter", "scripts/lint.sh", "ruff check"),
    "mypy": ("the type checker", "scripts/lint.sh", "mypy"),
}


def _name(requirement: str) -> str:
    """The distribution name of a PEP 508 requirement, normalised (``Foo_bar>=1`` -> ``foo-bar``)."""
    return re.sub(r"[-_.]+", "-", re.match(r"[A-Za-z0-9._-]+", requirement).group(0)).lower()


_PYTHON_MARKER = re.compile(r"python_version\s*(<=|>=|==|!=|<|>)\s*['\"](\d+)\.(\d+)['\"]")
_COMPARE = {"<": lambda a, b: a < b, "<=": lambda a, b: a <= b, ">": lambda a, b: a > b, ">=": lambda a, b: a >= b,
            "==": lambda a, b: a == b, "!=": lambda a, b: a != b}


def _for_another_python(requirement: str) -> bool:
    """A requirement whose ``python_version`` marker this Python does not meet (``tomli; python_version < '3.11'``):
    not installed here, and imported only behind a version check."""
    marker = _PYTHON_MARKER.search(requirement.partition(";")[2])
    if marker is None:
        return False
    operator, major, minor = marker.groups()
    return not _COMPARE[operator](sys.version_info[:2], (int(major), int(minor)))


def _elsewhere() -> dict[str, str]:
    """Module -> distribution of the runtime requirements for another Python (module named as the distribution)."""
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    return {_name(r).replace("-", "_"): _name(r) for r in project["dependencies"] if _for_another_python(r)}


def _declared() -> tuple[set[str], set[str], dict[str, set[str]]]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]
    runtime = {_name(r) for r in project["dependencies"]}
    extras = {extra: {_name(r) for r in reqs} for extra, reqs in project["optional-dependencies"].items()}
    own = _name(project["name"])
    for extra, names in extras.items():  # "coldphase[batch]" in the test extras pulls that extra in
        for req in project["optional-dependencies"][extra]:
            if _name(req) == own:
                names |= {n for inner in re.findall(r"\[(.*?)\]", req)[0].split(",") for n in extras[inner.strip()]}
        names.discard(own)
    optional = set().union(*extras.values())
    return runtime, optional, extras


def _imported_top_modules(folder: str) -> dict[str, list[str]]:
    """Top-level module name -> the files that import it (absolute imports only)."""
    found: dict[str, list[str]] = {}
    for path in sorted((ROOT / folder).rglob("*.py")):
        tree = ast.parse(path.read_text(), filename=str(path))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                found.setdefault(name.split(".")[0], []).append(str(path.relative_to(ROOT)))
    return found


def _own_modules() -> set[str]:
    """Names that are this repo's own: its packages and every module or package under tests/ and benchmarks/."""
    own = set(PRODUCT) | set(DEVELOPMENT) | {"conftest"}
    for folder in DEVELOPMENT:
        for path in (ROOT / folder).rglob("*.py"):
            own.add(path.stem)
            own.update(part for part in path.relative_to(ROOT / folder).parts[:-1])
    return own


def _third_party(folders: tuple[str, ...]) -> dict[str, list[str]]:
    own, stdlib = _own_modules(), set(sys.stdlib_module_names)
    modules: dict[str, list[str]] = {}
    for folder in folders:
        for module, files in _imported_top_modules(folder).items():
            if module not in own and module not in stdlib and module != "__future__":
                modules.setdefault(module, []).extend(files)
    return modules


def _distributions(module: str) -> set[str]:
    return {_name(d) for d in packages_distributions().get(module, [])}


def _undeclared(folders: tuple[str, ...], allowed: set[str]) -> list[str]:
    problems = []
    elsewhere = _elsewhere()
    for module, files in sorted(_third_party(folders).items()):
        if module in elsewhere:  # another Python's: behind a version check in every file that imports it
            problems += [f"{module} ({f}) is for another Python but imported without a sys.version_info check"
                         for f in files if "sys.version_info" not in (ROOT / f).read_text()]
            continue
        dists = _distributions(module)
        if not dists:
            problems.append(f"{module} (imported by {files[0]}) is not installed, so no declared distribution has it")
        elif not dists & allowed:
            problems.append(f"{module} (imported by {files[0]}) comes from {', '.join(sorted(dists))}, "
                            "which pyproject.toml does not declare there")
    return problems


def test_the_product_imports_only_its_declared_dependencies() -> None:
    runtime, optional, _ = _declared()
    assert not _undeclared(PRODUCT, runtime | optional), _undeclared(PRODUCT, runtime | optional)


def test_tests_and_benchmarks_import_only_declared_dependencies() -> None:
    runtime, optional, _ = _declared()
    problems = _undeclared(DEVELOPMENT, runtime | optional)
    assert not problems, problems


def test_optional_parts_of_the_product_are_imported_only_behind_a_one_line_error() -> None:
    """A module of an extra (not a runtime dependency) is imported in coldphase/, daq/ or postproc/ only where
    a missing install becomes one line naming the extra, never a traceback."""
    runtime, _, extras = _declared()
    for module, files in _third_party(PRODUCT).items():
        dists = _distributions(module)
        if dists & runtime or module in _elsewhere():
            continue
        extra = next((e for e, names in extras.items() if dists & names and e != "test"), None)
        assert extra is not None, f"{module} ({files[0]}) is only in the test extras but the product imports it"
        guard = [f for f in files if f"coldphase[{extra}]" in (ROOT / f).read_text()]
        assert guard, (f"{module} (extra '{extra}') is imported by {files} "
                       f"but nothing says pip install 'coldphase[{extra}]'")


def test_every_declared_dependency_is_used() -> None:
    """So that dropping one from pyproject.toml (while the code still needs it) fails the tests above."""
    runtime, optional, _ = _declared()
    imported: set[str] = set()
    elsewhere = _elsewhere()
    for module in _third_party(PRODUCT + DEVELOPMENT):
        imported |= _distributions(module) | ({elsewhere[module]} if module in elsewhere else set())
    for name, (why, where, text) in USED_WITHOUT_IMPORT.items():
        assert text in (ROOT / where).read_text(), f"{name} is declared for {why}, but {where} no longer uses it"
        assert name in runtime | optional, (f"{name} is needed for {why} ({where}) "
                                            "but pyproject.toml does not declare it")
    unused = sorted((runtime | optional) - imported - set(USED_WITHOUT_IMPORT))
    assert not unused, f"declared but never imported: {unused}"


@pytest.mark.parametrize("command", ["daq", "postproc"])
def test_help_loads_none_of_the_heavy_parts(command: str) -> None:
    """Every subcommand module is imported to build --help; they must leave the analysis unloaded."""
    import subprocess

    heavy = ("scipy", "matplotlib", "dask", "distributed", "asammdf", "pyxcp", "pya2l", "pandas", "pyarrow")
    probe = (f"import sys\nfrom {command}.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass\n"
             f"print(sorted(m for m in sys.modules if m.split('.')[0] in {heavy!r}), file=sys.stderr)")
    done = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True, timeout=60, cwd=ROOT)
    assert done.returncode == 0, done.stderr
    assert done.stderr.strip().splitlines()[-1] == "[]", done.stderr
