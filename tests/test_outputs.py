"""fggrl.outputs: a file an output replaces is either as it was or whole, never half-written."""

import os
import stat

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fggrl.errors import UsageError
from fggrl.outputs import refuse_input_as_output, replacing, write_replacing


class Stop(Exception):
    pass


@settings(max_examples=60, deadline=None)
@given(chunks=st.lists(st.text(st.characters(blacklist_categories=("Cs",)), min_size=1, max_size=50), min_size=1,
                       max_size=8), fail_at=st.integers(0, 8))
def test_the_target_is_the_old_file_or_the_whole_new_one(tmp_path_factory, chunks, fail_at):
    folder = tmp_path_factory.mktemp("out")
    target = folder / "table.csv"
    target.write_text("old\n")
    try:
        with replacing(target, "w", newline="", encoding="utf-8") as f:
            for i, chunk in enumerate(chunks):
                if i == fail_at:
                    raise Stop
                f.write(chunk)
    except Stop:
        assert target.read_text() == "old\n"
    else:
        assert target.read_bytes().decode("utf-8") == "".join(chunks)
    assert [p.name for p in folder.iterdir()] == ["table.csv"]  # no temporary left either way


def test_a_new_file_gets_the_permissions_of_an_ordinary_open(tmp_path):
    with replacing(tmp_path / "new.txt") as f:
        f.write("x")
    with open(tmp_path / "plain.txt", "w") as f:
        f.write("x")
    assert stat.S_IMODE(os.stat(tmp_path / "new.txt").st_mode) == stat.S_IMODE(os.stat(tmp_path / "plain.txt").st_mode)


def test_a_replaced_file_keeps_its_permissions(tmp_path):
    target = tmp_path / "kept.txt"
    target.write_text("old")
    os.chmod(target, 0o640)
    with replacing(target) as f:
        f.write("new")
    assert target.read_text() == "new" and stat.S_IMODE(os.stat(target).st_mode) == 0o640


def test_through_a_symbolic_link_the_file_is_replaced_and_the_link_stays(tmp_path):
    real = tmp_path / "real.txt"
    real.write_text("old")
    link = tmp_path / "link.txt"
    link.symlink_to(real)
    with replacing(link) as f:
        f.write("new")
    assert link.is_symlink() and real.read_text() == "new"


def test_a_device_is_written_not_replaced():
    with replacing("/dev/null") as f:
        f.write("nothing")
    assert stat.S_ISCHR(os.stat("/dev/null").st_mode)


def test_write_replacing_keeps_the_suffix_and_cleans_up_on_failure(tmp_path):
    target = tmp_path / "plot.png"
    target.write_bytes(b"old")
    seen = []

    def fails(where):
        seen.append(where)
        where.write_bytes(b"half")
        raise Stop

    with pytest.raises(Stop):
        write_replacing(target, fails)
    assert seen[0].suffix == ".png" and seen[0].parent == tmp_path
    assert target.read_bytes() == b"old" and [p.name for p in tmp_path.iterdir()] == ["plot.png"]
    assert write_replacing(target, lambda where: where.write_bytes(b"new")) == 3 and target.read_bytes() == b"new"


def test_an_output_that_is_an_input_is_refused(tmp_path):
    log = tmp_path / "run.mcap"
    log.write_bytes(b"log")
    (tmp_path / "soft.mcap").symlink_to(log)
    os.link(log, tmp_path / "hard.mcap")
    for same in (log, tmp_path / "soft.mcap", tmp_path / "hard.mcap", tmp_path / "." / "run.mcap"):
        with pytest.raises(UsageError, match="is the input"):
            refuse_input_as_output(same, log)
    refuse_input_as_output(tmp_path / "other.csv", log)  # neither the input nor existing: fine
    assert log.read_bytes() == b"log"


def test_json_output_never_writes_negative_zero():
    import json

    from fggrl.outputs import no_negative_zero

    value = {"a": -0.0, "b": [round(-0.004, 2), (1.5, -0.0)], "c": {"d": -2.0, "e": 0, "f": "x"}, "g": None}
    text = json.dumps(no_negative_zero(value))
    assert "-0.0" not in text and json.loads(text) == {"a": 0.0, "b": [0.0, [1.5, 0.0]],
                                                       "c": {"d": -2.0, "e": 0, "f": "x"}, "g": None}
