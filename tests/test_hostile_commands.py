"""The hostile suite (issue 20): absurd, negative and unsafe inputs to every command, each refused at once in
one line naming the input, exit code 2, no traceback, nothing written, no process left behind.

Each case is named by what it feeds in. Values on the command line are refused while it is read (the
shared types of fggrl.arguments); values in files when the file is loaded (machines, specs)."""

import os
import re
import sys
from pathlib import Path

import pytest

from fggrl.cli import main
from fggrl.specs.paths import MACHINES_DIR, SPECS_DIR
from work import no_work

BIG = str(10**12)


def children() -> set[int]:
    """The processes whose parent is this one (from /proc: no process may outlive a refused command)."""
    me, out = os.getpid(), set()
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                stat = Path(f"/proc/{entry}/stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == me:
                out.add(int(entry))
    return out


def refused(capsys, argv, *named: str, code: int = 2) -> str:
    """Run ``fggrl argv`` in this process: ``code``, one line on stderr naming each of ``named``, nothing on
    stdout, before any work (tests/work.py), no child left. The line."""
    before = children()
    with no_work():
        got = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    assert got == code, err
    assert err.count("\n") == 1 and "Traceback" not in err, err
    assert out == "", out
    for n in named:
        assert n in err, err
    assert children() <= before
    return err.strip()


# --- numbers on the command line: one shared set of types ------------------------------------------------

SWEEP = SPECS_DIR / "sweeps" / "paper-readings.toml"
SEED_COMMANDS = {
    "montecarlo": ["montecarlo"], "sweep": ["sweep", SWEEP], "robot-study": ["robot-study"],
    "physics-compare": ["physics", "compare"], "benchmark-faults": ["benchmark", "faults"],
    "benchmark-agents": ["benchmark", "agents"], "dips": ["dips"],
}


@pytest.mark.parametrize("command", SEED_COMMANDS)
def test_seed_minus_one(command, capsys):
    refused(capsys, [*SEED_COMMANDS[command], "--seed", "-1"], "--seed", "'-1'")


def test_run_seed_minus_one_creates_no_log(tmp_path, capsys):
    out = tmp_path / "run.mcap"
    refused(capsys, ["run", "--seed", "-1", "--out", out, "--no-plot"], "--seed")
    assert not out.exists()


SIZES = {  # name: (argv, option)
    "montecarlo-episodes-1e12": (["montecarlo", "--episodes", BIG], "--episodes"),
    "run-steps-1e12": (["run", "--steps", BIG, "--no-plot"], "--steps"),
    "robot-study-episodes-1e12": (["robot-study", "--episodes", BIG], "--episodes"),
    "benchmark-agents-seeds-1e12": (["benchmark", "agents", "--seeds", BIG], "--seeds"),
    "benchmark-agents-steps-1e12": (["benchmark", "agents", "--steps", BIG], "--steps"),
    "sweep-episodes-1e12": (["sweep", SWEEP, "--episodes", BIG], "--episodes"),
    "physics-samples-1e12": (["physics", "compare", "--samples", BIG], "--samples"),
    "montecarlo-episodes-0": (["montecarlo", "--episodes", "0"], "--episodes"),
    "dips-episodes-1e12": (["dips", "--episodes", BIG], "--episodes"),
    "dips-episodes-0": (["dips", "--episodes", "0"], "--episodes"),
    "robot-study-episodes-0": (["robot-study", "--episodes", "0"], "--episodes"),
    "montecarlo-jobs-0": (["montecarlo", "--jobs", "0"], "--jobs"),
    "montecarlo-jobs-minus-1": (["montecarlo", "--jobs", "-1"], "--jobs"),
    "physics-jobs-0": (["physics", "compare", "--jobs", "0"], "--jobs"),
    "physics-jobs-minus-1": (["physics", "compare", "--jobs", "-1"], "--jobs"),
    "robot-study-jobs-0": (["robot-study", "--jobs", "0"], "--jobs"),
    "robot-study-jobs-minus-1": (["robot-study", "--jobs", "-1"], "--jobs"),
    "benchmark-agents-tail-minus-1": (["benchmark", "agents", "--tail", "-1"], "--tail"),
    "benchmark-agents-tail-0": (["benchmark", "agents", "--tail", "0"], "--tail"),
    "benchmark-agents-tail-1000-on-20-steps": (["benchmark", "agents", "--steps", "20", "--tail", "1000"], "--tail"),
    "benchmark-agents-empty-agents": (["benchmark", "agents", "--agents", ""], "--agents"),
    "benchmark-agents-agent-twice": (["benchmark", "agents", "--agents", "fggrl,sarsa,fggrl"], "fggrl named twice"),
    "benchmark-agents-empty-agent": (["benchmark", "agents", "--agents", "fggrl,,sarsa"], "--agents"),
    "virtual-robot-port-plus": (["virtual-robot", "--tcp", "+47007"], "'+47007'"),
    "virtual-robot-port-underscore": (["virtual-robot", "--tcp", "47_009"], "'47_009'"),
    "virtual-robot-port-70000": (["virtual-robot", "--tcp", "70000"], "--tcp"),
    "run-live-port-underscore": (["run", "--live", "127.0.0.1:47_009", "--no-plot"], "--live"),
    "run-live-unbracketed-ipv6": (["run", "--live", "::1:8765", "--no-plot"], "brackets"),
    "robot-study-live-port-plus": (["robot-study", "--live", ":+8765"], "--live"),
    "state-deficient-leg-7": (["state", "3-0-3-0-3-3", "--deficient", "7"], "--deficient"),
    "state-deficient-leg-1-twice": (["state", "3-0-3-0-3-3", "--deficient", "1", "--deficient", "1"],
                                    "leg 1 is named twice"),
    "physics-deficient-leg-2-twice": (["physics", "compare", "--deficient", "2", "--deficient", "2"],
                                      "leg 2 is named twice"),
    "montecarlo-min-utility-minus-1": (["montecarlo", "--set", "learning.utilities.min_utility=-1"],
                                       "utilities.min_utility"),
    "run-port-with-the-sim-backend": (["run", "--port", "/dev/ttyUSB0", "--steps", "1", "--no-plot"],
                                      "--backend sim"),
    "run-serial-port-99999": (["run", "--backend", "serial", "--port", "socket://127.0.0.1:99999", "--steps", "1",
                               "--no-plot"], "--port"),
    "run-serial-port-empty": (["run", "--backend", "serial", "--port", "", "--steps", "1", "--no-plot"], "--port"),
}


@pytest.mark.parametrize("case", SIZES)
def test_number_out_of_bounds(case, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # nothing may be written, not even a default log or output folder
    argv, option = SIZES[case]
    refused(capsys, argv, option)
    assert list(tmp_path.iterdir()) == []


def test_the_maximum_is_in_the_help(capsys):
    from fggrl.arguments import MAX_EPISODES

    assert main(["montecarlo", "--help"]) == 0
    assert f"at most {MAX_EPISODES:,}" in " ".join(capsys.readouterr().out.split())


def test_jobs_1000_is_capped_at_the_cpus(capsys):
    from fggrl.batch.runner import usable_cpus

    before = children()
    assert main(["robot-study", "--backend", "sim", "--episodes", "1", "--jobs", "1000", "--json"]) == 0
    err = capsys.readouterr().err
    assert f"--jobs 1000 capped at {usable_cpus()}" in err and "Traceback" not in err
    assert children() <= before


def test_live_on_ipv6_loopback_prints_a_url(tmp_path, capsys):
    pytest.importorskip("foxglove")
    code = main(["run", "--steps", "1", "--no-plot", "--out", str(tmp_path / "r.mcap"), "--live", "[::1]:0"])
    err = capsys.readouterr().err
    if code == 2 and "cannot serve the live view" in err:
        pytest.skip(f"no IPv6 loopback here: {err.strip()}")
    assert code == 0 and re.search(r"live view: ws://\[::1\]:\d+ ", err), err


# --- files that are not what the option names --------------------------------------------------------------

@pytest.mark.parametrize("argv", [
    ["robot-study", "--backend", "sim", "--episodes", "1", "--hardware", SPECS_DIR / "experiments" / "paper-table1.toml"],
    ["physics", "compare", "--samples", "1", "--hardware", SPECS_DIR / "ea308.toml"],
    ["verify", "--hardware", SPECS_DIR / "learning.toml"],
], ids=["robot-study-sim", "physics-compare", "verify"])
def test_hardware_given_another_spec(argv, capsys):
    refused(capsys, argv, str(argv[-1]), "unknown key")


def test_hardware_settle_ms_1e12(tmp_path, capsys):
    text = (SPECS_DIR / "ea308-hardware.toml").read_text()
    assert "\nsettle_ms = 500 " in text
    path = tmp_path / "hw.toml"
    path.write_text(text.replace("\nsettle_ms = 500 ", f"\nsettle_ms = {BIG} ", 1))
    refused(capsys, ["physics", "compare", "--samples", "1", "--hardware", path], str(path), "physics.settle_ms")


def test_success_margin_beyond_the_robot(tmp_path, capsys):
    text = (SPECS_DIR / "experiments" / "paper-table1.toml").read_text()
    path = tmp_path / "exp.toml"
    path.write_text(text.replace("margin_cm = 6.0", "margin_cm = 60.0", 1)
                    .replace('robot = "ea308.toml"', f'robot = "{SPECS_DIR / "ea308.toml"}"')
                    .replace('learning = "learning.toml"', f'learning = "{SPECS_DIR / "learning.toml"}"'))
    out = tmp_path / "run.mcap"
    line = refused(capsys, ["run", "--experiment", path, "--steps", "1", "--no-plot", "--out", out],
                   str(path), "epochs[0].success.margin_cm", "21 cm")
    assert not out.exists(), line
    refused(capsys, ["montecarlo", "--set", "experiment.epochs.A.success.margin_cm=22", "--episodes", "1"],
            "epochs[0].success.margin_cm")


# --- machines that are not total or not safe: refused when loaded ------------------------------------------

SUPERVISOR = (MACHINES_DIR / "supervisor.toml").read_text()
LEG = (MACHINES_DIR / "leg.toml").read_text()
MACHINE_EDITS = {  # name: (which file, old, new, what the line names)
    "supervisor-without-execute": ("supervisor", '  on_enter = ["execute"]\n', "", "'stable' is read"),
    "supervisor-halt-without-stop-robot": ("supervisor", 'dest = "stopped"\nafter = ["stop_robot"]', 'dest = "stopped"',
                                           "'halt' from '*' does not run 'stop_robot'"),
    "supervisor-finish-without-stop-robot": ("supervisor", 'dest = "finished"\nafter = ["stop_robot"]',
                                             'dest = "finished"', "stops in 'finished' without 'stop_robot'"),
    "supervisor-halt-not-from-every-state": ("supervisor", 'trigger = "halt"\nsource = "*"',
                                             'trigger = "halt"\nsource = ["idle", "ready"]', "has no 'halt' transition"),
    "supervisor-recover-not-total": ("supervisor", 'dest = "reinitialise"\nunless = ["attempts_left"]',
                                     'dest = "reinitialise"\nconditions = ["stable"]\nunless = ["attempts_left"]',
                                     "in state 'five.fallen', 'recover' with attempts_left false, stable false"),
    "supervisor-step-not-total": ("supervisor", 'unless = ["on_five_legs", "good_at_commanded_speed"]',
                                  'conditions = ["walking_on_six_legs"]\nunless = ["on_five_legs", '
                                  '"good_at_commanded_speed"]', "in state 'ready', 'step' with"),
    "leg-cannot-land-at-5": ("leg", 'dest = [1, 2, 3, 4, 5]\nconditions = ["reaches_target", "speed_allows"]',
                             'dest = [1, 2, 3, 4]\nconditions = ["reaches_target", "speed_allows"]',
                             "in state '0', 'land' towards '5'"),
}


@pytest.mark.parametrize("case", MACHINE_EDITS)
def test_edited_machine(case, tmp_path, capsys):
    which, old, new, says = MACHINE_EDITS[case]
    folder = tmp_path / "machines"
    folder.mkdir()
    for name, text in (("supervisor", SUPERVISOR), ("leg", LEG)):
        if name == which:
            assert old in text, old
            text = text.replace(old, new, 1)
        (folder / f"{name}.toml").write_text(text)
    out = tmp_path / "run.mcap"
    refused(capsys, ["run", "--machines", folder, "--steps", "1", "--no-plot", "--out", out],
            str(folder / f"{which}.toml"), says)
    assert not out.exists()


# --- two storages in one folder -------------------------------------------------------------------------

def test_two_storages_in_one_folder_with_one_search_spec_keep_their_own_trials(tmp_path, capsys):
    """Each storage has its own CSV of trials, named after it: the second study never replaces the first's rows."""
    from tests.test_search import search, tiny

    spec = tiny(tmp_path)
    assert search(spec, f"sqlite:///{tmp_path / 'a.db'}", 1) == 0
    first = (tmp_path / "a.db.trials.csv").read_text()
    assert search(spec, f"sqlite:///{tmp_path / 'b.db'}", 2) == 0
    capsys.readouterr()
    assert (tmp_path / "a.db.trials.csv").read_text() == first and len(first.splitlines()) == 2
    assert len((tmp_path / "b.db.trials.csv").read_text().splitlines()) == 3
    assert not (tmp_path / "trials.csv").exists()


# --- SIGINT to a pool command's main process alone (kill -INT PID, as timeout sends it) --------------------

TABLE1 = SPECS_DIR / "experiments" / "paper-table1.toml"
SEARCH = (f'name = "sig"\nexperiment = "{TABLE1}"\n[screening]\nepisodes = [300, 600]\n'
          '[confirmation]\ntop = 1\nreplicates = 1\nepisodes = 10\nseed = 50\n[sampler]\nstartup_trials = 4\n'
          'batch = 4\n[space]\n"learning.readings.p_u" = ["mean", "sum-capped", "max"]\n'
          '"learning.readings.draw" = ["proportional", "greedy"]\n')
POOL_COMMANDS = {  # name: (command line, tries); FGGRL_SIGNAL_TRIES=N gives every command N tries
    "montecarlo": (["montecarlo", "--episodes", "20000"], 10),
    "sweep": (["sweep", SWEEP, "--episodes", "2000", "--out", "sweep"], 10),
    "robot-study": (["robot-study", "--backend", "sim", "--episodes", "2000"], 10),
    "benchmark-faults": (["benchmark", "faults", "--episodes", "2000"], 10),
    "physics-compare": (["physics", "compare", "--samples", "4000"], 10),
    "benchmark-agents": (["benchmark", "agents", "--agents", "q-learning", "--seeds", "40", "--steps", "50000"], 4),
    # 3 s to start each; every try resumes the one study, which must not be done by the last
    "search": (["search", "sig.toml", "--trials", "400", "--storage", "sqlite:///s.db"], 4),
}


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
@pytest.mark.parametrize("command", POOL_COMMANDS)
def test_sigint_to_the_main_process_alone_stops_a_pool_command(command, tmp_path):
    """Each try (tests/signal_tries.py, a fork of one warm process) signals the command at another moment once
    its two workers run: it must end with 130 and its one line, within 30 s, its workers gone with it."""
    import json
    import subprocess

    if command == "physics-compare":
        pytest.importorskip("mujoco")
    argv, tries = POOL_COMMANDS[command]
    tries = int(os.environ.get("FGGRL_SIGNAL_TRIES", tries))
    (tmp_path / "sig.toml").write_text(SEARCH)
    script = Path(__file__).with_name("signal_tries.py")
    done = subprocess.run([sys.executable, str(script), str(tries), "0", *map(str, argv), "--jobs", "2"],
                          cwd=tmp_path, capture_output=True, text=True, timeout=120 + 40 * tries)
    results = [json.loads(line) for line in done.stdout.splitlines()]
    assert len(results) == tries, done.stderr
    name = "fggrl " + command.replace("benchmark-", "benchmark ").replace("physics-", "physics ")
    for r in results:
        assert r["code"] == 130, r  # None: it hung, and was killed after 30 s
        assert r["last"].startswith(f"{name}: stopped by Ctrl-C") and not r["traceback"], r
        assert r["workers"] >= 2 and r["orphans"] == [], r


CUT_OFF = """
import os, struct, sys, time
from fggrl.batch.runner import worker_pool
from fggrl.signals import exit_at_once

FLAG = sys.argv[1]  # made by task 1 once it runs: both tasks are in workers, the pool's thread has queued both

def cut_off(i):
    if i == 1:
        open(FLAG, "w").close()
    else:
        while not os.path.exists(FLAG):
            time.sleep(0.01)
        # as a worker ended while it sends a result: a message's length, then part of it
        os.write(pool._result_queue._writer.fileno(), struct.pack("!i", 1 << 20) + b"part of a result")
    print(i, flush=True)
    time.sleep(60)

exit_at_once()
try:
    with worker_pool(2, method="fork") as pool:
        list(pool.map(cut_off, range(2)))
except KeyboardInterrupt:
    print("stopped", file=sys.stderr)
    sys.exit(130)
"""


def lines_of(stream):
    """``next_line(seconds)``: the next line of ``stream``, or "" if none comes within ``seconds`` (a reader
    thread fills a queue: a test never waits for ever, and no line waits in a buffer that select cannot see)."""
    import queue
    import threading

    lines: queue.Queue = queue.Queue()
    threading.Thread(target=lambda: [lines.put(line) for line in stream], daemon=True).start()

    def next_line(seconds: float) -> str:
        try:
            return lines.get(timeout=seconds)
        except queue.Empty:
            return ""

    return next_line


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="fork")
def test_sigint_after_a_worker_was_cut_off_while_it_sent_a_result(tmp_path):
    """The hang of issue 28, made certain: a result pipe holding part of a message, whose rest the pool's own
    thread would wait for, for ever, once the workers are ended (this process holds the pipe's other end)."""
    import signal
    import subprocess

    p = subprocess.Popen([sys.executable, "-c", CUT_OFF, str(tmp_path / "flag")], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True)
    try:
        next_line = lines_of(p.stdout)
        lines = sorted([next_line(60), next_line(60)])
        assert lines == ["0\n", "1\n"], lines  # both workers at work, the pipe holding part of a result
        p.send_signal(signal.SIGINT)
        p.wait(timeout=30)  # (stdout is the reader thread's; stderr holds a line or two)
        err = p.stderr.read()
    finally:
        if p.poll() is None:
            for child in children_of(p.pid):
                os.kill(child, 9)
            p.kill()
            p.wait()
    assert p.returncode == 130 and err.strip() == "stopped", err


def children_of(pid: int) -> list[int]:
    try:
        return [int(x) for x in Path(f"/proc/{pid}/task/{pid}/children").read_text().split()]
    except OSError:
        return []


# --- the L findings of issue 28 ---------------------------------------------------------------------------

def test_state_of_a_zero_margin_is_not_minus_zero(capsys):
    assert main(["state", "3-0-3-0-3-3", "--deficient", "1"]) == 0
    out = capsys.readouterr().out
    assert "margin 0 cm" in out and "-0" not in out


def test_serial_run_with_a_hardware_spec_whose_physics_table_is_broken(tmp_path, capsys):
    """A hardware file is good or refused whole, whichever robot drives it (mujoco refused it; serial did not)."""
    text = (SPECS_DIR / "ea308-hardware.toml").read_text()
    assert "\n[physics]\n" in text
    bad = tmp_path / "hw.toml"
    bad.write_text(text.replace("\n[physics]\n", "\n[physics]\nbogus_key = 1\n", 1))
    out = tmp_path / "run.mcap"
    for backend in (["serial", "--dry-run"], ["mujoco"]):
        if backend == ["mujoco"]:
            pytest.importorskip("mujoco")
        refused(capsys, ["run", "--backend", *backend, "--hardware", bad, "--steps", "1", "--no-plot", "--out", out],
                str(bad), "physics.bogus_key")
        assert not out.exists()


def test_live_view_on_an_address_not_of_this_machine_stops_the_run_as_a_port_in_use_does(tmp_path, capsys):
    pytest.importorskip("foxglove")
    out = tmp_path / "run.mcap"
    refused(capsys, ["run", "--steps", "3", "--no-plot", "--out", out, "--live", "192.0.2.1:0"],
            "cannot serve the live view on 192.0.2.1:0")
    assert not out.exists()


@pytest.mark.parametrize("module, argv", [
    ("foxglove", ["run", "--steps", "1", "--no-plot", "--live", "127.0.0.1:0"]),
    ("pyarrow", ["log", "export", "--topic", "/fggrl/step", "--format", "parquet", "-o", "steps.parquet"]),
], ids=["live", "parquet"])
def test_a_missing_extra_is_a_usage_error_like_the_others(module, argv, short_log, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setitem(sys.modules, module, None)  # import fails: as if the extra were not installed
    if argv[0] == "run":
        argv = [*argv, "--out", str(tmp_path / "run.mcap")]
    else:
        argv = [*argv, str(short_log)]
    line = refused(capsys, argv, "pip install 'fggrl[")
    assert not (tmp_path / "run.mcap").exists() and not (tmp_path / "steps.parquet").exists(), line


def test_check_of_a_missing_log_is_an_input_error_not_a_verdict(tmp_path, capsys):
    refused(capsys, ["check", tmp_path / "nope.mcap"], "no such file")


def test_init_into_a_folder_it_cannot_use_is_a_usage_error(tmp_path, capsys):
    (tmp_path / "specs").write_text("a file where the folder goes\n")
    refused(capsys, ["init", tmp_path, "--force"], "fggrl init: ")


@pytest.mark.parametrize("name, says", [("x" * 100_000, "at most 80 characters"), ("", "an empty one"),
                                        (" ", "an empty one"), ("rear\nleft", "printable on one line"),
                                        ("rear-right", "another leg's too")],
                         ids=["100000-characters", "empty", "blank", "newline", "twice"])
def test_a_leg_name_no_report_can_print(name, says, tmp_path, capsys):
    text = (SPECS_DIR / "ea308.toml").read_text()
    assert 'name = "rear-left"' in text
    bad = tmp_path / "robot.toml"
    bad.write_text(text.replace('name = "rear-left"', f"name = {json_string(name)}", 1))
    refused(capsys, ["state", "3-3-3-3-3-3", "--robot", bad], str(bad), "legs[5].name" if says.startswith("another")
            else "legs[0].name", says)


def json_string(text: str) -> str:
    import json

    return json.dumps(text)  # a TOML basic string is a JSON string


def test_a_robot_study_whose_paper_counts_are_not_its_episodes(tmp_path, capsys):
    text = (SPECS_DIR / "robot-study.toml").read_text()
    assert "\nperfect = 9\n" in text
    bad = tmp_path / "study.toml"
    bad.write_text(text.replace("\nperfect = 9\n", "\nperfect = 19\n", 1)
                   .replace('"experiments/robot-study.toml"', f'"{SPECS_DIR / "experiments" / "robot-study.toml"}"'))
    refused(capsys, ["robot-study", "--backend", "sim", "--episodes", "1", "--study", bad], str(bad),
            "paper: the categories count 40 episodes, the study has 30")


@pytest.mark.parametrize("option", ["experiment", "robot", "learning"])
def test_gym_given_a_spec_that_is_not_a_path(option):
    gymnasium = pytest.importorskip("gymnasium")
    import fggrl.gym  # noqa: F401 - registers the environments

    with pytest.raises(ValueError, match=f"{option}=123 \\(expected the path of a spec file"):
        gymnasium.make("fggrl/FreeGait-v0", **{option: 123})


def test_the_summary_of_a_run_past_its_experiment_shows_every_step(tmp_path, capsys):
    from tests.conftest import SHORT_EXPERIMENT

    spec = tmp_path / "short.toml"
    spec.write_text(SHORT_EXPERIMENT.replace('"ea308.toml"', f'"{SPECS_DIR / "ea308.toml"}"')
                    .replace('"learning.toml"', f'"{SPECS_DIR / "learning.toml"}"'))
    assert main(["run", "--experiment", str(spec), "--seed", "4", "--steps", "47", "--no-plot", "--out",
                 str(tmp_path / "run.mcap")]) == 0
    rows = [line.split() for line in capsys.readouterr().out.splitlines()]
    assert ["E", "21-40"] == rows[4][:2] and ["E+", "41-47", "1"] == rows[5][:3], rows


# --- every line names its subcommand ------------------------------------------------------------------------

def test_an_unrecognized_argument_names_the_subcommand(capsys):
    assert refused(capsys, ["run", "--plot", "x"]).startswith("fggrl run: unrecognized arguments: --plot x")
    assert refused(capsys, ["log", "info", "a.mcap", "--bogus"]).startswith("fggrl log info: unrecognized arguments")


DIPS_STOPPED = """
import os, signal, sys
import fggrl.batch.dips as dips
from fggrl import cli

def count_dips(*args, **kwargs):  # the command runs: Ctrl-C now (the program's at-once exit takes it)
    os.kill(os.getpid(), signal.SIGINT)
    signal.pause()

dips.count_dips = count_dips
sys.argv = ["fggrl", "dips", "--episodes", "5"]
cli.console()
"""


def test_ctrl_c_on_dips_names_dips():
    import subprocess

    done = subprocess.run([sys.executable, "-c", DIPS_STOPPED], capture_output=True, text=True, timeout=60)
    assert done.returncode == 130 and done.stderr == "fggrl dips: stopped by Ctrl-C\n", done.stderr
