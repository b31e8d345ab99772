"""``fggrl run``: one episode of an experiment through the event-driven supervisor, every event logged."""

from __future__ import annotations

import contextlib
import sys
import time
from pathlib import Path

from fggrl import arguments as A
from fggrl.backends import BACKENDS
from fggrl.errors import VERDICT, FggrlError, UsageError, Verdict
from fggrl.commands import DEFAULT_SEED
from fggrl.signals import describe, stop_on_signals
from fggrl.view import LIVE_ADDRESS


class RunStopped(Verdict):
    """The run was interrupted (exit 128 + the signal) or stopped by a fault (VERDICT); its log holds everything
    up to there."""

    def __init__(self, message: str, exit_code: int = VERDICT):
        super().__init__(message)
        self.exit_code = exit_code


def add_parsers(sub) -> None:
    p = sub.add_parser("run", help="run one episode of an experiment (default: paper Table 1) and log every event")
    p.add_argument("--experiment", help="experiment spec (default: specs/experiments/paper-table1.toml)")
    p.add_argument("--robot", help="robot spec (default: the one the experiment names)")
    p.add_argument("--learning", help="learning spec (default: the one the experiment names)")
    p.add_argument("--machines", metavar="DIR", help="folder with leg.toml and supervisor.toml (default: machines/)")
    p.add_argument("--seed", type=A.seed, default=DEFAULT_SEED, help=f"random seed (default: {DEFAULT_SEED})")
    p.add_argument("--steps", type=A.steps,
                   help=f"stop after this many steps (default: the experiment's; at most {A.MAX_STEPS:,})")
    p.add_argument("--out", help="log file (default: a new timestamped file under logs/)")
    p.add_argument("--no-plot", action="store_true", help="do not write the Fig. 4-style PNG beside the log")
    p.add_argument("--progress", action="store_true", help="show progress on stderr even when it is not a terminal")
    p.add_argument("--backend", choices=BACKENDS, default="sim",
                   help="the robot: the model's geometry, a serial robot, or MuJoCo physics (default: sim)")
    p.add_argument("--port", type=A.serial_port,
                   help="serial backend: the port (/dev/ttyUSB0, socket://host:port, ...)")
    p.add_argument("--dry-run", action="store_true", help="serial backend: print the commands, touch no port")
    p.add_argument("--hardware", help="hardware spec: the serial and mujoco robots, and the 3D scene's kinematics "
                                      "(default: specs/ea308-hardware.toml)")
    p.add_argument("--live", nargs="?", type=A.address, const=LIVE_ADDRESS, metavar="HOST:PORT",
                   help="serve the log's topics to Foxglove over WebSocket while the run goes on "
                        f"(default {LIVE_ADDRESS}; see docs/viewing.md)")
    p.set_defaults(func=run)


def _default_out(name: str, seed: int) -> Path:
    from fggrl.specs.paths import LOGS_DIR

    LOGS_DIR.mkdir(parents=True, exist_ok=True)
    stem = f"run-{time.strftime('%Y%m%d-%H%M%S')}-{name}-seed{seed}"
    path, k = LOGS_DIR / f"{stem}.mcap", 1
    while path.exists():
        k += 1
        path = LOGS_DIR / f"{stem}-{k}.mcap"
    return path


def _backend(args, setup, recorder):
    if args.backend == "sim":
        from fggrl.backends.sim import SimBackend

        return SimBackend(setup.tables, events=recorder)
    if args.backend == "mujoco":
        from fggrl.errors import require

        require("mujoco", "physics", "--backend mujoco")
        from fggrl.backends.mujoco import MujocoBackend
        from fggrl.hardware.spec import load_physics

        return MujocoBackend(setup.robot, *load_physics(args.hardware), events=recorder, seed=args.seed)
    try:
        from fggrl.backends.serial import SerialBackend
    except ImportError:
        raise FggrlError("serial backend not available (fggrl.backends.serial is missing)") from None
    from fggrl.hardware import load_hardware

    if not args.port and not args.dry_run:
        raise UsageError("the serial backend needs --port (or --dry-run)")
    return SerialBackend(setup.robot, load_hardware(args.hardware), args.port, events=recorder,
                         dry_run=args.dry_run)


def _scene(args, setup, backend):
    """The 3D scene of the log (fggrl.view): every phase drawn for a robot in real time, every iteration else."""
    from fggrl.hardware import load_hardware
    from fggrl.view import scene_builder

    return scene_builder(setup, load_hardware(args.hardware), simulated=not backend.realtime,
                         every_phase=backend.realtime)


def _command(args, setup, steps: int) -> str:
    p = setup.paths
    extra = f" --machines {args.machines}" if args.machines else ""
    return (f"fggrl run --experiment {p['experiment']} --robot {p['robot']} --learning {p['learning']}{extra} "
            f"--seed {args.seed} --steps {steps} --backend {args.backend}")


class _WholeRecords:
    """The log writer, with stop signals held while a record is written (a signal never cuts one in two)."""

    def __init__(self, writer, stops):
        self.writer, self.stops = writer, stops

    def write(self, topic: str, message: dict, log_time_ns: int) -> None:
        self.stops.whole(self.writer.write, topic, message, log_time_ns)


def run(args) -> int:
    """One episode; Ctrl-C, SIGTERM and SIGHUP all stop it safely (fggrl.signals)."""
    with stop_on_signals() as stops:
        try:
            return _run(args, stops)
        except KeyboardInterrupt as exc:  # before the log was opened or after it was closed
            what, code = describe(exc)
            raise RunStopped(f"stopped by {what}", code) from None


def _run(args, stops) -> int:
    from fggrl.episode import Setup
    from fggrl.progress import Bar
    from fggrl.runtime.recorder import Recorder, open_log, run_event
    from fggrl.runtime.runner import run_episode
    from fggrl.runtime.summary import format_summary, summarize
    from fggrl.runtime.models import load_machines
    from fggrl.specs.paths import machine_files

    if args.dry_run and args.backend != "serial":
        raise UsageError("--dry-run prints the serial command stream: it needs --backend serial")
    if args.port is not None and args.backend != "serial":
        raise UsageError(f"--port {args.port}: the port of the serial robot, given with --backend {args.backend}, "
                         "which has none (add --backend serial)")
    setup = Setup.load(args.experiment, args.robot, args.learning)
    machines = load_machines(*machine_files(args.machines)) if args.machines else load_machines()
    steps = args.steps or setup.experiment.total_steps
    if args.out:
        from fggrl.specs.paths import output_file

        out = output_file(args.out, "--out")  # its folder made and checked before the run
    else:
        out = _default_out(setup.experiment.name, args.seed)
    t0 = time.perf_counter()
    command = _command(args, setup, steps)
    recorder = Recorder()
    backend = _backend(args, setup, recorder)
    simulated = backend.simulated_ns() is not None  # the physics robot: log on its simulated clock
    recorder.clock = "wall" if backend.realtime else "simulated" if simulated else "logical"
    recorder.simulated = backend.simulated_ns
    recorder.view = _scene(args, setup, backend)
    from fggrl.view.live import open_live

    live = open_live(args.live)  # before the log: a port in use stops the run before it starts
    with contextlib.ExitStack() as running:
        if live is not None:
            running.callback(live.close)
        stops.hold()  # a stop signal waits until the log is open and the clean-up below is in place
        try:
            writer = running.enter_context(open_log(out, setup, machines, seed=args.seed, command=command,
                                                    backend=args.backend, clock=recorder.clock))
        except BaseException:
            stops.release()
            raise
        whole = _WholeRecords(writer, stops)
        recorder.writer = whole if live is None else live.mirror(whole)
        bar = Bar(steps, "steps", desc="run")  # on a terminal, or with --progress (fggrl.progress)
        try:
            stops.release()  # the signal that came meanwhile, if one did, is handled here
            run_event(recorder, "start", f"{command} (wall clock {time.strftime('%Y-%m-%dT%H:%M:%S%z')})")
            records = run_episode(setup, args.seed, backend=backend, recorder=recorder, steps=steps,
                                  machines=machines,
                                  progress=(lambda step, n: bar.reach(step)) if bar.drawn else None)
            stops.hold()  # a stop signal from here on waits until the log is whole
        except KeyboardInterrupt as exc:  # Ctrl-C, SIGTERM, SIGHUP: the supervisor has halted the robot
            what, code = describe(exc)
            run_event(recorder, "interrupted", f"{what} at step {recorder.step}")
            if recorder.step <= 1 and not backend.realtime:  # no step done: the log would hold nothing to check
                running.callback(out.unlink, missing_ok=True)  # as the run ends (running it again reproduces it)
                raise RunStopped(f"stopped by {what} before the first step was done; no log kept", code) from None
            raise RunStopped(f"interrupted by {what} at step {recorder.step}; the log {out} holds the run so far",
                             code) from None
        except Exception as exc:
            problem = " ".join(str(exc).split()) or type(exc).__name__
            run_event(recorder, "fault", f"step {recorder.step}: {type(exc).__name__}: {problem}")
            raise RunStopped(f"stopped at step {recorder.step}: {problem}; the log {out} holds the run so far") \
                from None
        finally:
            backend.close()
            bar.close()
        wall = time.perf_counter() - t0
        run_event(recorder, "end", f"{len(records)} steps in {wall:.3f} s wall")
        events = recorder.count
    print(f"{setup.experiment.name}, seed {args.seed}: {len(records)} steps on the {args.backend} "
          f"{setup.robot.name} in {wall:.2f} s, {events:,} events")
    print(format_summary(summarize(records, setup)))
    print(f"log: {out} ({out.stat().st_size:,} bytes)")
    if not args.no_plot:
        from fggrl.plots import fig4

        png = fig4(records, setup.experiment.epochs, out.with_suffix(".png"),
                   title=f"{setup.experiment.name}, seed {args.seed}",
                   min_margin_cm=setup.robot.min_margin_cm,
                   five_reward="Eq. 5" if setup.learning.readings.five_legged_reward == "eq5" else "Eq. 5 blended")
        print(f"figure: {png}")
    stops.release()  # raises the stop signal that arrived after the episode, if one did
    return 0
