"""Damaged logs: each gets a one-line diagnosis; what can be recovered is checked and described."""

import pytest

from fggrl.cli import main


@pytest.fixture(scope="module")
def good_log(chunked_log):
    """A Table 1 log whose chunks are closed by size only: each cut below recovers the same prefix every time."""
    return chunked_log


def run(capsys, *argv):
    code = main(list(argv))
    out = capsys.readouterr()
    assert "Traceback" not in out.out + out.err
    return code, out.out, out.err


@pytest.mark.parametrize("fraction", [0.2, 0.5, 0.9, 0.999])
def test_truncated_log_check_and_info_work_on_the_recovered_prefix(good_log, tmp_path, capsys, fraction):
    data = good_log.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: int(len(data) * fraction)])
    code, out, _ = run(capsys, "check", str(cut))
    assert code == 0 and ("recovered" in out or "truncated" in out) and "all rules hold" in out
    code, out, _ = run(capsys, "log", "info", str(cut))
    assert code == 0 and "INCOMPLETE" in out


def test_flipped_bytes_are_located_and_the_rest_recovered(good_log, tmp_path, capsys):
    data = bytearray(good_log.read_bytes())
    at = len(data) // 2
    data[at] ^= 0xFF
    data[at + 1] ^= 0x55
    bad = tmp_path / "flipped.mcap"
    bad.write_bytes(bytes(data))
    code, out, err = run(capsys, "check", str(bad))
    # a closed log with a damaged chunk inside is a failure, named where it stands; the audit reads on after it
    assert code == 1 and "readable: a record cannot be read: the CHUNK record at byte" in out
    assert "1 damaged record skipped, reading went on" in out
    assert f"in {500 - 1} steps" in out or "in 499 steps" in out or "in 498 steps" in out


@pytest.mark.parametrize("content,expect", [(b"", "empty"), (b"hello, not a log\n" * 10, "not an MCAP file")])
def test_files_that_are_not_logs(tmp_path, capsys, content, expect):
    bad = tmp_path / "bad.mcap"
    bad.write_bytes(content)
    for argv in (["check", str(bad)], ["log", "info", str(bad)], ["replay", str(bad)]):
        code, out, err = run(capsys, *argv)
        assert code == 2 and expect in err and len(err.strip().splitlines()) == 1  # the input, not a verdict


def test_an_mcap_file_from_another_program(tmp_path, capsys):
    from mcap.writer import Writer

    other = tmp_path / "other.mcap"
    with open(other, "wb") as f:
        w = Writer(f)
        w.start("ros2", "rosbag2")
        sid = w.register_schema("std_msgs/String", "ros2msg", b"string data")
        cid = w.register_channel("/chatter", "cdr", sid)
        w.add_message(cid, 1, b"\x00\x01", 1)
        w.finish()
    code, out, err = run(capsys, "check", str(other))
    assert code == 2 and len(err.strip().splitlines()) == 1 and "fggrl" in err


def test_a_missing_log(tmp_path, capsys):
    code, _, err = run(capsys, "check", str(tmp_path / "nope.mcap"))
    assert code == 2 and "no such file" in err
