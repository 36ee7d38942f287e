"""The report's figures drawn on the machine's other core while the report process reads and analyses the run.

Why: a report's figures are ~45 % of its CPU (matplotlib laying out and rasterising text), its matplotlib import
~10 % more, and neither needs anything of the analysis but its result. So right at the start the report forks
one process, which imports matplotlib and what the result's types are made of while the report imports the
rest and analyses; that process forks a second once its imports are done (sharing them), and when the Outcome
comes (pickled over a pipe) the two draw half of the figures each while the report writes summary.json and the
CSVs. Forked, not spawned: a spawned process would import Python and numpy again (multiprocessing's 'spawn').

Whatever goes wrong here costs only time: a drawer that dies, an Outcome that does not pickle, or no fork on
this system, and the report draws what is missing itself (html.write_html), the same PNGs. A drawer never
writes to the terminal: it ends by ``os._exit`` (no atexit handlers, no flush of buffers it inherited).
"""

from __future__ import annotations

import io
import os
import pickle
import signal
import threading
from collections.abc import Sequence
from dataclasses import dataclass
from multiprocessing.connection import Connection, Pipe
from typing import Any

from postproc.residual.candidates import LIBRARY, Candidate
from postproc.results.analysis import Outcome

# What each figure costs to draw (CPU s, measured on the demo's FTP-75), to give the two drawers equal halves.
COST_S = {"increase_over_time": 0.21, "contributions_by_distance": 0.25, "cold_vs_hot_inputs": 0.50,
          "phases": 0.32, "per_phase": 0.20, "residual": 0.65}
WAIT_S = 300.0  # a drawer's figures later than this: drawn here (no drawer takes a tenth of it)


@dataclass
class _Lane:
    """One drawer as the report sees it: the pipe the Outcome goes down and the one its PNGs come back on."""

    outbox: Connection  # report -> drawer
    inbox: Connection  # drawer -> report


class FigureDrawers:
    """Two forked drawers; ``draw`` hands them the Outcome, ``collect`` takes their PNGs (what they have)."""

    def __init__(self) -> None:
        self.lanes: list[_Lane] = []
        self.pids: list[int] = []
        self.names: list[tuple[str, ...]] = []
        self._sender: threading.Thread | None = None
        self._fork()

    def _fork(self) -> None:
        if not hasattr(os, "fork"):
            return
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

    def draw(self, outcome: Outcome, names: Sequence[str]) -> None:
        """Sends the Outcome to both drawers (a thread writes it: a pipe holds 64 kB, the Outcome ~7 MB)."""
        if not self.lanes:
            return
        try:
            payload = _dumps(outcome)
        except Exception:  # an Outcome that does not pickle (a new field's type): drawn here, the same figures
            self.stop()
            return
        self.names = _halves(names)
        messages = [pickle.dumps((payload, half)) for half in self.names]
        self._sender = threading.Thread(target=self._send, args=(messages,), daemon=True)
        self._sender.start()

    def _send(self, messages: list[bytes]) -> None:
        for lane, message in zip(self.lanes, messages):
            try:
                lane.outbox.send_bytes(message)
            except OSError:  # that drawer is gone: its figures are drawn in the report
                pass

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
        for lane in self.lanes:
            lane.outbox.close()
            lane.inbox.close()
        self.lanes = []
        for pid in self.pids:
            try:
                if not ended:
                    os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except (ChildProcessError, ProcessLookupError):
                pass
        self.pids = []


def _halves(names: Sequence[str]) -> list[tuple[str, ...]]:
    """The figures in two sets of about equal cost, the dearest first (a greedy split is enough for six)."""
    halves: list[list[str]] = [[], []]
    costs = [0.0, 0.0]
    for name in sorted(names, key=lambda n: -COST_S.get(n, 0.3)):
        k = costs.index(min(costs))
        halves[k].append(name)
        costs[k] += COST_S.get(name, 0.3)
    return [tuple(h) for h in halves]


def _drawer(lanes: list[tuple[Connection, Connection]]) -> None:
    """The forked process: imports, forks the second drawer, and each draws its half of the figures."""
    code = 1
    try:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the report's to handle: it ends the drawers
        from postproc.report import plots  # noqa: F401  # matplotlib and the figures, while the report analyses
        import postproc.run  # noqa: F401  # what the Outcome's types are made of: unpickled without imports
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
    """One drawer's work: the Outcome and the names it draws in, their PNGs out."""
    from postproc.report import plots

    try:
        payload, names = pickle.loads(inbox.recv_bytes())
    except EOFError:  # the report ended without an Outcome (an error, or nothing to draw)
        return
    outcome = _loads(payload)
    outbox.send_bytes(pickle.dumps({name: plots.draw(name, outcome) for name in names}))


class _Pickler(pickle.Pickler):
    """The Outcome's candidates by name: each is a module's constant holding lambdas, which do not pickle."""

    def persistent_id(self, obj: Any) -> str | None:
        return obj.name if isinstance(obj, Candidate) and obj in LIBRARY else None


class _Unpickler(pickle.Unpickler):
    def persistent_load(self, pid: Any) -> Candidate:
        return next(c for c in LIBRARY if c.name == pid)


def _dumps(outcome: Outcome) -> bytes:
    buffer = io.BytesIO()
    _Pickler(buffer, protocol=pickle.HIGHEST_PROTOCOL).dump(outcome)
    return buffer.getvalue()


def _loads(payload: bytes) -> Outcome:
    return _Unpickler(io.BytesIO(payload)).load()
