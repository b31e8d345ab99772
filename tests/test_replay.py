"""``fggrl replay`` reproduces every seeded run exactly and catches a changed spec constant."""

import pytest

from fggrl.cli import main
from fggrl.audit.replay import replay_contents
from fggrl.log import LogWriter
from fggrl.log.reader import LogContents, read_log
from fggrl.log.topics import RUN, VIEW
from fggrl.specs.paths import SPECS_DIR

OTHER = str(SPECS_DIR / "experiments" / "other-speeds-left-rear.toml")


@pytest.mark.parametrize("args", [["--seed", "3"], ["--seed", "8", "--experiment", OTHER],
                                  ["--seed", "21", "--steps", "420"]])
def test_replay_reproduces_a_seeded_run_exactly(tmp_path, capsys, args):
    log = tmp_path / "run.mcap"
    assert main(["run", "--out", str(log), "--no-plot", *args]) == 0
    capsys.readouterr()
    assert main(["replay", str(log)]) == 0
    out = capsys.readouterr().out
    replayed = sum(1 for topic, _, _ in read_log(log).messages if topic not in (RUN, *VIEW))
    assert "replay identical" in out and f"{replayed:,} events" in out


def with_metadata(src, dst, key, old, new):
    c = read_log(src)
    md = dict(c.metadata)
    assert old in md[key]
    md[key] = md[key].replace(old, new, 1)
    with LogWriter(dst, metadata=md) as w:
        for t, ns, m in c.messages:
            w.write(t, m, ns)
    return dst


def test_replay_catches_a_changed_spec_constant(tmp_path, capsys):
    log = tmp_path / "run.mcap"
    assert main(["run", "--seed", "3", "--out", str(log), "--no-plot"]) == 0
    bad = with_metadata(log, tmp_path / "bad.mcap", "spec.learning", "evaporation = 0.9 ", "evaporation = 0.85 ")
    capsys.readouterr()
    assert main(["replay", str(bad)]) == 1
    out = capsys.readouterr().out
    assert "replay differs at event" in out and "/fggrl/utility" in out and "events agree before it" in out


def compared(messages) -> int:
    """The events a replay reproduces: all but the run's own (its start and end, its drawn scene)."""
    return sum(1 for topic, _, _ in messages if topic not in (RUN, *VIEW))


@pytest.mark.parametrize("fraction", [0.1, 0.5, 0.77, 0.999])
def test_replay_of_a_truncated_log_compares_the_recovered_prefix(chunked_log, tmp_path, capsys, fraction):
    """The recovered prefix ends where a chunk ended (anywhere in a step); it must replay identically.
    The log's chunks are closed by size only, so each cut recovers the same prefix every time."""
    data = chunked_log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * fraction)])
    recovered = read_log(cut)
    capsys.readouterr()
    assert main(["replay", str(cut)]) == 0
    out = capsys.readouterr().out
    assert "recovered" in out and "replay identical" in out
    assert f"replay identical: {compared(recovered.messages):,} events in" in out


def prefix(contents, n):
    """The log as a run killed after its n-th message would leave it (what the reader recovers)."""
    return LogContents(contents.path, contents.size, metadata=contents.metadata, schemas=contents.schemas,
                       messages=contents.messages[:n], complete=False, recovered=f"recovered {n} messages")


def test_every_prefix_around_a_step_boundary_replays_identically(short_log):
    """A killed run's log ends anywhere: after a step record, in the first events of the next step (here
    the epoch change after step 12), or within the end events; the replay compares exactly the events
    the log holds."""
    contents = read_log(short_log)
    ms = contents.messages
    rec_at = [i for i, (t, _, m) in enumerate(ms) if t == "/fggrl/step" and m["step"] in (11, 12, 40)]
    cuts = list(range(rec_at[0] + 1, rec_at[1] + 3)) + list(range(rec_at[2], len(ms) + 1))
    for n in cuts:
        report = replay_contents(prefix(contents, n))
        assert report.identical, (n, ms[n - 1][:2], report.divergence)
        assert report.events == compared(ms[:n])


def test_replay_of_an_interrupted_run_compares_up_to_the_halt(tmp_path, capsys, monkeypatch):
    """Ctrl-C in the middle of step 150: the log is complete, ends with the halt and an interrupted event."""
    from fggrl.backends.sim import SimBackend

    execute = SimBackend.execute

    def interrupted_at_150(self, it):
        if it.step == 150:
            raise KeyboardInterrupt
        return execute(self, it)

    monkeypatch.setattr(SimBackend, "execute", interrupted_at_150)
    log = tmp_path / "run.mcap"
    assert main(["run", "--seed", "3", "--out", str(log), "--no-plot"]) == 130
    monkeypatch.setattr(SimBackend, "execute", execute)
    contents = read_log(log)
    assert contents.complete and [m["event"] for t, _, m in contents.messages if t == "/fggrl/run"][-1] == \
        "interrupted"
    capsys.readouterr()
    assert main(["check", str(log)]) == 0
    assert main(["replay", str(log)]) == 0
    out = capsys.readouterr().out
    assert "replay identical" in out and "in 150 steps" in out and "after the halt" in out


def test_run_check_and_replay_count_the_same_events(tmp_path, capsys):
    """run counts every event it logs; check says how many of them it audits; replay how many it
    reproduces and which it leaves out: all three start from the same total."""
    log = tmp_path / "run.mcap"
    assert main(["run", "--seed", "3", "--steps", "30", "--out", str(log), "--no-plot"]) == 0
    n = len(read_log(log).messages)
    assert capsys.readouterr().out.splitlines()[0].endswith(f", {n:,} events")
    assert main(["check", str(log)]) == 0
    assert main(["replay", str(log)]) == 0
    out = capsys.readouterr().out
    assert f"checked {n:,} events" in out and f"of the log's {n:,};" in out and "/fggrl/run (2)" in out


def test_replay_catches_steps_missing_from_a_complete_log(short_log, tmp_path, capsys):
    c = read_log(short_log)
    keep = [(t, ns, m) for t, ns, m in c.messages if not (isinstance(m.get("step"), int) and m["step"] > 30)]
    short = tmp_path / "short.mcap"
    with LogWriter(short, metadata=dict(c.metadata)) as w:
        for t, ns, m in keep:
            w.write(t, m, ns)
    assert main(["replay", str(short)]) == 1
    assert "replay differs" in capsys.readouterr().out


def test_replay_needs_a_log_with_specs(tmp_path, capsys):
    from mcap.writer import Writer

    foreign = tmp_path / "foreign.mcap"
    with open(foreign, "wb") as f:
        w = Writer(f)
        w.start("other", "someone-else")
        w.finish()
    assert main(["replay", str(foreign)]) == 2  # another program's file: the user's input, refused
    err = capsys.readouterr().err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err
