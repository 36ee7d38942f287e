"""The report's figures drawn on the machine's other core while the report process reads and analyses the run.

Why: a report's figures are ~45 % of its CPU (matplotlib laying out and rasterising text), its matplotlib import
~10 % more, and neither needs anything of the analysis but its result. So the report forks one process once it
has imported what both need (numpy, pandas and the result's types, ~0.35 s: imported in each process again, they
cost ~0.35 s more CPU, which the two cores lack once the figures start), before the rest of the analysis: on the
other core that process imports matplotlib and draws one text (figure.warm_up: the font loaded, once for both
drawers), while the report imports and analyses; then it forks a second drawer, which inherits all of it. The
facts and what follows from them come (pickled over a pipe) before the residual loop runs, and the two drawers
draw their figures (all but the residual one) while it runs; then the loop's result, and the residual figure is
drawn while the report writes summary.json and the CSVs. Forked, not spawned: a spawned process would start
Python again.

Only where a core is idle when the report starts (_worth_forking): beside other sessions' work the drawers win
nothing and cost CPU. Whatever goes wrong here costs only time: a drawer that dies, an Outcome that does not
pickle, or no fork on this system, and the report draws what is missing itself (html.write_html), the same
PNGs. A drawer never writes to the terminal: it ends by ``os._exit`` (no atexit handlers, no flush of buffers it
inherited).
"""

from __future__ import annotations

import io
import os
import pickle
import signal
import sys
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, Pipe
from pathlib import Path
from typing import TYPE_CHECKING, Any

from coldphase.lean_imports import import_pandas_without_pyarrow

if TYPE_CHECKING:  # imported where used: this module loads before the fork, which comes before the analysis' imports
    from postproc.residual.candidates import Candidate
    from postproc.results.analysis import Analysis, Derived, Outcome

# What each figure costs to draw, G instructions on the demo's FTP-75 (bench_report.py --parts 1 --callgrind;
# per_phase, of a WLTC, estimated), to give the two drawers equal halves.
COST = {"increase_over_time": 0.87, "contributions_by_distance": 0.92, "cold_vs_hot_inputs": 1.79, "phases": 1.10,
        "per_phase": 0.9, "residual": 2.15}
LATE = "residual"  # the one figure of the residual loop's result: every other one is drawn while the loop runs
WHEN_VARIABLE = "COLDPHASE_FIGURE_DRAWERS"  # idle (default), always, never: see _worth_forking
WAIT_S = 300.0  # a drawer's figures later than this: drawn here (no drawer takes a tenth of it)
NamedFigures = Callable[["Outcome"], Sequence[str]]


@dataclass
class _Lane:
    """One drawer as the report sees it: the pipe its work goes down and the one its PNGs come back on."""

    outbox: Connection  # report -> drawer: (pickled part of the Outcome, figure names, last?) messages
    inbox: Connection  # drawer -> report: one pickled {name: PNG}
    names: tuple[str, ...] = ()  # what it has been asked to draw
    late: tuple[str, ...] = ()  # what it will be asked to draw once the loop's result is there


class FigureDrawers:
    """Two forked drawers: ``early`` hands them the facts and what follows from them (the figures of those are
    drawn while the residual loop runs), ``draw`` the whole Outcome, ``collect`` takes their PNGs."""

    def __init__(self) -> None:
        self.lanes: list[_Lane] = []
        self.pids: list[int] = []
        self._senders: list[threading.Thread] = []  # one a lane and a part, each after its lane's earlier one
        self._facts_sent = False
        self._fork()

    def _fork(self) -> None:
        if sys.platform == "win32" or not hasattr(os, "fork"):
            return  # no fork (Windows): the report draws its figures itself
        if not _worth_forking(os.environ.get(WHEN_VARIABLE, "idle")):
            return
        import_pandas_without_pyarrow()  # as the report itself does (postproc/commands/report.py), before the fork
        import postproc.results.analysis  # noqa: F401  # the result's types: the drawers unpickle them
        ends = [(Pipe(duplex=False), Pipe(duplex=False)) for _ in range(2)]  # (to drawer, from drawer) a lane
        pid = os.fork()
        if pid == 0:
            for to, back in ends:  # the report's ends: a drawer holding them would never see the report end
                to[1].close()
                back[0].close()
            _drawer([(to[0], back[1]) for to, back in ends])  # never returns
        self.pids = [pid]  # the second drawer is the first one's child: it answers on its own lane
        for to, back in ends:
            to[0].close()
            back[1].close()
            self.lanes.append(_Lane(to[1], back[0]))

    def early(self, analysis: Analysis, derived: Derived, named: NamedFigures) -> None:
        """Sends the facts and what follows from them, with the names of their figures (``named`` of an Outcome
        without the loop's result), and keeps the residual figure for the less loaded drawer."""
        if not self.lanes:
            return
        from postproc.results.analysis import Outcome

        names = named(Outcome(analysis=analysis, derived=derived, residual=None, residual_error="not yet",
                              loop_table=()))
        halves = _halves([*names, LATE])
        for lane, half in zip(self.lanes, halves):
            lane.names = tuple(n for n in half if n != LATE)
            lane.late = tuple(n for n in half if n == LATE)
        self._send(("facts", analysis, derived), [(lane.names, False) for lane in self.lanes])
        self._facts_sent = True

    def draw(self, outcome: Outcome, names: Sequence[str]) -> None:
        """Sends the whole Outcome (or, after ``early``, the loop's result) with what is left of ``names``."""
        if not self.lanes:
            return
        if self._facts_sent:  # only the loop's result is new: each drawer has the facts
            asked = {n for lane in self.lanes for n in (*lane.names, *lane.late)}
            left = [tuple(n for n in lane.late if n in names) for lane in self.lanes]
            left[0] += tuple(n for n in names if n not in asked)
            part: tuple[Any, ...] = ("rest", outcome.residual, outcome.residual_error, outcome.loop_table,
                                     outcome.validation)
        else:
            left = _halves(names)
            part = ("outcome", outcome)
        for lane, half in zip(self.lanes, left):
            lane.names += half
        self._send(part, [(half, True) for half in left])

    def _send(self, part: tuple[Any, ...], work: list[tuple[tuple[str, ...], bool]]) -> None:
        """Pickles ``part`` once and sends it with each lane's work, from a thread a lane (a pipe holds 64 kB, the
        facts ~7 MB, the loop's result more than 64 kB), after what that lane was sent before. A lane each: a drawer
        reads its next message only when its figures are drawn, and one sender for both made the other drawer
        wait for that (0.9 s of a 3.3 s report). A part that does not pickle ends the drawers."""
        try:
            payload = _dumps(part)
        except Exception:  # a new field's type that does not pickle: the report draws, the same figures
            self.stop()
            return
        before: list[threading.Thread | None] = [*self._senders[-len(self.lanes):]] or [None] * len(self.lanes)
        for lane, earlier, (names, last) in zip(self.lanes, before, work):
            sender = threading.Thread(target=_send_after, args=(earlier, lane, pickle.dumps((payload, names, last))),
                                      daemon=True)
            sender.start()
            self._senders.append(sender)

    def collect(self, wait_s: float = WAIT_S) -> dict[str, bytes]:
        """The PNGs both drawers sent, by figure name; a drawer that died or did not answer gave none."""
        figures: dict[str, bytes] = {}
        answered = 0
        for lane in self.lanes:
            try:
                if lane.inbox.poll(wait_s):
                    figures.update(pickle.loads(lane.inbox.recv_bytes()))
                    answered += 1
            except (EOFError, OSError, pickle.UnpicklingError):
                pass
        self.stop(ended=answered == len(self.lanes))
        return figures

    def stop(self, ended: bool = False) -> None:
        """Closes the pipes and reaps the drawer: ``ended``, both answered and it is exiting (reaped, so its CPU
        and the second's count in this process' children); otherwise (a report that failed) it is killed."""
        for pid in self.pids if not ended else ():
            _kill(pid)
        for sender in self._senders:  # their writes end before the pipes close (each drawer reads all it is sent
            sender.join(WAIT_S)  # or is gone), so no write can reach a descriptor number opened again
        self._senders = []
        for lane in self.lanes:
            lane.outbox.close()
            lane.inbox.close()
        self.lanes = []
        for pid in self.pids:
            try:
                os.waitpid(pid, 0)
            except ChildProcessError:
                pass
        self.pids = []


def _send_after(before: threading.Thread | None, lane: _Lane, message: bytes) -> None:
    if before is not None:
        before.join()
    try:
        lane.outbox.send_bytes(message)
    except OSError:  # that drawer is gone (or the report closed the pipe): its figures are drawn in the report
        pass


def _worth_forking(when: str) -> bool:
    """``idle`` (the default): only where a core has nothing runnable right now, by /proc/loadavg's count of
    runnable tasks (this process among them). Linux shares the CPU between sessions (autogroup), so beside another
    session's work the drawers get no more CPU than the report alone would, and forking costs ~15 % more CPU
    (copied pages, two processes' caches): under load the report draws its figures itself, as before.
    ``always``/``never`` (COLDPHASE_FIGURE_DRAWERS) for the tests and the benchmark."""
    if when in ("always", "never"):
        return when == "always"
    try:
        runnable = int(Path("/proc/loadavg").read_text().split()[3].split("/")[0])
    except (OSError, ValueError, IndexError):  # no /proc: a core may be free, and a drawer costs only time
        return True
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return runnable - 1 < cores - 1


def _halves(names: Sequence[str]) -> list[tuple[str, ...]]:
    """The figures in two sets of about equal cost: of every split (at most 2^6), the one whose dearer half costs
    least (a greedy split put the inputs, phases and Fig. 7 against the residual and Fig. 8: 3.8 against 3.1)."""
    cost = [COST.get(n, 1.0) for n in names]
    best = min(range(2 ** len(names)), key=lambda mask: max(
        sum(c for k, c in enumerate(cost) if mask >> k & 1), sum(c for k, c in enumerate(cost) if not mask >> k & 1)))
    return [tuple(n for k, n in enumerate(names) if best >> k & 1 == side) for side in (1, 0)]


def _kill(pid: int) -> None:
    """A drawer gone astray (only forked ones exist, so never on Windows)."""
    if sys.platform == "win32":
        return
    try:
        os.kill(pid, signal.SIGKILL)
    except ProcessLookupError:
        pass


def _drawer(lanes: list[tuple[Connection, Connection]]) -> None:
    """The forked process: imports, forks the second drawer, and each draws its half of the figures."""
    if sys.platform == "win32":  # only ever run in a forked process, which Windows has none of
        return
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the report's to handle: it ends the drawers
        from postproc.report import figure, plots  # noqa: F401  # matplotlib and the figures, while the report analyses

        figure.warm_up()  # once, before the second drawer is forked: both draw their first figure warm
        second = os.fork()
        lane = lanes[0] if second else lanes[1]
        for other in lanes:
            if other is not lane:
                other[0].close()
                other[1].close()
        _serve(*lane)
        if second:  # the first drawer reaps the second: the report then counts both in its children's CPU
            os.waitpid(second, 0)
        code = 0
    except BaseException:  # a drawer's failure is the report's to make up for, silently
        pass
    finally:
        os._exit(code)


def _serve(inbox: Connection, outbox: Connection) -> None:
    """One drawer's work: parts of the Outcome and the names to draw with them in, all their PNGs out at the end."""
    from postproc.report import plots
    from postproc.results.analysis import Outcome

    drawn: dict[str, bytes] = {}
    facts: tuple[Analysis, Derived] | None = None
    last = False
    while not last:
        try:
            payload, names, last = pickle.loads(inbox.recv_bytes())
        except EOFError:  # the report ended without an Outcome (an error, or nothing to draw)
            return
        part = _loads(payload)
        if part[0] == "facts":
            facts = part[1], part[2]
            outcome = Outcome(analysis=part[1], derived=part[2], residual=None, residual_error="not yet",
                              loop_table=())
        elif part[0] == "rest" and facts is not None:
            outcome = Outcome(analysis=facts[0], derived=facts[1], residual=part[1], residual_error=part[2],
                              loop_table=part[3], validation=part[4])
        else:
            outcome = part[1]
        drawn.update((name, plots.draw(name, outcome)) for name in names)
    outbox.send_bytes(pickle.dumps(drawn))


class _Pickler(pickle.Pickler):
    """The Outcome's candidates by name: each is a module's constant holding lambdas, which do not pickle."""

    def __init__(self, file: io.BytesIO) -> None:
        super().__init__(file, protocol=pickle.HIGHEST_PROTOCOL)
        from postproc.residual.candidates import LIBRARY, Candidate

        self.library, self.candidate = LIBRARY, Candidate

    def persistent_id(self, obj: Any) -> str | None:
        return obj.name if isinstance(obj, self.candidate) and obj in self.library else None


class _Unpickler(pickle.Unpickler):
    def persistent_load(self, pid: Any) -> Candidate:
        from postproc.residual.candidates import LIBRARY

        return next(c for c in LIBRARY if c.name == pid)


def _dumps(part: tuple[Any, ...]) -> bytes:
    buffer = io.BytesIO()
    _Pickler(buffer).dump(part)
    return buffer.getvalue()


def _loads(payload: bytes) -> tuple[Any, ...]:
    return _Unpickler(io.BytesIO(payload)).load()
