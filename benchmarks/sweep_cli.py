"""Every `daq` / `postproc` command and `python -m postproc.lab_engine`, one wrong option or path at a time.

Each case starts from a working invocation and changes one thing (a missing, unreadable or wrong-kind file, a
number out of range, an output that cannot be written, a test sheet or engine file with one bad entry, a Ctrl-C)
and runs as a real process in a folder of its own under a time limit. It is classed by what a user sees:

    OK         exit 0 where that is the right answer, or a non-zero exit with one line on stderr
               (argparse's usage line + its error line count as one)
    TRACEBACK  a Python traceback
    HANG       still running at the time limit (killed)
    SILENT     exit 0 on input that should have been refused, or no output where it says it wrote one
    MULTILINE  a refusal of several lines
    LEFTOVER   after Ctrl-C, an output left behind as if complete
    UNCLEAR    a non-zero exit with nothing on stderr

It measures, it asserts nothing: the exit code is 0 whatever it finds (1 only when its own inputs cannot be made).

    python benchmarks/sweep_cli.py [--only SUBSTR] [--jobs 2] [--tsv FILE] [--before REF] [--timeout 60]

Its inputs are made in a temporary folder by this tree's own commands when a chosen case needs them (`daq
simulate` runs, a calibration saved from dbc/ecu.hex, a PNG, an empty file, a folder, an unreadable file...); the
shared ones (XCPlite's A2L, data/external's engine.json, dyno warm-up and a run) come from $COLDPHASE_SHARED, else
<repo>/../shared, and the cases that need them are skipped and counted without them. Cases that need another user
(an unreadable input, an unwritable folder) run as `nobody` through setpriv where this runs as root, else they are
skipped. ``--before REF`` runs REF's tree (`git archive`, on PYTHONPATH, as bench_report.py's --before) on the same
inputs, so the table before and after a change compares the same cases.
"""

from __future__ import annotations

import argparse
import os
import pwd
import re
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from dataclasses import replace as replace_fields
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ENV = "COLDPHASE_SHARED"  # the shared test inputs when they are not beside the clone (a git worktree)
DAQ = [sys.executable, "-m", "daq.cli"]
POSTPROC = [sys.executable, "-m", "postproc.cli"]
LAB_ENGINE = [sys.executable, "-m", "postproc.lab_engine"]
T = "{T}"  # in a case: its own folder
NODIR = f"{T}/no_such_dir/out"  # an output whose folder a command may make
OUTCOMES = ("OK", "TRACEBACK", "HANG", "SILENT", "MULTILINE", "LEFTOVER", "UNCLEAR")
NUMBERS = ("-1", "0", "nan", "inf", "1e300", "abc", "")
SMALL_NUMBERS = ("-1", "0", "nan", "inf", "abc")
Edit = Callable[[str], str]


class InputsError(Exception):
    """The sweep's own inputs could not be made: nothing it would measure means anything."""


@dataclass
class Case:
    name: str
    argv: list[str]
    ok0: bool = False  # exit 0 is a right answer for this input
    nobody: bool = False  # run as nobody: root reads and writes everything
    sigint: float | None = None  # Ctrl-C (the process group) after this many seconds
    leftover: str | None = None  # after Ctrl-C this output must not be there as if complete
    made: str | None = None  # exit 0 is right only if this output then exists (a folder the command made)
    files: dict[str, str] = field(default_factory=dict)  # written into the case's folder first
    copy: dict[str, str] = field(default_factory=dict)  # case-folder name -> input copied there
    edit: dict[str, tuple[str, Edit]] = field(default_factory=dict)  # name -> (input, one wrong entry)
    locked: str | None = None  # a case-folder file made unreadable (for nobody)

    def references(self) -> list[str]:
        """Every string that may name an input: what decides which inputs to make and what to skip."""
        return [*self.argv, *self.copy.values(), *(source for source, _ in self.edit.values())]


@dataclass
class Result:
    case: Case
    outcome: str
    detail: str
    rc: int
    seconds: float
    command: str


def swap(argv: list[str], old: str, new: str) -> list[str]:
    """``argv`` with the last ``old`` replaced: an option appended to a base comes after the base's own items."""
    i = len(argv) - 1 - argv[::-1].index(old)
    return [*argv[:i], new, *argv[i + 1:]]


def set_opt(argv: list[str], opt: str, value: str) -> list[str]:
    """``argv`` with option ``opt``'s value set (appended when the base has no ``opt``)."""
    if opt not in argv:
        return [*argv, opt, value]
    i = len(argv) - 1 - argv[::-1].index(opt)
    return [*argv[:i + 1], value, *argv[i + 2:]]


def without(argv: list[str], opt: str) -> list[str]:
    """``argv`` without option ``opt`` and its value."""
    i = argv.index(opt)
    return [*argv[:i], *argv[i + 2:]]


def replace(old: str, new: str) -> Edit:
    def edit(text: str) -> str:
        if old not in text:
            raise InputsError(f"{old!r} is not in the input this case edits")
        return text.replace(old, new, 1)
    return edit


def set_key(key: str, value: str) -> Edit:
    """The first ``key = ...`` line (a TOML file's) with another value."""
    def edit(text: str) -> str:
        new, n = re.subn(rf"^{re.escape(key)} = .*$", f"{key} = {value}", text, count=1, flags=re.M)
        if not n:
            raise InputsError(f"no {key} in the input this case edits")
        return new
    return edit


def drop_lines(start: str) -> Edit:
    return lambda text: "".join(line for line in text.splitlines(True) if not line.startswith(start))


def drop_table(name: str) -> Edit:
    """A TOML table's header and keys removed (up to the next header)."""
    return lambda text: re.sub(rf"^\[{re.escape(name)}\]\n(?:(?!^\[).*\n?)*", "", text, flags=re.M)


class Inputs:
    """The sweep's input files: the repo's, the shared ones, and those made in ``folder`` on first need (a cheap
    group need not wait for three simulated runs)."""

    def __init__(self, folder: Path, shared: Path) -> None:
        self.folder, self.shared = folder, shared
        made = str(folder)
        self.dbc, self.a2l, self.hex = (str(ROOT / "dbc" / n) for n in ("vehicle.dbc", "ecu.a2l", "ecu.hex"))
        self.bench = str(ROOT / "docs" / "channels" / "dyno-bench.toml")
        self.eng = str(ROOT / "runs" / "sim-vehicle" / "engine.toml")
        self.run, self.sheet, self.truth = (f"{made}/run.{s}" for s in ("mcap", "test.toml", "truth.json"))
        self.mf4, self.mot, self.dyno_sim = (f"{made}/{n}" for n in ("run.mf4", "motoring.mcap", "dyno_sim.mcap"))
        self.png, self.empty, self.adir = f"{made}/pic.png", f"{made}/empty.bin", f"{made}/adir"
        self.locked, self.missing = f"{made}/locked.mcap", f"{made}/no_such_file.mcap"
        self.uni, self.unclosed = f"{made}/ünï cöde/run.mcap", f"{made}/unclosed.mcap"
        self.params, self.csv, self.ro = f"{made}/params.toml", f"{made}/cycle.csv", f"{made}/ro"
        self.lab = f"{made}/lab.toml"  # python -m postproc.lab_engine on the shared engine.json
        self.xa2l = str(shared / "xcp-slaves" / "hello_xcp_200.a2l")
        self.engine_json, self.dyno, self.ext01 = (str(shared / "data" / "external" / n)
                                                   for n in ("engine.json", "dyno_warmup.mf4", "ext_01.mf4"))
        self.shared_paths = (self.xa2l, self.engine_json, self.dyno, self.ext01, self.lab)
        self.have_shared = all(Path(p).is_file() for p in self.shared_paths[:4])
        self._made: set[str] = set()

    def makers(self) -> dict[str, Callable[[], None]]:
        return {self.run: lambda: self._simulate(self.run), self.sheet: lambda: self.need(self.run),
                self.truth: lambda: self.need(self.run), self.mf4: self._mf4,
                self.mot: lambda: self._simulate(self.mot, "--cycle", "motoring"),
                self.dyno_sim: lambda: self._simulate(self.dyno_sim, "--cycle", "dyno"),
                self.png: self._png, self.empty: lambda: Path(self.empty).touch(),
                self.adir: lambda: Path(self.adir).mkdir(), self.locked: self._locked,
                self.uni: self._unicode, self.unclosed: self._unclosed, self.params: self._params,
                self.csv: self._csv,
                self.ro: lambda: Path(self.ro).mkdir(mode=0o755), self.lab: self._lab}

    def prepare(self, cases: list[Case]) -> None:
        """Make every input that one of ``cases`` names."""
        refs = [r for c in cases for r in c.references()]
        for path in self.makers():
            if any(path in r for r in refs):
                self.need(path)

    def need(self, path: str) -> None:
        if path not in self._made:
            self._made.add(path)
            self.makers()[path]()

    def needs_shared(self, case: Case) -> bool:
        return any(p in r for r in case.references() for p in self.shared_paths)

    def _command(self, argv: list[str]) -> None:
        done = subprocess.run(argv, capture_output=True, text=True, cwd=self.folder)
        if done.returncode != 0:
            last = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise InputsError(f"cannot make an input: {' '.join(argv[1:])}: {last}")

    def _simulate(self, out: str, *options: str) -> None:
        self._command([*DAQ, "simulate", "--out", out, "--quiet", *options])

    def _mf4(self) -> None:  # the same run as run.mcap: its test sheet beside them both is the same, rewritten
        self.need(self.run)
        self._simulate(self.mf4, "--force")

    def _params(self) -> None:
        self._command([*DAQ, "calibrate", "--a2l", self.a2l, "--image", self.hex, "--save", self.params])

    def _lab(self) -> None:  # the README's lab workflow, first step
        self._command([*LAB_ENGINE, self.engine_json, "--out", self.lab, "--oil-nu40", "46", "--oil-nu100", "8.8",
                       "--lockup-min-oil-degc", "15"])

    def _png(self) -> None:
        import matplotlib
        matplotlib.use("Agg")
        from matplotlib import pyplot
        figure = pyplot.figure(figsize=(0.5, 0.5))
        figure.savefig(self.png)
        pyplot.close(figure)

    def _csv(self) -> None:  # too short for a cycle: a cycle file's own refusal
        Path(self.csv).write_text("time_s,speed_kmh\n0,0\n10,20\n20,30\n30,0\n")

    def _locked(self) -> None:
        Path(self.locked).write_bytes(b"\x89MCAP0\r\n")
        os.chmod(self.locked, 0)

    def _unicode(self) -> None:
        self.need(self.run)
        Path(self.uni).parent.mkdir()
        shutil.copy(self.run, self.uni)

    def _unclosed(self) -> None:  # a recording cut short: no summary, no footer
        self.need(self.run)
        with open(self.run, "rb") as run:
            Path(self.unclosed).write_bytes(run.read(3_000_000))


class Sweep:
    """The case list, added by the group functions below through these helpers."""

    def __init__(self, inputs: Inputs) -> None:
        self.i = inputs
        self.cases: list[Case] = []

    def case(self, name: str, argv: list[str], **kw: object) -> None:
        self.cases.append(Case(name, argv, **kw))  # type: ignore[arg-type]

    def bad_inputs(self, prefix: str, base: list[str], good: str, wrong_kind: str | None = None) -> None:
        """The input ``good`` of ``base`` missing, a folder, empty, a PNG, another kind of file, unreadable."""
        i = self.i
        for what, path in (("missing", i.missing), ("dir", i.adir), ("empty", i.empty), ("png", i.png),
                           ("wrongkind", wrong_kind or i.eng)):
            self.case(f"{prefix}/{what}", swap(base, good, path))
        self.case(f"{prefix}/unreadable", swap(base, good, i.locked), nobody=True)

    def bad_outputs(self, prefix: str, base: list[str], good: str, isdir_ok: bool = False) -> None:
        """The output ``good`` of ``base`` in a missing folder (made: fine), a folder, unwritable, in /proc, unicode."""
        ext = os.path.splitext(good)[1]
        self.case(f"{prefix}/nodir", swap(base, good, NODIR + ext), ok0=True, made=NODIR + ext)
        self.case(f"{prefix}/isdir", swap(base, good, T), ok0=isdir_ok)
        self.case(f"{prefix}/rodir", swap(base, good, f"{self.i.ro}/x{ext}"), nobody=True)
        self.case(f"{prefix}/proc", swap(base, good, f"/proc/x{ext}"))
        self.case(f"{prefix}/unicode", swap(base, good, f"{T}/ünï cöde {os.path.basename(good)}"), ok0=True)

    def numbers(self, prefix: str, base: list[str], opt: str, values: tuple[str, ...] = NUMBERS,
                ok: tuple[str, ...] = ()) -> None:
        """Option ``opt`` with each of ``values`` (those in ``ok`` are right to take)."""
        for v in values:
            self.case(f"{prefix}{opt}={v or 'EMPTY'}", set_opt(base, opt, v), ok0=v in ok)


CYCLE_CSVS = {"notrise": "time_s,speed_kmh\n0,0\n10,20\n5,30\n30,0\n", "nospeed": "time_s,foo\n0,0\n10,20\n",
              "negspeed": "time_s,speed_kmh\n0,0\n10,-20\n20,0\n", "nanspeed": "time_s,speed_kmh\n0,0\n10,nan\n20,0\n",
              "text": "time_s,speed_kmh\n0,0\n10,abc\n20,0\n", "onerow": "time_s,speed_kmh\n0,0\n",
              "phases-interleaved": "time_s,speed_kmh,phase\n0,0,a\n10,20,b\n20,30,a\n30,0,b\n",
              "huge-time": "time_s,speed_kmh\n0,0\n1e12,20\n"}


def simulate_cases(s: Sweep) -> None:
    i, out = s.i, f"{T}/r.mcap"
    sim = [*DAQ, "simulate", "--out", out, "--quiet", "--cycle", "udds"]
    s.case("simulate/base", sim, ok0=True)
    s.case("simulate/base-mf4", swap(sim, out, f"{T}/r.mf4"), ok0=True)
    s.bad_outputs("simulate/out", sim, out)
    s.case("simulate/out-badext", swap(sim, out, f"{T}/r.csv"))
    s.case("simulate/out-noext", swap(sim, out, f"{T}/r"))
    s.case("simulate/out-exists", sim, copy={"r.mcap": i.run})
    s.case("simulate/out-sheet-exists", sim, copy={"r.test.toml": i.sheet})
    s.case("simulate/cycle-bad", swap(sim, "udds", "nope"))
    s.case("simulate/cycle-twice", [*sim, "--cycle", "hwfet"], ok0=True)
    s.case("simulate/cycle-file+cycle", [*sim, "--cycle-file", i.csv], ok0=True)
    s.bad_inputs("simulate/cycle-file", [*sim, "--cycle-file", i.csv], i.csv, wrong_kind=i.png)
    for name, text in CYCLE_CSVS.items():
        s.case(f"simulate/cycle-csv-{name}", [*sim, "--cycle-file", f"{T}/c.csv"], files={"c.csv": text})
    for opt, ok in (("--ambient", ("-1", "0")), ("--soak", ("0",)), ("--seed", ("-1", "0")),
                    ("--viscosity-exponent", ("0",))):
        s.numbers("simulate/", sim, opt, ok=ok)
    s.case("simulate/ambient=200", [*sim, "--ambient", "200"])
    s.case("simulate/ambient=-100", [*sim, "--ambient", "-100"])
    s.case("simulate/effects-bad", [*sim, "--effects", "nope"])
    s.case("simulate/effects-empty", [*sim, "--effects", ""], ok0=True)
    s.case("simulate/effects-dup", [*sim, "--effects", "raised_idle,raised_idle"], ok0=True)
    s.case("simulate/physics-bad", [*sim, "--physics", "nope"])
    for name, value in (("badname", "Nope=1"), ("outside", "CatHeatRetard=99"), ("nan", "CatHeatRetard=nan"),
                        ("text", "CatHeatRetard=abc"), ("noeq", "CatHeatRetard")):
        s.case(f"simulate/calib-{name}", [*sim, "--calibration", value])
    s.bad_inputs("simulate/calib-file", [*sim, "--calibration", i.params], i.params)
    s.case("simulate/calib-file-badext", [*sim, "--calibration", i.csv])
    s.case("simulate/out+interface", [*sim, "--interface", "virtual", "--channel", "x"])
    s.case("simulate/xcp-with-out", [*sim, "--xcp", "udp"])
    s.case("simulate/live-with-out", [*sim, "--live", "abc"])
    s.case("simulate/truth-with-out", [*sim, "--truth", f"{T}/t.json"])
    s.case("simulate/nothing", [*DAQ, "simulate", "--quiet"])
    s.case("simulate/unicode-out", swap(sim, out, f"{T}/ünï cöde.mcap"), ok0=True)
    for ext in ("mcap", "mf4"):
        s.case("simulate/sigint" + ("-mf4" if ext == "mf4" else ""),
               [*DAQ, "simulate", "--out", f"{T}/r.{ext}", "--cycle", "ftp75"], sigint=1.0, leftover=f"{T}/r.{ext}")


def simulate_bus_cases(s: Sweep) -> None:
    """`daq simulate` onto python-can's virtual bus: no hardware."""
    bus = [*DAQ, "simulate", "--interface", "virtual", "--channel", "sw43sim", "--cycle", "udds", "--speedup", "1000",
           "--quiet"]
    s.case("simulate-bus/base", bus, ok0=True)
    s.numbers("simulate-bus/", bus, "--speedup", SMALL_NUMBERS)
    s.numbers("simulate-bus/", bus, "--start-delay", SMALL_NUMBERS, ok=("0",))
    s.numbers("simulate-bus/", bus, "--bitrate", ("-1", "0", "nan", "abc", "500000"), ok=("500000",))
    s.case("simulate-bus/interface-bad", swap(bus, "virtual", "nope"))
    s.case("simulate-bus/no-channel", without(bus, "--channel"), ok0=True)
    for port in ("0", "70000", "abc", "-1"):
        s.case(f"simulate-bus/xcp-port={port}", [*bus, "--xcp", "udp", "--xcp-port", port])
    s.case("simulate-bus/xcp-host-unresolvable", [*bus, "--xcp", "udp", "--xcp-host", "no.such.host.invalid"])
    s.case("simulate-bus/xcp-bad", [*bus, "--xcp", "eth"])
    s.case("simulate-bus/xcp-locked-bad", [*bus, "--xcp", "udp", "--xcp-port", "25901", "--xcp-locked", "nope"])
    s.case("simulate-bus/xcp-locked-noxcp", [*bus, "--xcp-locked", "daq"])
    for v in ("0", "70000", "abc", "host:", ":", "no.such.host.invalid:8765", "127.0.0.1:-1", "1:2:3"):
        s.case(f"simulate-bus/live={v}", [*bus, "--live", v])
    s.numbers("simulate-bus/", [*bus, "--live", "0"], "--live-rate", SMALL_NUMBERS)
    s.case("simulate-bus/live-layout-nodir", [*bus, "--live", "28771", "--live-layout", NODIR + ".json"])
    s.case("simulate-bus/live-layout-isdir", [*bus, "--live", "28772", "--live-layout", s.i.adir])
    for opt, ext in (("--truth", ".json"), ("--test-sheet", ".test.toml")):
        s.case(f"simulate-bus/{opt[2:]}-nodir", [*bus, opt, NODIR + ext])
        s.case(f"simulate-bus/{opt[2:]}-isdir", [*bus, opt, s.i.adir])
    s.case("simulate-bus/test-sheet-exists", [*bus, "--test-sheet", f"{T}/s.test.toml"],
           copy={"s.test.toml": s.i.sheet})
    s.case("simulate-bus/truth-exists", [*bus, "--truth", f"{T}/t.json"], copy={"t.json": s.i.truth})


def record_base(s: Sweep) -> list[str]:
    return [*DAQ, "record", "--interface", "virtual", "--channel", "sw43rec", "--dbc", s.i.dbc, "--out",
            f"{T}/rec.mcap", "--duration", "1", "--quiet"]


def record_cases(s: Sweep) -> None:
    i, rec, out = s.i, record_base(s), f"{T}/rec.mcap"
    s.case("record/base", rec, ok0=True)
    s.case("record/base-mf4", swap(rec, out, f"{T}/rec.mf4"), ok0=True)
    s.bad_inputs("record/dbc", rec, i.dbc, wrong_kind=i.run)
    s.case("record/dbc-a2l", swap(rec, i.dbc, i.a2l))
    s.bad_outputs("record/out", rec, out)
    s.case("record/out-badext", swap(rec, out, f"{T}/rec.csv"))
    s.case("record/out-exists", rec, copy={"rec.mcap": i.run})
    s.numbers("record/", rec, "--duration", SMALL_NUMBERS)
    s.numbers("record/", rec, "--time-scale", SMALL_NUMBERS)
    s.numbers("record/", rec, "--bitrate", ("-1", "0", "nan", "abc"))
    s.case("record/interface-bad", swap(rec, "virtual", "nope"))
    s.case("record/no-channel", without(rec, "--channel"))
    s.case("record/no-interface", without(rec, "--interface"))
    s.case("record/channel-twice", [*rec, "--channel", "sw43rec2"], ok0=True)
    s.bad_inputs("record/test", [*rec, "--test", i.sheet], i.sheet, wrong_kind=i.run)
    for name, edit in (("missing-key", drop_lines("phase3_fuel_g")), ("wrong-type", set_key("phase1_fuel_g", '"abc"')),
                       ("negative-bag", set_key("phase1_fuel_g", "-5.0")), ("bad-toml", replace("[bags]", "[bags")),
                       ("no-test-table", replace("[test]", "[tst]"))):
        s.case(f"record/test-{name}", [*rec, "--test", f"{T}/x.test.toml"], edit={"x.test.toml": (i.sheet, edit)},
               ok0=name == "missing-key")
    config = [*without(without(rec, "--interface"), "--channel"), "--config", f"{T}/c.ini"]
    ini = "[default]\ninterface = virtual\nchannel = sw43cfg\n"
    s.bad_inputs("record/config", config, f"{T}/c.ini", wrong_kind=i.png)
    s.case("record/config-base", config, ok0=True, files={"c.ini": ini})
    s.case("record/config-badctx", [*config, "--context", "nope"], files={"c.ini": ini})
    s.case("record/config-nointerface", config, files={"c.ini": "[default]\nchannel = sw43cfg\n"})
    s.case("record/config-garbage", config, files={"c.ini": "{{{ not ini"})
    record_option_cases(s, rec)


def record_option_cases(s: Sweep, rec: list[str]) -> None:
    """`daq record`'s experiment file, live view, Ctrl-C and a few more."""
    i = s.i
    s.bad_inputs("record/experiment", [*rec, "--experiment", f"{T}/e.toml"], f"{T}/e.toml", wrong_kind=i.png)
    s.case("record/experiment-badkey", [*rec, "--experiment", f"{T}/e.toml", "--a2l", i.a2l],
           files={"e.toml": "[[measure]]\nnom = 'IgnAngleAct'\n"})
    s.case("record/experiment-wrongtype", [*rec, "--experiment", f"{T}/e.toml", "--a2l", i.a2l],
           files={"e.toml": "measure = 5\n"})
    for v in ("0", "70000", "abc", "host:", "no.such.host.invalid:8765", "1:2:3"):
        s.case(f"record/live={v}", [*rec, "--live", v])
    s.numbers("record/", [*rec, "--live", "0"], "--live-rate", SMALL_NUMBERS)
    s.case("record/live-layout-nodir", [*rec, "--live", "28773", "--live-layout", NODIR + ".json"])
    s.case("record/live-layout-isdir", [*rec, "--live", "28774", "--live-layout", i.adir])
    s.case("record/sigint", set_opt(rec, "--duration", "30"), sigint=2.5)
    s.case("record/unicode-out", swap(rec, f"{T}/rec.mcap", f"{T}/ünï cöde.mcap"), ok0=True)
    s.case("record/fd-virtual", [*rec, "--fd"], ok0=True)


def record_xcp_cases(s: Sweep) -> None:
    """`daq record` with XCP: nobody listens on its ports, so each case is refused before or at the connect."""
    i, rec = s.i, record_base(s)
    xr = [*rec, "--a2l", i.a2l, "--xcp", "udp", "--xcp-port", "25907", "--measure", "IgnAngleAct"]
    s.bad_inputs("record/a2l", xr, i.a2l, wrong_kind=i.dbc)
    for port in ("0", "70000", "abc", "-1"):
        s.case(f"record/xcp-port={port}", set_opt(xr, "--xcp-port", port))
    s.case("record/xcp-host-unresolvable", [*xr, "--xcp-host", "no.such.host.invalid"])
    s.case("record/xcp-nobody-listening", xr)
    s.case("record/xcp-no-a2l", [*rec, "--xcp", "udp"])
    s.case("record/measure-no-xcp", [*rec, "--a2l", i.a2l, "--measure", "IgnAngleAct"])
    for name, value in (("unknown", "Nope"), ("bad-raster", "IgnAngleAct@7ms"), ("empty", "")):
        s.case(f"record/measure-{name}", set_opt(xr, "--measure", value))
    for name, value in (("missing", f"{i.folder}/nope.so"), ("png", i.png), ("badmod", "no_such_mod:key"),
                        ("badfunc", "os:no_such_func")):
        s.case(f"record/seed-key-{name}", [*xr, "--xcp-seed-key", value])
    s.case("record/snapshot-unknown", [*xr, "--calibration-snapshot", "Nope"])
    s.case("record/snapshot-no-xcp", [*rec, "--a2l", i.a2l, "--calibration-snapshot", "all"])


def a2l_cases(s: Sweep) -> None:
    i = s.i
    info = [*DAQ, "a2l", "info", i.a2l]
    s.case("a2l-info/base", info, ok0=True)
    s.case("a2l-info/xcplite", swap(info, i.a2l, i.xa2l), ok0=True)
    s.bad_inputs("a2l-info/file", info, i.a2l, wrong_kind=i.dbc)
    s.case("a2l-info/mcap", swap(info, i.a2l, i.run))
    s.case("a2l-info/unicode", swap(info, i.a2l, f"{T}/ä b.a2l"), ok0=True, copy={"ä b.a2l": i.a2l})
    s.case("a2l-info/truncated", swap(info, i.a2l, f"{T}/t.a2l"), edit={"t.a2l": (i.a2l, lambda t: t[:3000])})
    s.case("a2l-info/latin1", swap(info, i.a2l, f"{T}/l.a2l"), ok0=True,
           edit={"l.a2l": (i.a2l, replace("deg BTDC", "°BTDC"))})
    find = [*DAQ, "a2l", "find", "Ign", "--a2l", i.a2l]
    s.case("a2l-find/base", find, ok0=True)
    s.bad_inputs("a2l-find/a2l", find, i.a2l, wrong_kind=i.dbc)
    for name, pattern in (("nomatch", "zzzz"), ("badglob", "["), ("empty-pattern", "")):
        s.case(f"a2l-find/{name}", swap(find, "Ign", pattern), ok0=True)
    s.numbers("a2l-find/", find, "--limit", ("-1", "0", "abc", "1e300"))


CALIBRATE_SETS = {"outside": "CatHeatRetard=99", "negative": "CatHeatRetard=-1", "nan": "CatHeatRetard=nan",
                  "inf": "CatHeatRetard=inf", "text": "CatHeatRetard=abc", "noeq": "CatHeatRetard",
                  "empty": "CatHeatRetard=", "unknown": "Nope=1", "curve-scalar": "WarmUp.IdleByCoolant=5",
                  "curve-short": "WarmUp.IdleByCoolant=[1,2]", "huge": "CatHeatDuration=1e300",
                  "float-ubyte": "CatHeatRetard=12.5"}
CALIBRATE_FILES = {"badvalue": '[parameters.CatHeatRetard]\nvalue = "abc"\n',
                   "outside": "[parameters.CatHeatRetard]\nvalue = 99\n", "unknown": "[parameters.Nope]\nvalue = 1\n",
                   "novalue": "[parameters.CatHeatRetard]\nunit = 'deg'\n", "badtoml": "[parameters.CatHeatRetard\n"}


def calibrate_image_cases(s: Sweep) -> None:
    """`daq calibrate` on the repo's offline image (dbc/ecu.hex)."""
    i = s.i
    image = [*DAQ, "calibrate", "--a2l", i.a2l, "--image", i.hex]
    cal, new = [*image, "--get", "all"], f"{T}/new.hex"
    s.case("calibrate/base", cal, ok0=True)
    s.bad_inputs("calibrate/a2l", cal, i.a2l, wrong_kind=i.dbc)
    s.bad_inputs("calibrate/image", cal, i.hex, wrong_kind=i.png)
    s.case("calibrate/image-a2l", swap(cal, i.hex, i.a2l))
    s.case("calibrate/image-badext", swap(cal, i.hex, f"{T}/i.xyz"), copy={"i.xyz": i.hex})
    for name, value in (("unknown", "Nope"), ("empty", ""), ("comma", "CatHeatRetard,,CatHeatEnable")):
        s.case(f"calibrate/get-{name}", set_opt(cal, "--get", value), ok0=name == "comma")
    cset = [*image, "--out", new, "--set"]
    s.case("calibrate/set-base", [*cset, "CatHeatRetard=12"], ok0=True)
    for name, value in CALIBRATE_SETS.items():
        s.case(f"calibrate/set-{name}", [*cset, value], ok0=name in ("float-ubyte", "curve-scalar"))
    s.case("calibrate/set-no-out", [*image, "--set", "CatHeatRetard=12"])
    s.case("calibrate/set-twice", [*cset, "CatHeatRetard=12", "--set", "CatHeatRetard=13"])
    s.bad_outputs("calibrate/out", [*cset, "CatHeatRetard=12"], new)
    s.case("calibrate/out-is-image", [*image, "--out", i.hex, "--set", "CatHeatRetard=12"])
    s.case("calibrate/out-badext", [*image, "--out", f"{T}/n.xyz", "--set", "CatHeatRetard=12"])
    s.bad_inputs("calibrate/file", [*image, "--out", new, "--file", i.params], i.params)
    for name, text in CALIBRATE_FILES.items():
        s.case(f"calibrate/file-{name}", [*image, "--out", new, "--file", f"{T}/p.toml"], files={"p.toml": text})
    s.case("calibrate/file-dcm-garbage", [*image, "--out", new, "--file", f"{T}/p.dcm"],
           files={"p.dcm": "KONSERVIERUNG_FORMAT 2.0\nFESTWERT CatHeatRetard\n  WERT abc\nEND\n"})
    s.case("calibrate/file-cdfx-garbage", [*image, "--out", new, "--file", f"{T}/p.cdfx"],
           files={"p.cdfx": "<MSRSW><oops>"})
    s.case("calibrate/save-base", [*image, "--save", f"{T}/s.toml"], ok0=True)
    s.bad_outputs("calibrate/save", [*image, "--save", f"{T}/s.toml"], f"{T}/s.toml")
    s.case("calibrate/save-badext", [*image, "--save", f"{T}/s.xyz"])
    s.case("calibrate/save-exists", [*image, "--save", f"{T}/s.toml"], copy={"s.toml": i.params})
    calibrate_option_cases(s, cal)


def calibrate_option_cases(s: Sweep, cal: list[str]) -> None:
    """`daq calibrate`'s page, image base, --diff and XCP (nobody listens on its ports)."""
    i = s.i
    s.case("calibrate/page-bad", [*cal, "--page", "nope"])
    s.case("calibrate/page-image", [*cal, "--page", "reference"])
    s.case("calibrate/image-base-bad", [*cal, "--image-base", "zz"])
    s.case("calibrate/image-base-neg", [*swap(cal, i.hex, f"{T}/i.bin"), "--image-base", "-5"],
           files={"i.bin": "\0" * 64})
    s.case("calibrate/bin-too-small", [*swap(cal, i.hex, f"{T}/i.bin"), "--image-base", "0x410000"],
           files={"i.bin": "\0" * 4})
    s.case("calibrate/image+xcp", [*cal, "--xcp", "udp"])
    s.case("calibrate/nothing", [*DAQ, "calibrate", "--a2l", i.a2l])
    s.case("calibrate/no-a2l", [*DAQ, "calibrate", "--image", i.hex, "--get", "all"])
    diff = [*DAQ, "calibrate", "--a2l", i.a2l, "--diff", i.hex, i.params]
    s.case("calibrate/diff-base", diff, ok0=True)
    for name, other in (("missing", i.missing), ("png", i.png), ("dir", i.adir), ("ecu-noxcp", "ecu")):
        s.case(f"calibrate/diff-{name}", swap(diff, i.params, other))
    xcp = [*DAQ, "calibrate", "--a2l", i.a2l, "--xcp", "udp"]
    for port in ("0", "70000", "abc"):
        s.case(f"calibrate/xcp-port={port}", [*xcp, "--xcp-port", port, "--get", "all"])
    s.case("calibrate/xcp-host-unresolvable", [*xcp, "--xcp-host", "no.such.host.invalid", "--get", "all"])
    s.case("calibrate/xcp-nobody-listening", [*xcp, "--xcp-port", "25908", "--get", "all"])
    s.case("calibrate/xcp-tcp-nobody", [*swap(xcp, "udp", "tcp"), "--xcp-port", "25909", "--get", "all"])
    s.case("calibrate/download-missing", [*xcp, "--xcp-port", "25910", "--download", i.missing])
    s.case("calibrate/upload-nodir", [*xcp, "--xcp-port", "25911", "--upload-image", NODIR + ".hex"])
    s.case("calibrate/xcp-a2l-xcplite", swap(cal, i.a2l, i.xa2l))


def recover_cases(s: Sweep) -> None:
    i = s.i
    recover = [*DAQ, "recover", f"{T}/u.mcap", "--quiet"]
    s.case("recover/base", recover, ok0=True, copy={"u.mcap": i.unclosed})
    s.case("recover/closed", recover, ok0=True, copy={"u.mcap": i.run})
    s.bad_inputs("recover/file", swap(recover, f"{T}/u.mcap", i.run), i.run)
    s.bad_outputs("recover/out", [*DAQ, "recover", i.unclosed, "--out", f"{T}/o.mcap", "--quiet"], f"{T}/o.mcap")
    s.case("recover/out-same", [*recover, "--out", f"{T}/u.mcap"], copy={"u.mcap": i.unclosed})
    s.case("recover/out-badext", [*DAQ, "recover", i.unclosed, "--out", f"{T}/o.csv"])
    s.case("recover/mf4-nojournal", [*DAQ, "recover", f"{T}/r.mf4"], copy={"r.mf4": i.mf4}, ok0=True)
    s.case("recover/truncated-header", [*DAQ, "recover", f"{T}/u.mcap"], files={"u.mcap": "\x89MCAP0\r\n"})


def export_cases(s: Sweep) -> None:
    i, out = s.i, f"{T}/o.csv"
    exp = [*DAQ, "export", i.run, out, "--to", "csv", "--quiet"]
    s.case("export/base", exp, ok0=True)
    for to, ext in (("foxglove", "mcap"), ("parquet", "parquet"), ("mf4", "mf4")):
        s.case(f"export/base-{to}", set_opt(swap(exp, out, f"{T}/o.{ext}"), "--to", to), ok0=True)
    s.case("export/base-mf4-run", swap(exp, i.run, i.mf4), ok0=True)
    s.bad_inputs("export/run", exp, i.run)
    s.bad_outputs("export/out", exp, out)
    s.case("export/out-is-run", set_opt(swap(exp, out, i.run), "--to", "foxglove"))
    s.case("export/out-exists", exp, copy={"o.csv": i.csv})
    s.case("export/out-ext-mismatch", swap(exp, out, f"{T}/o.parquet"))
    s.case("export/to-bad", set_opt(exp, "--to", "xlsx"))
    s.case("export/to-twice", [*exp, "--to", "parquet"])
    for name, value in (("unknown", "Nope"), ("empty", ""), ("some", "EMS_EngSpeed,Nope")):
        s.case(f"export/signals-{name}", [*exp, "--signals", value])
    for v in ("0", "-1s", "abc", "1e300s", "nan", "0ms", "100xs", "1h"):
        s.case(f"export/raster={v}", [*exp, "--raster", v], ok0=v == "1h")
    for v in ("-1", "nan", "inf", "abc", "1e300"):
        s.case(f"export/start={v}", [*exp, "--start", v], ok0=v == "-1")
        s.case(f"export/end={v}", [*exp, "--end", v], ok0=v in ("inf", "1e300"))
    s.case("export/start>end", [*exp, "--start", "100", "--end", "50"])
    s.case("export/start>dur", [*exp, "--start", "1e6"])
    s.bad_inputs("export/dbc", [*exp, "--dbc", i.dbc], i.dbc, wrong_kind=i.run)
    for name, value in (("badch", "x:" + i.dbc), ("ch99", "99:" + i.dbc), ("a2l", i.a2l)):
        s.case(f"export/dbc-{name}", [*exp, "--dbc", value])
    for name, ext, to in (("sigint", "mcap", "foxglove"), ("sigint-parquet", "parquet", "parquet")):
        s.case(f"export/{name}", [*DAQ, "export", i.run, f"{T}/o.{ext}", "--to", to], sigint=1.0,
               leftover=f"{T}/o.{ext}")
    s.case("export/unicode-run", swap(exp, i.run, i.uni), ok0=True)


def report_base(s: Sweep) -> list[str]:
    return [*POSTPROC, "report", s.i.run, "--out", f"{T}/rep", "--quiet"]


def report_cases(s: Sweep) -> None:
    i, rep = s.i, report_base(s)
    s.case("report/base", rep, ok0=True)
    s.case("report/base-engine", [*rep, "--engine", i.eng], ok0=True)
    s.bad_inputs("report/run", rep, i.run)
    s.bad_outputs("report/out", rep, f"{T}/rep", isdir_ok=True)
    s.case("report/out-is-file", swap(rep, f"{T}/rep", i.run))
    s.case("report/out-exists", rep, copy={"rep/summary.json": i.truth})
    s.case("report/unicode", swap(rep, i.run, i.uni), ok0=True)
    s.case("report/no-sheet", swap(rep, i.run, f"{T}/r.mcap"), copy={"r.mcap": i.run}, ok0=True)  # bags embedded
    for opt in ("--viscosity-exponent", "--ua", "--viscous-fraction", "--torque-friction-share"):
        # UA 0 (no wall heat) is a documented override, 2 W/K a number in range
        s.numbers("report/", rep, opt, (*NUMBERS[:-1], "2"), ok=("0", "2") if opt == "--ua" else ("0",))
    for opt in ("--evo-reference", "--friction-temperature", "--evo-loss", "--wall-temperature", "--hot-map",
                "--ua-heat-flow", "--cycle"):
        s.case(f"report/{opt}=bad", [*rep, opt, "nope"])
    s.case("report/cycle-wrong", [*rep, "--cycle", "hwfet"])
    s.case("report/cycle+cycle-file", [*rep, "--cycle", "ftp75", "--cycle-file", i.csv])
    s.bad_inputs("report/cycle-file", [*rep, "--cycle-file", i.csv], i.csv, wrong_kind=i.png)
    for name in ("phases-interleaved", "notrise"):
        s.case(f"report/cycle-file-{name}", [*rep, "--cycle-file", f"{T}/c.csv"], files={"c.csv": CYCLE_CSVS[name]})
    s.bad_inputs("report/ecu", [*rep, "--ecu", i.mf4], i.mf4)
    s.bad_inputs("report/hot", [*rep, "--hot", i.run], i.run)
    s.bad_inputs("report/validate", [*rep, "--validate-against", i.run], i.run)
    s.case("report/validate-self", [*rep, "--validate-against", i.run])
    s.bad_inputs("report/channels", [*rep, "--channels", i.bench], i.bench, wrong_kind=i.png)
    for name, text in CHANNEL_MAPS.items():
        s.case(f"report/channels-{name}", [*rep, "--channels", f"{T}/m.toml"], files={"m.toml": text})
    s.bad_inputs("report/dbc", [*rep, "--dbc", i.dbc], i.dbc, wrong_kind=i.run)
    s.case("report/dbc-badch", [*rep, "--dbc", "x:" + i.dbc])
    s.case("report/dbc-empty", [*rep, "--dbc", ""])
    s.case("report/wrong-run-kind-dyno", swap(rep, i.run, i.dyno_sim))
    s.case("report/lab-run-no-engine", swap(rep, i.run, i.ext01))
    s.case("report/sigint", [*POSTPROC, "report", i.run, "--out", f"{T}/rep"], sigint=1.0,
           leftover=f"{T}/rep/report.html")


CHANNEL_MAPS = {"badtoml": "[channels\n", "no-table": "x = 1\n", "unknown-contract": "[channels]\nNope = 'x'\n",
                "wrong-type": "[channels]\nEMS_EngSpeed = 5\n",
                "bad-unit": "[channels]\nEMS_EngSpeed = { channel = 'EMS_EngSpeed', unit = 'furlong' }\n",
                "bad-regex": "[channels]\nEMS_EngSpeed = { regex = '([' }\n", "channels-str": "channels = 'x'\n"}
SHEET_EDITS: dict[str, Edit] = {
    "missing-key": drop_lines("phase3_fuel_g"), "wrong-type": set_key("phase1_fuel_g", '"abc"'),
    "negative-bag": set_key("phase1_fuel_g", "-5.0"), "zero-bag": set_key("phase3_fuel_g", "0.0"),
    "nan-bag": set_key("phase1_fuel_g", "nan"), "inf-bag": set_key("phase1_fuel_g", "inf"),
    "huge-bag": set_key("phase1_fuel_g", "1e300"), "bool-bag": set_key("phase1_fuel_g", "true"),
    "cold<hot": set_key("phase1_fuel_g", "200.0"), "bad-cycle": set_key("cycle", '"nope"'),
    "cycle-int": set_key("cycle", "5"), "ambient-text": set_key("ambient_degC", '"warm"'),
    "ambient-nan": set_key("ambient_degC", "nan"), "soak-neg": set_key("soak_s", "-600.0"),
    "lhv-zero": set_key("lhv_mj_per_kg", "0"), "lhv-text": set_key("lhv_mj_per_kg", '"x"'),
    "density-neg": set_key("density_kg_per_l", "-0.745"), "bags-not-table": replace("[bags]", "bags = 5\n[bagz]"),
    "no-bags": drop_lines("[bags]"), "no-test": replace("[test]", "[tst]"), "bad-toml": replace("[bags]", "[bags"),
    "effects-str": set_key("effects", '"x"'), "dup-key": replace("[bags]\n", "[bags]\nphase2_fuel_g = 3.0\n")}


def report_sheet_cases(s: Sweep) -> None:
    """`postproc report` on a copy of the run beside a test sheet with one wrong entry."""
    i = s.i
    rep, run = swap(report_base(s), i.run, f"{T}/r.mcap"), {"r.mcap": i.run}
    for name, edit in SHEET_EDITS.items():
        s.case(f"report/sheet-{name}", rep, copy=run, edit={"r.test.toml": (i.sheet, edit)},
               ok0=name in ("effects-str", "cold<hot"))
    s.case("report/sheet-empty", rep, copy=run, files={"r.test.toml": ""})
    s.case("report/sheet-dir", rep, copy=run, files={"r.test.toml/x": ""})
    s.case("report/sheet-unreadable", rep, copy={**run, "r.test.toml": i.sheet}, locked="r.test.toml", nobody=True)
    s.case("report/sheet-png", rep, copy={**run, "r.test.toml": i.png})


def first_row(edit: Callable[[str], str]) -> Edit:
    """The fuel map's first row (``  [0, 0, ...``) edited."""
    return lambda text: re.sub(r"^  \[.*$", lambda m: edit(m.group(0)), text, count=1, flags=re.M)


ENGINE_EDITS: dict[str, Edit] = {
    "wrong-type": set_key("displacement_m3", '"big"'), "neg-displacement": set_key("displacement_m3", "-0.000999"),
    "zero-cyl": set_key("cylinders", "0"), "float-cyl": set_key("cylinders", "2.5"),
    "nan-idle": set_key("idle_rpm", "nan"), "no-engine": drop_lines("[engine]"), "no-fuel": drop_lines("[fuel]"),
    "no-friction": drop_table("friction"), "no-full-load": drop_table("full_load"),
    "no-oil": drop_table("friction.oil"),
    "no-fuel-map": drop_table("fuel_map"), "map-ragged": first_row(lambda row: row.replace("[0, 0, ", "[", 1)),
    "map-unsorted": lambda text: re.sub(r"^speed_rpm = \[(\d+), (\d+),", r"speed_rpm = [\2, \1,", text, count=1,
                                        flags=re.M),
    "map-text": first_row(lambda row: row.replace("[0,", '["a",', 1)),
    "i-neg": set_key("viscosity_exponent", "-0.5"), "i-text": set_key("viscosity_exponent", '"x"'),
    "i-nan": set_key("viscosity_exponent", "nan"), "nu40<nu100": set_key("nu40_mm2_s", "4"),
    "nu-zero": set_key("nu100_mm2_s", "0"),
    "table-as-value": replace("[friction.oil]", "[friction.oil]\n[friction.oil.x]"),
    "engine-is-array": replace("[engine]", "engine = 5\n[enginex]")}
# an engine file without these has named defaults, listed in the report
ENGINE_DEFAULTS = ("no-fuel-map", "no-oil", "no-full-load", "table-as-value", "no-friction")


def report_engine_cases(s: Sweep) -> None:
    """`postproc report --engine` with the repo's engine file missing, of another kind, or with one wrong entry."""
    i, rep = s.i, report_base(s)
    s.bad_inputs("report/engine", [*rep, "--engine", i.eng], i.eng, wrong_kind=i.sheet)
    for name, edit in ENGINE_EDITS.items():
        s.case(f"report/engine-{name}", [*rep, "--engine", f"{T}/e.toml"], edit={"e.toml": (i.eng, edit)},
               ok0=name in ENGINE_DEFAULTS)


def channels_cases(s: Sweep) -> None:
    i = s.i
    ch = [*POSTPROC, "channels", i.run]
    s.case("channels/base", ch, ok0=True)
    s.case("channels/base-json", [*ch, "--json"], ok0=True)
    s.case("channels/base-dyno-map", [*POSTPROC, "channels", i.dyno, "--channels", i.bench], ok0=True)
    s.bad_inputs("channels/run", ch, i.run)
    s.case("channels/run-dbc", swap(ch, i.run, i.dbc))
    s.case("channels/run-csv", swap(ch, i.run, i.csv))
    s.case("channels/unicode", swap(ch, i.run, i.uni), ok0=True)
    s.bad_inputs("channels/map", [*ch, "--channels", i.bench], i.bench, wrong_kind=i.png)
    for name in ("badtoml", "wrong-type", "unknown-contract", "channels-str", "bad-regex"):
        s.case(f"channels/map-{name}", [*ch, "--channels", f"{T}/m.toml"], files={"m.toml": CHANNEL_MAPS[name]})
    s.bad_inputs("channels/dbc", [*ch, "--dbc", i.dbc], i.dbc, wrong_kind=i.run)
    s.case("channels/dbc-twice-same-ch", [*ch, "--dbc", i.dbc, "--dbc", i.dbc])
    s.case("channels/dbc-png-ch", [*ch, "--dbc", "0:" + i.png])


def fit_friction_cases(s: Sweep) -> None:
    """`postproc fit-friction` as the README's lab workflow runs it on the shared dyno warm-up."""
    i = s.i
    ff = [*POSTPROC, "fit-friction", i.dyno, "--engine", i.lab, "--channels", i.bench]
    s.case("fit-friction/base", ff, ok0=True)
    s.case("fit-friction/base-sim", [*POSTPROC, "fit-friction", i.dyno_sim], ok0=True)
    s.bad_inputs("fit-friction/run", ff, i.dyno)
    s.case("fit-friction/run-ftp75", swap(ff, i.dyno, i.run))
    s.case("fit-friction/run-ftp75-nomap", [*POSTPROC, "fit-friction", i.run])
    s.case("fit-friction/no-map", without(ff, "--channels"))
    s.bad_inputs("fit-friction/engine", ff, i.lab, wrong_kind=i.sheet)
    s.case("fit-friction/engine-wrong-type", swap(ff, i.lab, f"{T}/e.toml"),
           edit={"e.toml": (i.lab, set_key("cylinders", '"three"'))})
    s.case("fit-friction/engine-no-friction", swap(ff, i.lab, f"{T}/e.toml"),  # named defaults
           edit={"e.toml": (i.lab, drop_table("friction"))}, ok0=True)
    s.bad_inputs("fit-friction/channels", ff, i.bench, wrong_kind=i.png)
    s.case("fit-friction/wall-temp-unknown", [*ff, "--wall-temp", "Nope"])
    s.case("fit-friction/wall-temp-empty", [*ff, "--wall-temp", ""])
    s.bad_outputs("fit-friction/json", [*ff, "--json", f"{T}/f.json"], f"{T}/f.json")
    s.case("fit-friction/json-exists", [*ff, "--json", f"{T}/f.json"], copy={"f.json": i.csv})
    s.bad_outputs("fit-friction/write-engine", [*ff, "--write-engine", f"{T}/w.toml"], f"{T}/w.toml")
    s.case("fit-friction/write-engine-exists", [*ff, "--write-engine", f"{T}/w.toml"], copy={"w.toml": i.lab})
    s.case("fit-friction/write-engine-is-engine", [*swap(ff, i.lab, f"{T}/l.toml"), "--write-engine", f"{T}/l.toml"],
           copy={"l.toml": i.lab})
    s.case("fit-friction/json=write-engine", [*ff, "--json", f"{T}/w.toml", "--write-engine", f"{T}/w.toml"])
    s.case("fit-friction/json-onto-run", [*swap(ff, i.dyno, f"{T}/d.mf4"), "--json", f"{T}/d.mf4", "--force"],
           copy={"d.mf4": i.dyno})


def fit_motoring_cases(s: Sweep) -> None:
    i = s.i
    fm = [*POSTPROC, "fit-motoring", i.mot]
    s.case("fit-motoring/base", fm, ok0=True)
    s.bad_inputs("fit-motoring/run", fm, i.mot)
    s.case("fit-motoring/run-ftp75", swap(fm, i.mot, i.run))
    s.case("fit-motoring/run-dyno", swap(fm, i.mot, i.dyno_sim))
    s.bad_inputs("fit-motoring/engine", [*fm, "--engine", i.eng], i.eng, wrong_kind=i.sheet)
    s.bad_outputs("fit-motoring/json", [*fm, "--json", f"{T}/m.json"], f"{T}/m.json")
    s.case("fit-motoring/json-exists", [*fm, "--json", f"{T}/m.json"], copy={"m.json": i.csv})
    s.case("fit-motoring/fricttemp-bad", [*fm, "--friction-temperature", "nope"])
    s.bad_inputs("fit-motoring/channels", [*fm, "--channels", i.bench], i.bench, wrong_kind=i.png)


def residual_cases(s: Sweep) -> None:
    i = s.i
    rs = [*POSTPROC, "residual", i.run, "--quiet"]
    s.case("residual/base", rs, ok0=True)
    s.bad_inputs("residual/run", rs, i.run)
    for opt in ("--min-gain", "--max-rms", "--max-final", "--max-absorbed", "--max-move", "--max-drift",
                "--max-window", "--max-lookalike"):
        s.numbers("residual/", rs, opt, SMALL_NUMBERS, ok=("0", "inf"))
    s.bad_outputs("residual/json", [*rs, "--json", f"{T}/r.json"], f"{T}/r.json")
    s.bad_outputs("residual/csv", [*rs, "--csv", f"{T}/r.csv"], f"{T}/r.csv")
    s.case("residual/json=csv", [*rs, "--json", f"{T}/r.x", "--csv", f"{T}/r.x"])
    s.case("residual/json-exists", [*rs, "--json", f"{T}/r.json"], copy={"r.json": i.csv})


def compare_and_batch_cases(s: Sweep) -> None:
    i = s.i
    cp = [*POSTPROC, "compare", i.run, i.mf4, "--out", f"{T}/cmp", "--quiet"]
    s.case("compare/base", cp, ok0=True)
    s.bad_inputs("compare/run-a", cp, i.run)
    s.bad_inputs("compare/run-b", cp, i.mf4)
    s.bad_outputs("compare/out", cp, f"{T}/cmp", isdir_ok=True)
    s.case("compare/one-run", [arg for arg in cp if arg != i.mf4])
    s.case("compare/glob-nomatch", swap(cp, i.mf4, f"{i.folder}/zz*.mcap"))
    s.case("compare/parquet-garbage", swap(cp, i.mf4, f"{T}/f.parquet"), files={"f.parquet": "PAR1xxxxPAR1"})
    s.case("compare/engine-missing", [*cp, "--engine", i.missing])
    s.case("compare/cycle-bad", [*cp, "--cycle", "nope"])
    s.numbers("compare/", cp, "--ua", ("-1", "0", "nan", "abc"), ok=("0",))  # UA 0: a documented override
    bt = [*POSTPROC, "batch", i.run, "--out", f"{T}/b", "--workers", "1", "--quiet"]  # dask: slow, a few
    s.case("batch/nomatch", swap(bt, i.run, f"{i.folder}/zz*.mcap"))
    s.case("batch/out-isfile", swap(bt, f"{T}/b", i.run))
    s.case("batch/out-nodir-parent", swap(bt, f"{T}/b", NODIR), ok0=True)
    for workers in ("0", "-1", "abc"):
        s.case(f"batch/workers={workers}", set_opt(bt, "--workers", workers))
    on_scheduler = without(bt, "--workers")
    s.case("batch/scheduler-bad", [*on_scheduler, "--scheduler", "tcp://no.such.host.invalid:8786"])
    s.case("batch/scheduler-garbage", [*on_scheduler, "--scheduler", "abc"])
    s.case("batch/workers+scheduler", [*bt, "--scheduler", "tcp://127.0.0.1:1"])
    s.case("batch/channels-missing", [*bt, "--channels", i.missing])
    s.case("batch/engine-missing", [*bt, "--engine", i.missing])


def lab_engine_cases(s: Sweep) -> None:
    i, out = s.i, f"{T}/l.toml"
    le = [*LAB_ENGINE, i.engine_json, "--out", out, "--oil-nu40", "46", "--oil-nu100", "8.8"]
    s.case("lab_engine/base", le, ok0=True)
    s.bad_inputs("lab_engine/json", le, i.engine_json)
    s.bad_outputs("lab_engine/out", le, out)
    s.case("lab_engine/out-exists", le, copy={"l.toml": i.lab})
    own = swap(le, i.engine_json, f"{T}/e.json")
    s.case("lab_engine/json-truncated", own, edit={"e.json": (i.engine_json, lambda text: text[:500])})
    s.case("lab_engine/json-array", own, files={"e.json": "[1, 2]"})
    s.case("lab_engine/json-empty-obj", own, files={"e.json": "{}"})
    for opt in ("--oil-nu40", "--oil-nu100", "--lockup-min-oil-degc"):
        s.numbers("lab_engine/", le, opt, SMALL_NUMBERS, ok=("-1", "0") if opt == "--lockup-min-oil-degc" else ())
    s.case("lab_engine/nu40<nu100", set_opt(le, "--oil-nu40", "5"))


GROUPS = (simulate_cases, simulate_bus_cases, record_cases, record_xcp_cases, a2l_cases, calibrate_image_cases,
          recover_cases, export_cases, report_cases, report_sheet_cases, report_engine_cases, channels_cases,
          fit_friction_cases, fit_motoring_cases, residual_cases, compare_and_batch_cases, lab_engine_cases)


def build(inputs: Inputs) -> list[Case]:
    sweep = Sweep(inputs)
    for group in GROUPS:
        group(sweep)
    names = Counter(c.name for c in sweep.cases)
    assert all(n == 1 for n in names.values()), [n for n, k in names.items() if k > 1]
    return sweep.cases


def classify(case: Case, rc: int, out: str, err: str, timed_out: bool) -> tuple[str, str]:
    """What a user sees: one of OUTCOMES, and the line that shows it."""
    lines = [ln for ln in err.splitlines() if ln.strip()]
    lines = [ln for ln in lines if not re.search(r"\d+ %$|^\s*done\s", ln.split("\r")[-1])]  # progress lines
    last = lines[-1][:200] if lines else ""
    if "Traceback" in out + err:
        errors = re.findall(r"^(\w[\w.]*(?:Error|Exception|Interrupt|Exit)\b.*)$", out + err, flags=re.M)
        return "TRACEBACK", (errors[-1] if errors else (out + err).strip().splitlines()[-1])[:200]
    if timed_out:
        return "HANG", "killed at the time limit"
    if case.sigint is not None:
        if rc == 0:
            return "SILENT", "exit 0 after SIGINT"
        if case.leftover and os.path.exists(case.leftover):
            return "LEFTOVER", f"rc={rc}; {case.leftover} left"
        ok = rc == 130 and (not lines or "interrupted" in lines[-1])  # a summary line before it is fine
        return ("OK" if ok else "MULTILINE"), f"rc={rc}: {last}"
    if rc == 0 and case.made and not os.path.exists(case.made):
        return "SILENT", f"rc=0 and no {case.made}"
    if rc == 0:
        return ("OK" if case.ok0 else "SILENT"), f"rc=0: {(last or out.strip()[-120:])[:200]}"
    if len(lines) == 1 or (rc == 2 and lines[0].startswith("usage:") and ": error: " in lines[-1]):
        return "OK", f"rc={rc}: {last}"
    if not lines:
        return "UNCLEAR", f"rc={rc}: no stderr"
    return "MULTILINE", f"rc={rc}: " + " | ".join(lines)[:300]


@dataclass
class Runner:
    """Runs one case in its own folder under ``cases``: this tree, or ``before`` on PYTHONPATH."""

    inputs: Inputs
    cases: Path
    timeout: float
    before: Path | None = None

    def run(self, number: int, case: Case) -> Result:
        folder = self.cases / f"{number:03d}"
        folder.mkdir(mode=0o777)
        os.chmod(folder, 0o777)  # nobody writes there too (mkdir's mode is masked)
        self._lay_out(case, folder)
        argv = [a.replace(T, str(folder)) for a in case.argv]
        filled = replace_fields(case, argv=argv, leftover=case.leftover and case.leftover.replace(T, str(folder)),
                                made=case.made and case.made.replace(T, str(folder)))
        start = time.monotonic()
        rc, out, err, timed_out = self._process(argv, folder, case)
        seconds = time.monotonic() - start
        outcome, detail = classify(filled, rc, out, err, timed_out)
        return Result(case, outcome, re.sub(r"[\t\r\n]+", " | ", detail), rc, seconds, self._shown(argv, folder))

    def _lay_out(self, case: Case, folder: Path) -> None:
        for name, text in case.files.items():
            (folder / name).parent.mkdir(parents=True, exist_ok=True)
            (folder / name).write_text(text)
        for name, source in case.copy.items():
            (folder / name).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy(source, folder / name)
        for name, (source, edit) in case.edit.items():
            (folder / name).write_text(edit(Path(source).read_text(errors="replace")))
        if case.locked:
            os.chmod(folder / case.locked, 0)

    def _process(self, argv: list[str], folder: Path, case: Case) -> tuple[int, str, str, bool]:
        env = dict(os.environ)
        env.pop("COLUMNS", None)
        if self.before is not None:
            env["PYTHONPATH"] = os.pathsep.join([str(self.before), *filter(None, [env.get("PYTHONPATH")])])
        prefix: list[str] = []
        if case.nobody:
            user = pwd.getpwnam("nobody")
            prefix = ["setpriv", f"--reuid={user.pw_uid}", f"--regid={user.pw_gid}", "--clear-groups"]
            env["HOME"] = str(folder)
        # cwd: the case's folder, which -m puts before PYTHONPATH (it holds no package)
        p = subprocess.Popen([*prefix, *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=folder, env=env,
                             start_new_session=True)
        if case.sigint is not None:
            time.sleep(case.sigint)
            try:
                os.killpg(p.pid, signal.SIGINT)  # the whole group, as a terminal's Ctrl-C does
            except ProcessLookupError:
                pass  # ended already: classify says so (exit 0 after SIGINT)
        try:
            out, err = p.communicate(timeout=self.timeout)
            timed_out = False
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            out, err = p.communicate()
            timed_out = True
        return p.returncode, out.decode(errors="replace"), err.decode(errors="replace"), timed_out

    def _shown(self, argv: list[str], folder: Path) -> str:
        """The command as a user types it, with {T} for the case's folder and {IN} for the made inputs."""
        text = " ".join(argv).replace(" ".join(DAQ), "daq").replace(" ".join(POSTPROC), "postproc")
        text = text.replace(sys.executable, "python")
        return text.replace(str(folder), T).replace(str(self.inputs.folder), "{IN}").replace(str(ROOT), "{REPO}")


def tree_of(ref: str, into: Path) -> Path:
    """Commit ``ref``'s files out of git, byte-compiled as an installed tree is (where PYTHONDONTWRITEBYTECODE is set
    an uncompiled one compiles ~150 modules in every process: a slower start shifts when a Ctrl-C case lands)."""
    archive = subprocess.run(["git", "-C", str(ROOT), "archive", ref], capture_output=True)
    if archive.returncode != 0:
        raise InputsError(f"git archive {ref}: {archive.stderr.decode(errors='replace').strip()}")
    into.mkdir()
    subprocess.run(["tar", "-x", "-C", str(into)], input=archive.stdout, check=True)
    packages = [str(into / p) for p in ("coldphase", "daq", "postproc") if (into / p).is_dir()]
    subprocess.run([sys.executable, "-m", "compileall", "-q", *packages], check=True, capture_output=True)
    return into


def can_be_nobody() -> bool:
    """Permission faults need another user than root (who reads and writes everything)."""
    try:
        pwd.getpwnam("nobody")
    except KeyError:
        return False
    return os.geteuid() == 0 and shutil.which("setpriv") is not None


def chosen(cases: list[Case], inputs: Inputs, only: str) -> tuple[list[Case], dict[str, int]]:
    """The cases to run, and how many of the others matching ``only`` are skipped, by reason."""
    matching = [c for c in cases if only in c.name]
    skipped: Counter[str] = Counter()
    run = []
    for case in matching:
        if not inputs.have_shared and inputs.needs_shared(case):
            skipped[f"the shared inputs are not in {inputs.shared} (set ${ENV})"] += 1
        elif case.nobody and not can_be_nobody():
            skipped["they run as nobody: that needs root and setpriv"] += 1
        else:
            run.append(case)
    return run, dict(skipped)


def write_tsv(path: Path, results: list[Result]) -> None:
    with open(path, "w") as f:
        f.write("id\tcase\toutcome\trc\tseconds\tdetail\tcommand\n")
        for n, r in enumerate(results):
            f.write(f"{n:03d}\t{r.case.name}\t{r.outcome}\t{r.rc}\t{r.seconds:.1f}\t{r.detail}\t{r.command}\n")


def summary(results: list[Result], skipped: dict[str, int]) -> str:
    """The cases that are not OK, one a line, then the cases per outcome."""
    lines = [f"{r.outcome:<10} {r.case.name}  {r.detail}" for r in results if r.outcome != "OK"]
    lines += [f"skipped {n} cases: {why}" for why, n in skipped.items()]
    counts = Counter(r.outcome for r in results)
    lines += ["", "| outcome | cases |", "| --- | --- |"]
    lines += [f"| {o} | {counts[o]} |" for o in OUTCOMES if counts[o] or o in OUTCOMES[:5]]
    lines += [f"| skipped | {sum(skipped.values())} |", f"| total | {len(results) + sum(skipped.values())} |"]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--only", default="", metavar="SUBSTR", help="the cases whose name holds SUBSTR")
    parser.add_argument("--jobs", type=int, default=2, help="cases run at once (2)")
    parser.add_argument("--tsv", type=Path, help="write the table of every case there")
    parser.add_argument("--before", metavar="REF", help="run REF's tree (git archive, PYTHONPATH) instead")
    parser.add_argument("--timeout", type=float, default=60.0, help="seconds before a case counts as a hang (60)")
    args = parser.parse_args(argv)
    # a shell's `cmd &` starts this with SIGINT ignored, which every child would inherit: the Ctrl-C cases
    # need the default (a handled signal is reset to it in a child)
    signal.signal(signal.SIGINT, signal.default_int_handler)
    shared = Path(os.environ.get(ENV) or ROOT.parent / "shared")
    with tempfile.TemporaryDirectory(prefix="sweep_cli-") as tmp:
        os.chmod(tmp, 0o755)  # nobody's cases read the inputs and the tree in here
        inputs = Inputs(Path(tmp) / "in", shared)
        inputs.folder.mkdir(mode=0o755)
        try:
            cases, skipped = chosen(build(inputs), inputs, args.only)
            before = tree_of(args.before, Path(tmp) / "before") if args.before else None
            inputs.prepare(cases)
        except InputsError as error:
            print(f"sweep_cli: error: {error}", file=sys.stderr)
            return 1
        runner = Runner(inputs, Path(tmp) / "cases", args.timeout, before)
        runner.cases.mkdir(mode=0o755)
        what = f"{args.before}'s tree" if args.before else "this tree"
        print(f"{len(cases)} cases of {what}, {args.jobs} at a time", file=sys.stderr)
        with ThreadPoolExecutor(args.jobs) as pool:
            results = list(pool.map(lambda nc: runner.run(*nc), enumerate(cases)))
    if args.tsv:
        write_tsv(args.tsv, results)
    print(summary(results, skipped))
    return 0


if __name__ == "__main__":
    sys.exit(main())
