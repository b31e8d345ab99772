"""SIGTERM and SIGHUP stop `fggrl run` and `fggrl virtual-robot` as Ctrl-C does, in real processes.

Each test waits for a line the process prints when it is under way (the progress line of a run,
the URL and "stood up" of the virtual robot) before it sends the signal: no sleeps.
"""

import os
import re
import select
import signal
import subprocess
import sys
import time

import pytest

from fggrl.log import read_log
from fggrl.log import topics as T

DEADLINE = 60  # seconds a process may take to print a line or to exit (a loaded machine is slow)
RELEASE = re.compile(r"^(#\d{1,2}P0)+\r$")


class Process:
    """A fggrl command in a subprocess whose stdout and stderr are read as they come."""

    def __init__(self, *args: str):
        self.proc = subprocess.Popen([sys.executable, "-m", "fggrl", *args], stdout=subprocess.PIPE,
                                     stderr=subprocess.PIPE)
        self.fds = {"stdout": self.proc.stdout.fileno(), "stderr": self.proc.stderr.fileno()}
        self.text = {fd: b"" for fd in self.fds.values()}

    def _read(self, timeout: float) -> None:
        ready, _, _ = select.select(list(self.text), [], [], timeout)
        for fd in ready:
            self.text[fd] += os.read(fd, 65536)

    def wait_for(self, pattern: str, stream: str = "stdout") -> re.Match:
        fd = self.fds[stream]
        deadline = time.monotonic() + DEADLINE
        while time.monotonic() < deadline:
            found = re.search(pattern, self.text[fd].decode())
            if found:
                return found
            if self.proc.poll() is not None:
                self._read(0)
                break
            self._read(0.5)
        found = re.search(pattern, self.text[fd].decode())
        assert found, f"no {pattern!r} on {stream}: {self.text}"
        return found

    def stop(self, signum: int) -> tuple[int, str, str]:
        """Send ``signum``; the exit code, stdout and stderr once the process has ended."""
        self.proc.send_signal(signum)
        out, err = self.proc.communicate(timeout=DEADLINE)
        text = {name: (self.text[fd] + more).decode() for (name, fd), more in zip(self.fds.items(), (out, err))}
        return self.proc.returncode, text["stdout"], text["stderr"]

    def kill(self) -> None:
        if self.proc.poll() is None:
            self.proc.kill()
            self.proc.communicate()


@pytest.fixture
def processes():
    started = []
    yield lambda *args: started.append(Process(*args)) or started[-1]
    for p in started:
        p.kill()


BAR = re.compile(r"[\w :-]+: +\d+%\|")  # a frame of a progress bar (fggrl.progress)


def last_line(err: str) -> str:
    lines = [ln for ln in err.replace("\r", "\n").splitlines() if ln.strip() and not BAR.match(ln)]
    assert len(lines) == 1 and "Traceback" not in err, err
    return lines[0]


def assert_stopped_log(path, signame: str) -> dict:
    log = read_log(path)
    assert log.complete
    run = [m for t, _, m in log.messages if t == T.RUN]
    assert [r["event"] for r in run] == ["start", "interrupted"] and signame in run[-1]["detail"]
    assert list(log.of(T.SUPERVISOR))[-1]["dest"] == "stopped"
    return log


@pytest.mark.parametrize("signum", [signal.SIGTERM, signal.SIGHUP])
def test_a_simulated_run_stops_on_the_signal_with_a_whole_log(tmp_path, processes, signum):
    out = tmp_path / "stopped.mcap"
    run = processes("run", "--steps", "20000", "--progress", "--no-plot", "--out", str(out))
    run.wait_for(r" [1-9]\d+/20000 ", "stderr")  # the bar past step 10
    code, stdout, err = run.stop(signum)
    name = signal.Signals(signum).name
    line = last_line(err)
    assert code == 128 + signum
    assert line.startswith(f"fggrl run: interrupted by {name} at step ") and str(out) in line
    assert "success" not in stdout
    log = assert_stopped_log(out, name)
    step = int(re.search(r"at step (\d+)", line).group(1))
    logged = [m["step"] for m in log.of(T.STEP)]
    assert logged == list(range(1, len(logged) + 1)) and step - 1 <= len(logged) <= step


def test_a_serial_run_and_the_virtual_robot_stop_on_sigterm(tmp_path, processes, fast_hardware_file):
    hardware = fast_hardware_file(on_stop="release")
    robot = processes("virtual-robot", "--tcp", "0", "--hardware", hardware)
    url = robot.wait_for(r"at (socket://127\.0\.0\.1:\d+)").group(1)
    out = tmp_path / "serial.mcap"
    run = processes("run", "--backend", "serial", "--port", url, "--hardware", hardware, "--steps", "500",
                    "--no-plot", "--out", str(out))
    robot.wait_for(r"virtual robot stood up")  # the run has connected and stood the robot up
    code, stdout, err = run.stop(signal.SIGTERM)
    assert code == 143 and last_line(err).startswith("fggrl run: interrupted by SIGTERM at step ")
    assert "success" not in stdout
    log = assert_stopped_log(out, "SIGTERM")
    tx = [m["data"] for m in log.of("/fggrl/serial") if m["direction"] == "tx"]
    assert RELEASE.match(tx[-1]), tx[-3:]  # on_stop = "release": the last bytes sent switch the servos off

    code, stdout, err = robot.stop(signal.SIGTERM)
    assert code == 143 and last_line(err).startswith("fggrl virtual-robot: stopped by SIGTERM after ")


def test_a_signal_waits_for_a_critical_write_and_a_second_one_is_ignored():
    from fggrl.signals import Terminated, critical, stop_on_signals

    before = signal.getsignal(signal.SIGTERM)
    done = []
    with stop_on_signals():
        with pytest.raises(Terminated) as exc:
            with critical():
                os.kill(os.getpid(), signal.SIGTERM)
                done.append("record written")  # the signal does not cut the write
            done.append("never reached")
        assert done == ["record written"] and exc.value.exit_code == 143 and exc.value.name == "SIGTERM"
        os.kill(os.getpid(), signal.SIGHUP)  # during the clean-up: ignored
        done.append("clean-up finished")
    assert done[-1] == "clean-up finished" and signal.getsignal(signal.SIGTERM) == before


# --- a signal at any moment, and commands with workers (issue 20) --------------------------------------

# The child arms a timer at the program's first line (fggrl/__main__.py: exit_at_once) and, when it
# fires, sends itself the signal: the moments run from the reading of the command line through the
# imports, the loading of the specs and the opening of the log into the run.
AT_A_MOMENT = """\
import os, signal, sys, runpy
from fggrl.signals import exit_at_once
exit_at_once()
signal.signal(signal.SIGALRM, lambda *_: os.kill(os.getpid(), {signum}))
signal.setitimer(signal.ITIMER_REAL, {seconds})
sys.argv = ["fggrl", *{argv!r}]
runpy.run_module("fggrl", run_name="__main__", alter_sys=True)
"""
MOMENTS = [(0.0005, signal.SIGINT), (0.004, signal.SIGTERM), (0.015, signal.SIGHUP), (0.05, signal.SIGINT),
           (0.15, signal.SIGTERM), (0.4, signal.SIGHUP), (1.2, signal.SIGINT)]


@pytest.mark.parametrize("seconds, signum", MOMENTS, ids=[f"{s.name}-{t * 1000:g}ms" for t, s in MOMENTS])
def test_a_signal_at_any_moment_gives_its_code_and_a_log_that_passes_check(tmp_path, seconds, signum):
    from fggrl.cli import main

    out = tmp_path / "run.mcap"
    argv = ["run", "--steps", "20000", "--no-plot", "--out", str(out)]
    code = AT_A_MOMENT.format(signum=int(signum), seconds=seconds, argv=argv)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=DEADLINE)
    assert done.returncode == 128 + signum, done.stderr
    line = last_line(done.stderr)
    assert "stopped by" in line or "interrupted by" in line, line
    assert "success" not in done.stdout
    if out.exists():  # no log, or one that passes check
        assert main(["check", str(out)]) == 0


def session_processes(sid: int) -> list[int]:
    """Every process of the session ``sid`` (a command started in a session of its own, and its workers)."""
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                fields = open(f"/proc/{entry}/stat").read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[3]) == sid:
                found.append(int(entry))
    return found


POOLED = {  # name: (command line, how the signal is sent)
    "robot-study-ctrl-c-to-the-group": (["robot-study", "--backend", "sim", "--episodes", "2000", "--jobs", "2"],
                                        signal.SIGINT, "group"),
    "robot-study-sigterm": (["robot-study", "--backend", "sim", "--episodes", "2000", "--jobs", "2"],
                            signal.SIGTERM, "parent"),
    "benchmark-agents-sighup": (["benchmark", "agents", "--agents", "q-learning", "--seeds", "40", "--steps", "50000",
                                 "--jobs", "2"], signal.SIGHUP, "parent"),
}


@pytest.mark.parametrize("case", POOLED)
def test_a_command_with_workers_stops_them_all_on_a_signal(case):
    argv, signum, to = POOLED[case]
    proc = subprocess.Popen([sys.executable, "-m", "fggrl", *argv], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            start_new_session=True)
    try:
        deadline = time.monotonic() + DEADLINE
        while len(session_processes(proc.pid)) < 3 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.05)  # until both workers run
        assert len(session_processes(proc.pid)) >= 3, "the workers never started"
        (os.killpg if to == "group" else os.kill)(proc.pid, signum)
        out, err = proc.communicate(timeout=DEADLINE)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == 128 + signum, err
    name = "Ctrl-C" if signum == signal.SIGINT else signal.Signals(signum).name
    command = " ".join(argv[:2] if not argv[1].startswith("-") else argv[:1])  # the subcommand, as it names itself
    assert last_line(err.decode()) == f"fggrl {command}: stopped by {name}"
    deadline = time.monotonic() + 5
    while session_processes(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)  # a worker killed a moment ago may still be leaving
    assert session_processes(proc.pid) == [], "workers left behind"


def test_a_stop_signal_that_a_library_swallowed_stops_the_run_at_the_next_step(monkeypatch):
    """``transitions`` catches BaseException around its finalize callbacks: a Terminated raised there is
    lost, and the handler has set the stop signals to be ignored by then. The runner takes the signal
    at the next step boundary, so the robot halts instead of walking on, deaf to every signal."""
    import os
    import signal

    from fggrl.episode import Setup
    from fggrl.runtime import runner
    from fggrl.runtime.supervisor import Supervisor
    from fggrl.signals import Terminated, stop_on_signals

    take_step, taken = Supervisor.take_step, []

    def swallowing(self, step):
        taken.append(step)
        if step == 3:
            try:
                os.kill(os.getpid(), signal.SIGTERM)  # the handler raises Terminated here...
            except BaseException:  # ... and a library swallows it
                pass
        take_step(self, step)

    monkeypatch.setattr(Supervisor, "take_step", swallowing)
    setup = Setup.load()
    with pytest.raises(Terminated) as stop, stop_on_signals():
        runner.run_episode(setup, 1, steps=20)
    assert stop.value.signum == signal.SIGTERM and taken == [1, 2, 3]
