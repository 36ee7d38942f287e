"""The whole report of an FTP-75 run, before and after a change, and how its cost grows with the recording.

1. `postproc report RUN --out DIR --quiet` as a subprocess on one simulated FTP-75 (.mcap,
   ~605k frames and ~190k ECU samples), R times each for this tree ("after") and for a
   copy of an earlier commit's tree ("before", `git archive REF`, run with PYTHONPATH),
   alternating: the median wall time (Python's start-up and imports included) and the
   children's CPU (the report's two figure drawers included: it reaps them), their ratio, and
   whether both wrote the same summary.json and CSVs (paths aside). Both trees are byte-compiled first, as an
   installed one is (``byte_compiled``). With ``--busy N``, N
   processes spinning on the CPU beside it the whole time: the report on a loaded machine.
   The report forks its figure drawers only where a core is idle when it starts
   (postproc/figure_worker.py); COLDPHASE_FIGURE_DRAWERS=always or never in the environment
   decides for it.
2. In process, with user CPU seconds of this process (best of R, so other jobs on the
   machine do not count; see ``_user_s``): ``analyse()`` on recordings of 1, 4 and 16 FTP-75s back to
   back (the first cold phase and the last hot phase are analysed, the whole file is
   read, decoded and aligned), cost per hour of recording.

3. With ``--parts N``: where one report's CPU goes, in a fresh process of each tree (best of N): importing
   what ``postproc report`` imports, ``analyse()``, each figure (drawn and encoded), summary.json and the CSVs.
   The cyclic garbage collector runs as in any process here (the command itself pauses it, see
   postproc/commands/report.py), so the parts add up to a little more than the command's CPU. With
   ``--callgrind`` each part's instructions instead, under valgrind (~60x slower, both trees at once): counts
   that do not move with the machine's load, where CPU seconds on a shared machine move by 20 %.

Targets: the report's median wall time under 2 s (issue 28) with the same numbers as before;
cost per hour of recording at 16 x within 1.5 x of 1 x (issue 3; the 1 x file still partly
runs from the CPU's cache; quadratic growth would be 16 x). The machine may be shared: the
medians of alternating runs, and the CPU beside the wall time, say how far that counts.

    python benchmarks/bench_report.py [--before REF] [--runs 5] [--busy N] [--scales 1,4,16] [--repeat R]
                                      [--parts N [--callgrind]]
"""

from __future__ import annotations

import argparse
import ast
import base64
import os
import re
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from coldphase import testsheet
from coldphase.codec import DEFAULT_DBC
from coldphase.runfile import open_writer, read_run
from coldphase.records import FrameBatch, SignalBatch
from daq.sim.output import write_run
from daq.sim.simulator import SimConfig, simulate
from postproc.run import analyse

TARGET_REPORT_S = 2.0
ROOT = Path(__file__).resolve().parents[1]
OUTPUTS = ("summary.json", "cold_phase.csv", "hot_phase.csv", "effects.csv", "phases.csv")
PACKAGES = ("coldphase", "daq", "postproc")
LINEARITY_LIMIT = 1.5
BATCH = 10_000
# One report's parts in a fresh process (section 3), through the public functions both trees have.
PARTS = """
import os, sys, time
from pathlib import Path
laps = []
def lap(name, start=[time.process_time()]):
    os.getppid()  # a mark: `valgrind --tool=callgrind --dump-before=*getppid*` (--callgrind) dumps here
    now = time.process_time()
    laps.append((name, now - start[0]))
    start[0] = now
import postproc.cli
try:  # what the postproc process does before its command (coldphase/cli.py), in a tree that has it
    from coldphase.lean_imports import import_can_without_mf4
except ImportError:
    import_can_without_mf4 = getattr(postproc.cli, "import_can_without_mf4", lambda: None)
import_can_without_mf4()
import postproc.run, postproc.report.html, postproc.report.summary, coldphase.dbcs
lap("imports")
outcome = postproc.run.analyse(sys.argv[1])
lap("analyse")
from postproc.report import plots, residual_plots
for name, draw in plots.FIGURES.items():
    draw(outcome)
    lap("figure " + name)
residual_plots.residual_figure(outcome.residual)
lap("figure residual")
postproc.report.summary.write_summary(outcome, Path(sys.argv[2]))
postproc.report.summary.write_csvs(outcome, Path(sys.argv[2]))
lap("summary.json and CSVs")
print(repr(laps))
"""


def _user_s() -> float:
    """User CPU seconds of this process. System time is left out: it is the kernel zeroing fresh
    pages for large arrays, which on this shared VM costs up to 40 us a fault under load and
    says nothing about the algorithm's growth (`/usr/bin/time` shows it when wanted)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_utime


def repeated_recording(source: Path, times: int, out: Path) -> Path:
    """``times`` copies of the run back to back, each shifted by the run's length plus a 600 s soak."""
    run = read_run(source)
    t0 = int(run.frames.timestamp_ns[0])
    span = int(run.frames.timestamp_ns[-1]) - t0 + 600_000_000_000
    with open_writer(out, dbc=DEFAULT_DBC, test_toml=run.metadata["test_toml"],
                     recorder={"recorder": "bench_report"}) as writer:
        for k in range(times):
            f = run.frames
            frames = FrameBatch(f.timestamp_ns + k * span, f.channel, f.arbitration_id, f.flags, f.dlc, f.data)
            for start in range(0, len(frames), BATCH):
                writer.write_frames(frames.take(slice(start, start + BATCH)))
            for b in run.signals.values():
                writer.write_signals(SignalBatch(b.raster, b.names, b.timestamp_ns + k * span, b.values, b.units))
    testsheet.sidecar_path(out).write_text(run.metadata["test_toml"])
    return out


def report_subprocess(run: Path, out: Path, tree: Path | None = None) -> tuple[float, float]:
    """Wall and CPU seconds of one whole `postproc report`, of this tree or of ``tree`` (PYTHONPATH)."""
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(tree), *filter(None, [env.get("PYTHONPATH")])])
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    subprocess.run([sys.executable, "-m", "postproc.cli", "report", str(run), "--out", str(out), "--quiet"],
                   check=True, env=env, cwd=tree or ROOT)  # -m puts the working folder before PYTHONPATH
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def tree_of(ref: str, into: Path) -> Path | None:
    """Commit ``ref``'s files, copied out of git (None outside a git checkout or for an unknown ref)."""
    into.mkdir()
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], capture_output=True)
    if archive.returncode != 0:
        return None
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    return into


def byte_compiled(tree: Path) -> Path:
    """The tree's modules byte-compiled, as pip compiles a wheel's when it installs it and scripts/setup.sh an
    editable checkout's: where PYTHONDONTWRITEBYTECODE is set (this machine's environment) an uncompiled tree
    compiles its ~150 modules again in every process, ~0.15 s of CPU in a report and its drawers."""
    packages = [str(tree / p) for p in PACKAGES if (tree / p).is_dir()]
    subprocess.run([sys.executable, "-m", "compileall", "-q", *packages], check=True, capture_output=True)
    return tree


def same_outputs(a: Path, b: Path, b_tree: Path | None) -> bool:
    """Byte for byte, but for the engine file's path, which names the tree it came from."""
    def text(folder: Path, tree: Path | None) -> list[str]:
        texts = [(folder / name).read_text() for name in OUTPUTS]
        return [t.replace(str(tree), str(ROOT)) for t in texts] if tree is not None else texts
    return text(a, None) == text(b, b_tree)


def busy(n: int) -> list[subprocess.Popen]:
    """``n`` processes spinning on the CPU (at the report's priority): the machine loaded by others' jobs, each in a
    session of its own (Linux's autogroup shares the CPU between sessions, as between other users' jobs)."""
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True) for _ in range(n)]


def inlined_pngs(report: Path) -> list[bytes]:
    """The figures report.html inlines, as PNG bytes, in the page's order."""
    return [base64.b64decode(m) for m in re.findall(r'src="data:image/png;base64,([^"]*)"', report.read_text())]


def before_and_after(run: Path, tmp: Path, ref: str, runs: int, load: int = 0) -> tuple[float, bool]:
    """Both trees' medians, side by side; the after median and whether both wrote the same numbers."""
    base = tree_of(ref, tmp / "before-tree")
    byte_compiled(ROOT)
    trees = {"after": None} if base is None else {"before": byte_compiled(base), "after": None}
    times: dict[str, list[tuple[float, float]]] = {name: [] for name in trees}
    spinners = busy(load)
    try:
        for k in range(runs):
            for name, tree in trees.items():  # a folder of its own each time: no report is written over another
                out = tmp / name if k == 0 else tmp / f"{name}-{k}"
                times[name].append(report_subprocess(run, out, tree))
    finally:
        for spinner in spinners:
            spinner.kill()
            spinner.wait()
    if load:
        print(f"  with {load} process(es) spinning on the CPU beside each report")
    medians = {name: (statistics.median(w for w, _ in t), statistics.median(c for _, c in t))
               for name, t in times.items()}
    for name, (wall, cpu) in medians.items():
        what = f"{ref}'s tree" if name == "before" else "this tree"
        print(f"postproc report, one FTP-75 ({run.stat().st_size / 1e6:.1f} MB .mcap), {name} ({what}): median of "
              f"{runs} {wall:.2f} s wall, {cpu:.2f} s CPU (runs: {', '.join(f'{w:.2f}' for w, _ in times[name])})")
    same = True
    if base is not None:
        same = same_outputs(tmp / "after", tmp / "before", base)
        pngs = [inlined_pngs(tmp / name / "report.html") for name in ("after", "before")]
        print(f"  after / before: {medians['after'][0] / medians['before'][0]:.2f} wall, "
              f"{medians['after'][1] / medians['before'][1]:.2f} CPU; summary.json and CSVs "
              f"{'the same' if same else 'DIFFERENT'}; the {len(pngs[0])} figures' PNGs "
              f"{'the same bytes' if pngs[0] == pngs[1] else 'DIFFERENT'}")
    else:
        print(f"  no '{ref}' to compare with (not a git checkout?): after only")
    print(f"  target: median wall < {TARGET_REPORT_S:g} s")
    return medians["after"][0], same


def _tree_env(tree: Path | None) -> dict[str, str]:
    env = dict(os.environ)
    if tree is not None:
        env["PYTHONPATH"] = os.pathsep.join([str(tree), *filter(None, [env.get("PYTHONPATH")])])
    return env


def _parts_of(done: str, out: Path, callgrind: bool) -> list[tuple[str, float]]:
    """The child's laps: its CPU seconds, or under callgrind the instructions between its marks (G)."""
    laps = ast.literal_eval(done.strip().splitlines()[-1])
    if not callgrind:
        return laps
    dumps = sorted(out.glob("cg.*"), key=lambda p: int(p.suffix[1:]))
    totals = [int(line.split()[1]) for p in dumps for line in p.read_text().splitlines() if line.startswith("totals:")]
    counts = [n for n in totals if n > 1_000_000]  # the mark's own few instructions come as dumps of their own
    return [(name, n / 1e9) for (name, _), n in zip(laps, counts)]


def parts(run: Path, tmp: Path, ref: str, repeat: int, callgrind: bool = False) -> None:
    """Section 3: each part's CPU seconds, best of ``repeat`` fresh processes of each tree, side by side; with
    ``callgrind`` the instructions each part executes instead (one process a tree, both at once: the counts do not
    depend on the machine's load)."""
    base = tree_of(ref, tmp / "parts-before-tree")
    trees = {"after": None} if base is None else {"before": base, "after": None}
    best: dict[str, dict[str, float]] = {name: {} for name in trees}
    for k in range(1 if callgrind else repeat):
        children = {}
        for name, tree in trees.items():
            out = tmp / f"parts-{name}-{k}"
            out.mkdir()
            prefix = ["valgrind", "--tool=callgrind", "--dump-before=*getppid*",
                      f"--callgrind-out-file={out / 'cg'}"] if callgrind else []
            children[name] = (out, subprocess.Popen([*prefix, sys.executable, "-c", PARTS, str(run), str(out)],
                                                    env=_tree_env(tree), cwd=tree or ROOT, stdout=subprocess.PIPE,
                                                    stderr=subprocess.DEVNULL, text=True))
            if not callgrind:
                children[name][1].wait()  # one at a time: CPU seconds of processes running together inflate
        for name, (out, child) in children.items():
            stdout, _ = child.communicate()
            assert child.returncode == 0, f"{name}: parts process failed"
            for part, value in _parts_of(stdout, out, callgrind):
                best[name][part] = min(value, best[name].get(part, value))
    unit = "G instructions (callgrind)" if callgrind else f"CPU s, best of {repeat} fresh processes"
    print(f"  one report's parts, {unit}: " + " | ".join(trees))
    for part in best["after"]:
        print(f"    {part:34s} " + " | ".join(f"{best[name].get(part, float('nan')):5.2f}" for name in trees))
    print(f"    {'sum':34s} " + " | ".join(f"{sum(best[name].values()):5.2f}" for name in trees))


def analyse_cpu_s(run: Path, repeat: int) -> float:
    times = []
    for _ in range(repeat):
        start = _user_s()
        analyse(run)
        times.append(_user_s() - start)
    return min(times)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--before", default="main", metavar="REF", help="the commit to compare with (git archive)")
    parser.add_argument("--runs", type=int, default=5, help="whole-process reports of each tree")
    parser.add_argument("--busy", type=int, default=0, metavar="N",
                        help="N processes spinning on the CPU during the whole-process reports (a loaded machine)")
    parser.add_argument("--scales", default="1,4,16")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--parts", type=int, default=0, metavar="N",
                        help="also each part's CPU (imports, analysis, each figure, CSVs), best of N processes")
    parser.add_argument("--callgrind", action="store_true",
                        help="with --parts: instructions per part under valgrind's callgrind (~60x slower)")
    args = parser.parse_args(argv)
    scales = [int(s) for s in args.scales.split(",")]
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        source = write_run(simulate(SimConfig(ambient_degc=25.0, seed=1)), tmp / "ftp75.mcap")[0]
        wall, same = before_and_after(source, tmp, args.before, args.runs, args.busy)
        if args.parts:
            parts(source, tmp, args.before, args.parts, args.callgrind)
        hours = (read_run(source).frames.timestamp_ns[-1] - read_run(source).frames.timestamp_ns[0]) / 3.6e12
        per_hour = {}
        for scale in scales:
            path = source if scale == 1 else repeated_recording(source, scale, tmp / f"x{scale}.mcap")
            cpu_s = analyse_cpu_s(path, max(1, args.repeat if scale < 16 else 1))
            per_hour[scale] = cpu_s / (scale * hours)
            print(f"  analyse, {scale:2d} x FTP-75 ({scale * hours:5.1f} h of recording): {cpu_s:6.2f} s user CPU, "
                  f"{per_hour[scale]:5.2f} s per hour")
            if scale != 1:
                path.unlink()
        growth = per_hour[scales[-1]] / per_hour[scales[0]]
        print(f"  cost per hour at {scales[-1]} x / {scales[0]} x: {growth:.2f} (limit {LINEARITY_LIMIT})")
    ok = wall < TARGET_REPORT_S and same and growth <= LINEARITY_LIMIT and np.isfinite(growth)
    print("PASS" if ok else "FAIL")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
