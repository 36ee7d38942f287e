"""``daq simulate``: drive the simulated vehicle, onto a CAN bus (real time or faster) or into a file."""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import time
from pathlib import Path

from coldphase import testsheet
from coldphase.errors import BadInputError, DeviceError, EXIT_USAGE, UserError, os_reason
from coldphase.output_options import refuse_existing
from coldphase.progress_line import ProgressLine
from coldphase.stop_signals import SignalStop
from daq.live import options as live_options
from daq.sim.cycles import TRACES
from daq.sim.vehicle.effects import EFFECTS
from daq.sim.vehicle.engine import PHYSICS
from daq.sim.simulator import DYNO_CYCLE, MOTORING_CYCLE, SimConfig, simulate


LIVE_LAYOUT = "coldphase-live.layout.json"
MAX_SOAK_S = 7 * 86400.0  # a week: an engine is at ambient after hours, a longer soak is no colder


def add_subparser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "simulate", help="run the simulated test vehicle",
        description="Drive the simulated car through a test. With --out, write the run file directly "
                    "(no bus); otherwise publish its frames on a python-can bus and serve its ECU over XCP.")
    p.add_argument("--cycle", default="ftp75", choices=("ftp75", *TRACES, DYNO_CYCLE, MOTORING_CYCLE),
                   help="ftp75 (phase 1 cold, 2, soak, phase 3 hot), a single trace, the dyno warm-up "
                        "at 2000 rpm / 60 Nm, or a motoring test (fuel cut, oil and coolant held at 40 then "
                        "90 degC, 1000-3000 rpm steps) (default: ftp75)")
    p.add_argument("--cycle-file", type=Path, metavar="CSV",
                   help="drive a cycle of your own: time_s, speed_kmh (or speed_mps, speed_mph) and optionally "
                        "phase columns (docs/cycles.md); overrides --cycle")
    p.add_argument("--hot-repeat", action="store_true",
                   help="after the cold test, the soak (--soak) and the cycle again from a hot start, so the "
                        "cold penalty has its hot reference in the same file (FTP-75 has it always: phase 3)")
    p.add_argument("--ambient", type=float, default=25.0, metavar="DEGC", help="ambient and soak temperature")
    p.add_argument("--soak", type=float, default=600.0, metavar="S",
                   help="engine-off soak before phase 3 or the hot repeat")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--effects", default="", metavar="A,B",
                   help=f"optional effects the paper's model lacks: {', '.join(sorted(EFFECTS))}")
    p.add_argument("--physics", default="", metavar="A,B",
                   help=f"richer engine physics than the paper assumes: {', '.join(PHYSICS)}")
    p.add_argument("--viscosity-exponent", type=float, default=0.25, metavar="I", help="the paper's i")
    p.add_argument("--head-thermocouple", action="store_true",
                   help="the lab keeps a thermocouple on the cylinder head (TC_Ch2) for the drive too, as it "
                        "does on the dyno (postproc report --wall-temperature head)")
    p.add_argument("--out", type=Path, help="write the run to this .mcap/.mf4 (plus .test.toml, .truth.json)")
    p.add_argument("--interface", help="python-can interface (virtual, udp_multicast, socketcan, ...)")
    p.add_argument("--channel", help="python-can channel (vcan0, a multicast group, ...)")
    p.add_argument("--bitrate", type=int, default=500_000)
    p.add_argument("--speedup", type=float, default=1.0, help="run N times faster than real time")
    p.add_argument("--xcp", choices=("udp", "tcp", "can"), action="append", default=[],
                   help="serve the ECU as an XCP slave (repeatable)")
    p.add_argument("--xcp-host", default="127.0.0.1")
    p.add_argument("--xcp-port", type=int, default=5555)
    p.add_argument("--xcp-locked", type=_locked, default=0, metavar="RESOURCES",
                   help="lock these resources (daq, calpag) behind seed & key at each CONNECT, as a production ECU "
                        "does; its key: --xcp-seed-key daq.sim.ecu.xcp_slave.seed_key:key")
    p.add_argument("--start-delay", type=float, default=0.0, metavar="S",
                   help="with --interface: wait up to S seconds before driving, so a recorder can connect "
                        "first; with --xcp, drive as soon as a recorder has started DAQ")
    p.add_argument("--truth", type=Path, help="where to write the truth JSON when publishing on a bus")
    p.add_argument("--test-sheet", type=Path, metavar="NAME.test.toml",
                   help="when publishing on a bus: write the test sheet with the lab's bag results of this drive")
    p.add_argument("--calibration", action="append", default=[], metavar="PARAMS|NAME=VALUE",
                   help="the ECU's working page starts with these parameters (repeatable): a .toml, .dcm or .cdfx "
                        "file, as daq calibrate --save writes, or one CHARACTERISTIC of dbc/ecu.a2l by name "
                        "(CatHeatRetard=12); with --xcp, daq calibrate may change them before the drive starts")
    p.add_argument("--force", action="store_true",
                   help="overwrite --out (and its .test.toml, .truth.json), --truth or --test-sheet if it exists")
    p.add_argument("--quiet", action="store_true", help="no progress and no summary lines")
    live_options.add_arguments(p, f"{LIVE_LAYOUT} in the temporary folder, printed")
    p.set_defaults(func=run)


def _config(args: argparse.Namespace) -> SimConfig:
    effects = tuple(e.strip() for e in args.effects.split(",") if e.strip())
    unknown = [e for e in effects if e not in EFFECTS]
    if unknown:
        raise BadInputError(f"unknown effect {unknown[0]!r}; known: {', '.join(sorted(EFFECTS))}")
    physics = tuple(e.strip() for e in args.physics.split(",") if e.strip())
    unknown = [e for e in physics if e not in PHYSICS]
    if unknown:
        raise BadInputError(f"unknown physics {unknown[0]!r}; known: {', '.join(PHYSICS)}")
    if not 0.0 < args.viscosity_exponent < 1.0:
        raise BadInputError("--viscosity-exponent must be between 0 and 1 (the paper: 0.19-0.30)")
    # ``not x > 0`` and isfinite: a NaN passes every comparison's negation (an infinite --start-delay waited forever)
    if not (args.speedup > 0 and math.isfinite(args.speedup)):
        raise BadInputError("--speedup must be a positive number")
    if not (args.start_delay >= 0 and math.isfinite(args.start_delay)):
        raise BadInputError("--start-delay must be a number of seconds, not negative")
    if not -40.0 <= args.ambient <= 50.0:
        raise BadInputError("--ambient must be between -40 and 50 degC")
    if not 0 <= args.soak <= MAX_SOAK_S:
        raise BadInputError(f"--soak must be between 0 and {MAX_SOAK_S:g} s")
    if args.seed < 0:  # numpy's generator takes none below 0
        raise BadInputError("--seed must not be negative")
    cycle, cycle_file = args.cycle, None
    if args.cycle_file is not None:
        from coldphase.cycles import from_csv
        cycle, cycle_file = from_csv(args.cycle_file).name, str(args.cycle_file.resolve())
    return SimConfig(cycle=cycle, cycle_file=cycle_file, hot_repeat=args.hot_repeat, ambient_degc=args.ambient,
                     soak_s=args.soak, seed=args.seed, effects=effects, viscosity_exponent=args.viscosity_exponent,
                     physics=physics, head_thermocouple=args.head_thermocouple)



def _check_mode(args: argparse.Namespace) -> None:
    """--out writes a file, --interface publishes: an option of the other mode was once ignored unsaid
    (--out with --interface published in real time and wrote nothing)."""
    if args.out is None and args.interface is None:
        raise BadInputError("give --out FILE to write a run file, or --interface (and --channel) to publish")
    if args.out is not None:
        bus_only = [name for name, given in (("--interface", args.interface), ("--xcp", args.xcp),
                                             ("--truth", args.truth), ("--test-sheet", args.test_sheet),
                                             ("--xcp-locked", args.xcp_locked)) if given]
        if bus_only:
            raise UserError(f"{bus_only[0]} publishes on a bus: not with --out, which writes the run file "
                            "(and its .test.toml, .truth.json)", EXIT_USAGE)
    if args.xcp_locked and not args.xcp:
        raise UserError("--xcp-locked locks the XCP slave's resources: give --xcp too", EXIT_USAGE)
    if not 0 < args.xcp_port < 65536:
        raise BadInputError(f"--xcp-port {args.xcp_port} out of range (1-65535)")
    if args.bitrate <= 0:
        raise BadInputError("--bitrate must be a positive number of bit/s")
    outputs = ([args.out, testsheet.sidecar_path(args.out), testsheet.truth_path(args.out)] if args.out is not None
               else [args.truth, args.test_sheet])
    refuse_existing(outputs, args.force)  # the sidecars too: a test sheet holds the lab's bags


def run(args: argparse.Namespace) -> int:
    from daq.sim.ecu.cal_file import pages_from

    config = _config(args)
    _check_mode(args)
    pages = pages_from(args.calibration)
    say = (lambda *a: None) if args.quiet else (lambda *a: print(*a, file=sys.stderr))
    if args.interface is not None:
        _publish(config, pages, args, say)
        return 0
    if args.live is not None:
        raise UserError("--live needs --interface: it shows what goes out on the bus", EXIT_USAGE)
    sim_run = _simulate(config, pages, say)
    from daq.sim.output import write_run
    for path in write_run(sim_run, args.out, command=" ".join(sys.argv)):
        say(f"wrote {path}")
    return 0


def _simulate(config: SimConfig, pages, say):
    """The drive with the calibration the ECU holds now (its page the strategy runs on)."""
    from dataclasses import replace

    from daq.sim.ecu.calibration import engine_overrides

    sim_run = simulate(replace(config, calibration=engine_overrides(pages.values())))
    tr = sim_run.truth
    if "increase_pct" in tr:
        say(f"simulated {config.cycle} at {config.ambient_degc:g} degC: cold test +{tr['increase_pct']:.1f} % fuel "
            "against its hot repeat")
    return sim_run


def _publish(config: SimConfig, pages, args: argparse.Namespace, say) -> None:
    """Serve XCP first, so daq calibrate can change the working page while the car waits for the
    recorder; the drive is computed once it starts, with the parameters then in force."""
    import can

    from daq.live import attach as live
    from daq.sim.ecu.memory import EcuMemory
    from daq.sim.ecu.publisher import Publisher
    from daq.sim.ecu.signals import broadcast_frames, ecu_samples

    server = _live(args, say)  # before the bus: a port in use leaves nothing open
    try:
        bus = can.Bus(interface=args.interface, channel=args.channel, bitrate=args.bitrate,
                      receive_own_messages=False)
    except (can.CanError, OSError, ValueError, ImportError) as error:
        raise DeviceError(f"cannot open {args.interface} channel {args.channel}: {error}") from None
    memory = EcuMemory()
    slaves = []
    with SignalStop([signal.SIGTERM]) as stopping, live.closing(server):
        stop = stopping.event
        try:
            if args.xcp:
                from daq.sim.ecu.xcp_attach import simulated_slave, start_slaves
                slaves = start_slaves(simulated_slave(memory, pages, args.xcp_locked), args.xcp, host=args.xcp_host,
                                      port=args.xcp_port, bus=bus)
            if args.start_delay > 0 and _stopped_before_daq(slaves, args.start_delay, stop):
                return
            sim_run = _simulate(config, pages, say)
            _write_sidecars(sim_run, args)
            frames, ecu = broadcast_frames(sim_run), ecu_samples(sim_run)
            publisher = Publisher(frames, ecu, bus, args.speedup, memory, slaves)
            line = ProgressLine()
            progress = None if args.quiet else _progress_printer(line)
            try:
                with live.replay(server, frames, ecu, publisher.t0_ns, args.speedup):
                    stats = publisher.run(stop=stop, progress=progress)
            except KeyboardInterrupt:
                stats = publisher.stats
            line.close()
            say(f"sent {stats.frames_sent} frames in {stats.wall_s:.1f} s "
                f"({stats.send_errors} send errors, worst lateness {stats.late_max_ms:.1f} ms)")
        finally:
            for slave in slaves:
                slave.close()
            bus.shutdown()


def _live(args: argparse.Namespace, say):
    """The live view's server (or None without --live), listening before the drive starts."""
    import tempfile

    from coldphase.codec import load_dbc
    from coldphase.shipped import VEHICLE_DBC
    from daq.export.blocks import Source
    from daq.live import attach as live
    from daq.sim.ecu.signals import raster_variables

    rasters = [Source("ecu", raster, [v.name for v in variables], [v.unit for v in variables])
               for raster, variables in raster_variables().items()]
    return live.start(args, load_dbc(VEHICLE_DBC), Path(tempfile.gettempdir()) / LIVE_LAYOUT,
                      "coldphase daq simulate", say, rasters)


def _write_sidecars(sim_run, args: argparse.Namespace) -> None:
    from daq.sim.ecu.signals import test_metadata
    from daq.sim.output import write_truth

    try:
        if args.truth is not None:
            write_truth(sim_run, args.truth)
        if args.test_sheet is not None:
            args.test_sheet.write_text(testsheet.dumps(test_metadata(sim_run)))
    except OSError as error:
        raise BadInputError(f"cannot write the truth or test sheet: {os_reason(error)}") from None


def _stopped_before_daq(slaves: list, delay_s: float, stop: threading.Event) -> bool:
    """Wait ``delay_s``, or less once a master runs DAQ (a recorder slow to start on a loaded machine
    then misses nothing, a quick one waits for nothing); True if stopped meanwhile."""
    deadline = time.monotonic() + delay_s
    while not any(slave.daq_running for slave in slaves):
        remaining = deadline - time.monotonic()
        if remaining <= 0:
            return False
        if stop.wait(min(remaining, 0.05)):
            return True
    return False


def _progress_printer(line: ProgressLine):
    def show(fraction: float, stats) -> None:
        line.show(f"  publishing {100 * fraction:5.1f} %  {stats.frames_sent:9d} frames")
    return show


def _locked(text: str) -> int:
    """``--xcp-locked daq,calpag`` -> the protection status bits (argparse's type: a bad name is a usage error)."""
    from daq.sim.ecu.xcp_slave.seed_key import locked_mask

    try:
        return locked_mask(text)
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None
