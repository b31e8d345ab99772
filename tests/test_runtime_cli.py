"""``fggrl run`` end to end: the log file, determinism, reproduction from the log alone, errors in one line."""

import re

import pytest
from mcap.reader import make_reader

from fggrl.backends.base import BackendFault
from fggrl.backends.sim import SimBackend
from fggrl.cli import main
from fggrl.episode import setup_from_texts
from fggrl.log import read_log
from fggrl.log import topics as T
from fggrl.commands import DEFAULT_SEED
from fggrl.runtime.recorder import MemoryWriter, Recorder, machines_from_metadata
from fggrl.runtime.runner import run_episode
from fggrl.specs.paths import MACHINES_DIR, SPECS_DIR


def _run(tmp_path, name, *extra):
    out = tmp_path / f"{name}.mcap"
    code = main(["run", "--out", str(out), "--no-plot", *extra])
    return code, out


def step_stream(path) -> list[tuple[int, bytes]]:
    """The raw /fggrl/step messages of a log: (log time, bytes)."""
    with open(path, "rb") as f:
        return [(m.log_time, m.data) for _, _, m in make_reader(f).iter_messages(topics=[T.STEP])]


@pytest.fixture(scope="module")
def seeded_logs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("logs")
    return [_run(tmp, name, "--seed", "7") for name in ("a", "b")] + [_run(tmp, "c", "--seed", "8")]


def test_same_seed_gives_byte_identical_step_streams(seeded_logs):
    (ca, a), (cb, b), (cc, c) = seeded_logs
    assert ca == cb == cc == 0
    sa, sb, sc = step_stream(a), step_stream(b), step_stream(c)
    assert len(sa) == 500 and sa == sb and sa != sc


def test_the_log_alone_reproduces_the_run(seeded_logs):
    log = read_log(seeded_logs[0][1])
    assert log.complete
    md = log.metadata
    assert md["seed"] == "7" and md["backend"] == "sim" and md["fggrl_version"]
    assert {"robot.toml", "learning.toml", "experiment.toml", "machine.leg.toml", "machine.supervisor.toml"} <= set(
        log.attachments)
    assert log.attachments["machine.supervisor.toml"].data.decode() == (MACHINES_DIR / "supervisor.toml").read_text()
    setup = setup_from_texts(md["spec.robot"], md["spec.learning"], md["spec.experiment"])
    w = MemoryWriter()
    run_episode(setup, int(md["seed"]), recorder=Recorder(w), machines=machines_from_metadata(md))
    assert [m for t, _, m in w.messages if t == T.STEP] == list(log.of(T.STEP))
    runs = list(log.of(T.RUN))
    assert [r["event"] for r in runs] == ["start", "end"] and md["command"] in runs[0]["detail"]


def test_an_independent_audit_passes(seeded_logs, capsys):
    assert main(["check", str(seeded_logs[0][1])]) == 0
    assert "all rules hold" in capsys.readouterr().out


def test_run_prints_the_epoch_summary_and_writes_the_figure(tmp_path, capsys):
    out = tmp_path / "short.mcap"
    spec = SPECS_DIR / "experiments" / "other-speeds-left-rear.toml"
    assert main(["run", "--experiment", str(spec), "--steps", "60", "--seed", "2", "--out", str(out)]) == 0
    text = capsys.readouterr().out
    assert "other-speeds-left-rear, seed 2: 60 steps" in text and "\nA  " in text and "\nB  " not in text
    assert out.with_suffix(".png").stat().st_size > 10_000


def test_default_out_is_a_new_file_under_logs(tmp_path, monkeypatch, capsys):
    monkeypatch.setattr("fggrl.specs.paths.LOGS_DIR", tmp_path / "logs")
    assert main(["run", "--steps", "5", "--no-plot"]) == 0 and main(["run", "--steps", "5", "--no-plot"]) == 0
    logs = sorted((tmp_path / "logs").glob(f"run-*-paper-table1-seed{DEFAULT_SEED}*.mcap"))
    assert len(logs) == 2 and step_stream(logs[0]) == step_stream(logs[1])


def _one_line(capsys) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


def _broken_machines(tmp_path, old, new):
    folder = tmp_path / "machines"
    folder.mkdir()
    (folder / "leg.toml").write_text((MACHINES_DIR / "leg.toml").read_text())
    text = (MACHINES_DIR / "supervisor.toml").read_text()
    assert old in text
    (folder / "supervisor.toml").write_text(text.replace(old, new))
    return folder


@pytest.mark.parametrize("old, new, problem", [
    ('conditions = ["attempts_left"]', 'conditions = ["attempts_remain"]', "unknown guard 'attempts_remain'"),
    ('name = "ready"\n', 'name = "ready"\nnotes = "x"\n', "states[1].notes: unknown key"),
    ('name = "stopped"\n', 'name = "stopped"\n\n[[states]]\nname = "limbo"\n', "state 'limbo' is unreachable"),
])
def test_machine_errors_stop_the_run_in_one_line(tmp_path, capsys, old, new, problem):
    folder = _broken_machines(tmp_path, old, new)
    code, out = _run(tmp_path, "x", "--machines", str(folder))
    err = _one_line(capsys)
    assert code == 2 and problem in err and "supervisor.toml" in err and not out.exists()


def test_negative_probability_in_the_learning_spec(tmp_path, capsys):
    bad = tmp_path / "learning.toml"
    bad.write_text((SPECS_DIR / "learning.toml").read_text().replace("[0.2, 0.3, 0.4,", "[0.2, -0.3, 0.4,"))
    code, out = _run(tmp_path, "x", "--learning", str(bad))
    err = _one_line(capsys)
    assert code == 2 and "fsg.lift_probability[1]" in err and str(bad) in err and not out.exists()


def _stop_at(monkeypatch, step, exc):
    real = SimBackend.execute

    def execute(self, iteration):
        if iteration.step == step:
            raise exc
        return real(self, iteration)

    monkeypatch.setattr(SimBackend, "execute", execute)


@pytest.mark.parametrize("exc, code, event", [(KeyboardInterrupt(), 130, "interrupted"),
                                              (BackendFault("the robot went away"), 1, "fault")])
def test_interrupt_or_fault_leaves_a_complete_log(tmp_path, capsys, monkeypatch, exc, code, event):
    _stop_at(monkeypatch, 42, exc)
    got, out = _run(tmp_path, "stopped")
    err = _one_line(capsys)
    assert got == code and "step 42" in err and str(out) in err
    log = read_log(out)
    assert log.complete and log.messages[-1][0] == T.RUN and log.messages[-1][2]["event"] == event
    assert [m["step"] for m in log.of(T.STEP)] == list(range(1, 42))
    assert list(log.of(T.SUPERVISOR))[-1]["dest"] == "stopped"


def test_serial_backend_needs_a_port(tmp_path, capsys):
    code, _ = _run(tmp_path, "serial", "--backend", "serial")
    assert code == 2 and "--port" in _one_line(capsys)


def test_progress_on_request(tmp_path, capsys):
    code, _ = _run(tmp_path, "progress", "--steps", "30", "--progress")
    err = capsys.readouterr().err
    assert code == 0 and re.search(r"\rrun: 100%.* 30/30 \[\d\d:\d\d<00:00, +[\d.]+steps/s\]\n$", err), err


def test_a_robot_that_never_stands_up_is_a_fault_not_a_success(tmp_path, capsys, robot, fast_hardware_file):
    from fggrl.hardware import load_hardware
    from fggrl.hardware.virtual import Faults, VirtualRobotServer, VirtualSSC32

    hardware = fast_hardware_file()
    board = VirtualSSC32(robot, load_hardware(hardware), faults=Faults(switches="closed"))
    with VirtualRobotServer(board, tcp_port=0) as server:
        code, out = _run(tmp_path, "never-up", "--backend", "serial", "--port", server.url, "--hardware", hardware,
                         "--steps", "10")
    text = capsys.readouterr()
    assert code == 1 and "success" not in text.out
    err = text.err.strip()
    assert "\n" not in err and "the body did not rise after standing up at [1 1 1 1 1 1]" in err and str(out) in err
    log = read_log(out)
    assert log.complete and list(log.of(T.STEP)) == []
    assert [m["event"] for m in log.of(T.RUN)] == ["start", "fault"]


def test_dry_run_needs_the_serial_backend(tmp_path, capsys):
    code, out = _run(tmp_path, "dry", "--dry-run")
    assert code == 2 and "--dry-run" in _one_line(capsys) and not out.exists()


def test_an_epoch_the_run_stopped_inside_is_not_judged(tmp_path, capsys):
    code, _ = _run(tmp_path, "short", "--steps", "40")
    out = capsys.readouterr().out
    assert code == 0 and "\nA           1-40  1" in out and "  cut  " in out
    assert "epoch A not judged: the run stopped at step 40, before the epoch's end at step 100" in out
    assert "success in all" not in out
