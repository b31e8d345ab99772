"""The SSC-32 protocol, the virtual robot, and SerialBackend driving it over a real pseudo-terminal."""

import dataclasses
import io
import random
import re
import time

import pytest

from fggrl.backends.base import BackendFault, Iteration
from fggrl.backends.serial import TOPIC, SerialBackend
from fggrl.hardware import ssc32
from fggrl.hardware.poses import ground_target, pose_pulses, state_feet
from fggrl.hardware.virtual import Faults, VirtualRobotServer, VirtualSSC32
from fggrl.model.geometry import is_stable, state_margin
from fggrl.model.stepping import is_successor, successors
from fggrl.model.state import decode

DEFICIENT = (6,)
CANONICAL_MOVE = re.compile(rb"^(#\d{1,2}P\d{3,4})+T\d{1,5}\r$")
RELEASE = re.compile(rb"^(#\d{1,2}P0)+\r$")
QUERIES = {b"VER\r", b"Q\r", b"A B C D\r"}


class Wire:
    """The event sink: every byte exchange the backend reports."""

    def __init__(self):
        self.events = []

    def __call__(self, topic, msg):
        assert topic == TOPIC and set(msg) == {"time_ns", "direction", "data"}
        self.events.append(msg)

    def tx(self):
        return [m["data"].encode("latin-1") for m in self.events if m["direction"] == "tx"]


def stable(robot, legs):
    m = state_margin(robot, legs, deficient=DEFICIENT)
    return m is not None and is_stable(m, robot)


def assert_well_formed(hw, commands):
    limits = hw.limits
    for c in commands:
        if c in QUERIES:
            continue
        if RELEASE.match(c):
            assert set(ssc32.parse_command(c[:-1]).targets) == set(hw.channels)
            continue
        assert CANONICAL_MOVE.match(c), c
        move = ssc32.parse_command(c[:-1])
        for ch, (p, speed) in move.targets.items():
            assert limits[ch][0] <= p <= limits[ch][1] and speed is None, (ch, p)


@pytest.fixture
def rig(robot, hw):
    """A virtual robot with a dead rear-right leg on a pseudo-terminal, and a backend on its slave end."""
    board = VirtualSSC32(robot, hw, disabled_legs=DEFICIENT)
    server = VirtualRobotServer(board)
    url = server.start()
    wire = Wire()
    backend = SerialBackend(robot, hw, url, events=wire)
    yield board, backend, wire
    backend.close()
    server.stop()


# ----- protocol ----------------------------------------------------------------------------------

def test_group_move_encoding_and_limits():
    limits = {0: (600, 2400), 17: (600, 2400)}
    assert ssc32.group_move({17: 1500, 0: 2400}, 250, limits) == b"#0P2400#17P1500T250\r"
    for pulses, match in [({0: 2401}, "outside its limits"), ({0: 599}, "outside"), ({3: 1500}, "no pulse limits"),
                          ({32: 1500}, "0..31"), ({0: 1500.5}, "whole number")]:
        with pytest.raises(ssc32.ProtocolError, match=match):
            ssc32.group_move(pulses, 100, limits)
    with pytest.raises(ssc32.ProtocolError, match="move time"):
        ssc32.group_move({0: 1500}, 70000, limits)
    assert ssc32.release([2, 0, 1]) == b"#0P0#1P0#2P0\r"
    assert ssc32.read_inputs(("A", "B", "C", "D")) == b"A B C D\r"


def test_reply_parsers_reject_garbage():
    assert ssc32.parse_status(b".") is False and ssc32.parse_status(b"+") is True
    assert ssc32.parse_inputs(b"1011", 4) == "1011"
    assert ssc32.parse_version(b"SSC32-V2.50USB\r") == "SSC32-V2.50USB"
    for call in (lambda: ssc32.parse_status(b"\xfe"), lambda: ssc32.parse_status(b""),
                 lambda: ssc32.parse_inputs(b"10x1", 4), lambda: ssc32.parse_inputs(b"101", 4),
                 lambda: ssc32.parse_version(b"\xfe\xfe\r"), lambda: ssc32.parse_version(b"SSC32")):
        with pytest.raises(ssc32.ProtocolError):
            call()


# ----- the virtual board without I/O -------------------------------------------------------------

def test_virtual_board_protocol(robot, hw):
    board = VirtualSSC32(robot, hw, clock=lambda: 0.0)
    assert board.feed(b"VER\r", 0.0) == b"SSC32-V2.50USB\r"
    assert board.feed(b"A B C D\r", 0.0) == b"0000"  # servos off: lying on its (closed) switches
    assert board.feed(b"#0P1500#1P1500\r", 0.0) == b""  # first pulses: full speed
    assert board.feed(b"Q\r", 0.0) == b"."
    board.feed(b"#0P1700T1000\r", 1.0)
    assert board.feed(b"Q\r", 1.5) == b"+"
    assert board.feed(b"QP0\r", 1.5) == bytes([160])  # halfway, in tens of us
    assert board.feed(b"Q\r", 2.0) == b"."
    for junk in (b"#0P\r", b"#99P1500\r", b"#0P9000\r", b"HELLO\r", b"\xff\xfe\r", b"#0P1200T\r"):
        assert board.feed(junk, 3.0) == b""
    assert board.feed(b"QP0\r", 3.0) == bytes([170])  # none of them moved the servo
    assert board.feed(b"Q\r#0P1600T100\rQ\r", 4.0) == b".+"  # several commands in one chunk


def test_virtual_body_falls_at_rest_and_stands_up_when_stable(robot, hw):
    board = VirtualSSC32(robot, hw, disabled_legs=DEFICIENT)
    tip = hw.virtual.tip_ms / 1000

    def pose(legs, t, ms=100):
        board.feed(ssc32.group_move(pose_pulses(hw, state_feet(robot, hw, legs)), ms, hw.limits), t)

    pose((3, 3, 3, 3, 3, 3), 0.0)  # servos were off: instant
    assert board.feed(b"A\r", 0.01) == b"1" and board.stand_ups == 1
    pose((0, 3, 3, 3, 3, 3), 1.0)  # lift rear-left: nothing holds the rear (leg 6 is dead)
    assert board.feed(b"A\r", 1.05) == b"1"  # moving: carried through
    assert board.feed(b"A\r", 1.1 + tip * 0.5) == b"1"  # at rest, not yet tipped over
    assert board.feed(b"A B C D\r", 1.1 + tip * 1.5) == b"0000" and board.falls == 1
    pose((0, 0, 0, 0, 0, 0), 2.0)  # tuck: still on its belly
    assert board.feed(b"A\r", 3.0) == b"0"
    pose((3, 3, 3, 3, 3, 3), 4.0)
    assert board.feed(b"A\r", 4.05) == b"0"  # pushing up, not yet at rest
    assert board.feed(b"A\r", 4.2) == b"1" and board.stand_ups == 2


def test_disabled_leg_never_supports(robot, hw):
    board = VirtualSSC32(robot, hw, disabled_legs=(6,))
    pulses = pose_pulses(hw, state_feet(robot, hw, (3, 3, 3, 3, 3, 3)))
    assert len(board.body.grounded(pulses)) == 5
    assert VirtualSSC32(robot, hw).body.margin(pulses) == pytest.approx(
        state_margin(robot, (3, 3, 3, 3, 3, 3)), abs=0.05)


# ----- SerialBackend against the virtual robot over a pseudo-terminal ----------------------------

def test_five_legged_walk_falls_match_the_geometry(robot, hw, rig):
    board, backend, wire = rig
    gait = [(0, 5, 0, 3, 5, 0), (4, 0, 2, 4, 0, 0), (5, 0, 3, 0, 4, 0)]  # Fig. 7, leg 6 commanded 0
    assert backend.connect() == "SSC32-V2.50USB"
    backend.start((4, 3, 0, 4, 0, 0))
    assert backend.standing
    plan = [((4, 3, 0, 4, 0, 0), (5, 4, 0, 5, 2, 0))]  # the brief's pair: margins 2 -> 5.5
    plan += list(zip(gait + gait, (gait + gait)[1:] + gait[:1]))
    checked = 0
    for before, after in plan:
        if checked == 1:
            backend.stand_up(before)
        assert is_successor(before, after, 1, robot.landing_rule)
        out = backend.execute(Iteration(checked, 1, before, after, 1, robot.landing_rule))
        assert out.fell is False and out.detail["phase"] is None and stable(robot, after)
        assert out.phase_margins["retract"] == state_margin(robot, after)
        checked += 1
    assert board.falls == 0
    assert_well_formed(hw, wire.tx())


def test_random_iterations_fall_exactly_when_unstable(robot, hw, rig):
    board, backend, wire = rig
    rng = random.Random(7)
    state = (0, 5, 0, 3, 5, 0)
    backend.start(state)
    falls = wins = step = 0
    while step < 16:
        cands = [decode(c) for c in successors(state, 1, robot.landing_rule)]
        ok = [q for q in cands if stable(robot, q) and any(stable(robot, decode(c))
                                                           for c in successors(q, 1, robot.landing_rule))]
        bad = [q for q in cands if not stable(robot, q)]
        after = rng.choice(bad if step % 2 == 1 else ok)
        out = backend.execute(Iteration(step, 1, state, after, 1, robot.landing_rule))
        assert out.fell == (not stable(robot, after)), (state, after, out)
        if out.fell:
            assert out.detail["phase"] == "retract" and hw.switches.closed_level in out.detail["inputs"]
            falls += 1
            backend.stand_up(state)
            assert backend.standing
        else:
            wins += 1
            state = after
        step += 1
    assert falls >= 6 and wins >= 6 and board.falls == falls
    assert_well_formed(hw, wire.tx())


def test_every_byte_goes_to_the_event_sink(robot, hw, rig):
    board, backend, wire = rig
    backend.start((3, 3, 3, 3, 3, 3))
    sent = b"".join(wire.tx())
    assert sent == b"".join(line + b"\r" for line in board.received)
    rx = "".join(m["data"] for m in wire.events if m["direction"] == "rx")
    assert rx.startswith("SSC32-V2.50USB\r") and set(rx[len("SSC32-V2.50USB\r"):]) <= set(".+01")
    assert backend.bytes["tx"] == len(sent)


@pytest.mark.parametrize("fault, expect, released", [
    (Faults(silent_after=14), "no answer to Q within 150 ms", True),
    (Faults(garbage_after=14), "garbage in the reply", True),
    (Faults(disconnect_after=14), "serial link lost", False),
    (Faults(silent_after=0), "no answer to VER within 300 ms", True),
])
def test_faults_raise_one_line_and_stop_safely(robot, hw, rig, fault, expect, released):
    board, backend, wire = rig
    board.faults = fault
    with pytest.raises(BackendFault) as exc:
        backend.start((3, 3, 3, 3, 3, 3))
        for _ in range(10):
            backend.execute(Iteration(0, 1, (3, 3, 3, 3, 3, 3), (4, 4, 4, 4, 4, 4), 1, robot.landing_rule))
            backend.stand_up((3, 3, 3, 3, 3, 3))
    msg = str(exc.value)
    assert expect in msg and "\n" not in msg and msg.startswith(f"serial robot {backend.url}: ")
    tx = wire.tx()
    assert_well_formed(hw, tx)
    assert (RELEASE.match(tx[-1]) is not None) == released
    if released:
        assert "servos released" in msg
    if fault.garbage_after is not None:  # the board still acts on what it gets: servos off now
        deadline = time.monotonic() + 30  # (a wait, not a limit: a loaded machine takes its time)
        while board.state()["off"] != list(range(32)) and time.monotonic() < deadline:
            time.sleep(0.01)
        assert board.state()["off"] == list(range(32))
    if fault.disconnect_after is not None:
        assert "link gone" in msg


def test_hold_on_fault_stops_sending(robot, hw):
    hold = dataclasses.replace(hw, on_fault="hold")
    board = VirtualSSC32(robot, hold, faults=Faults(garbage_after=1))
    with VirtualRobotServer(board) as server:
        wire = Wire()
        backend = SerialBackend(robot, hold, server.url, events=wire)
        with pytest.raises(BackendFault, match="stopped sending, servos hold"):
            backend.start((3, 3, 3, 3, 3, 3))
        assert not any(RELEASE.match(c) for c in wire.tx())
        backend.close()


def test_port_that_cannot_be_opened(robot, hw):
    backend = SerialBackend(robot, hw, "/dev/does-not-exist-fggrl")
    with pytest.raises(BackendFault) as exc:
        backend.start((3, 3, 3, 3, 3, 3))
    assert "cannot open the port" in str(exc.value) and "\n" not in str(exc.value)


def test_tcp_transport(robot, hw):
    board = VirtualSSC32(robot, hw)
    with VirtualRobotServer(board, tcp_port=0) as server:
        assert server.url.startswith("socket://127.0.0.1:")
        backend = SerialBackend(robot, hw, server.url)
        backend.start((1, 1, 1, 1, 1, 1))
        out = backend.execute(Iteration(1, 1, (1, 1, 1, 1, 1, 1), (2, 2, 2, 2, 2, 2), 1, robot.landing_rule))
        assert backend.standing and not out.fell
        backend.stop("end")
        backend.close()
    assert pose_pulses(hw, {1: ground_target(robot, hw, 1, 2)}).items() <= {
        ch: round(p) for ch, p in board.pulses().items()}.items()


def test_dry_run_prints_the_command_stream(robot, hw):
    out = io.StringIO()
    backend = SerialBackend(robot, hw, dry_run=True, out=out)
    backend.start((2, 2, 2, 2, 2, 2))
    o = backend.execute(Iteration(1, 1, (2, 2, 2, 2, 2, 2), (0, 3, 0, 3, 0, 3), 1, robot.landing_rule))
    lines = out.getvalue().splitlines()
    assert lines[0] == "VER" and not o.fell
    assert_well_formed(hw, [ln.encode("ascii") + b"\r" for ln in lines])
    assert sum(1 for ln in lines if ln.startswith("#")) == len(hw.stand_up) + 2  # stand-up poses, lift, retract


# ----- a body that never rises (switches stuck closed) -------------------------------------------

def test_a_body_that_does_not_rise_after_standing_up_is_a_fault(robot, hw, rig):
    board, backend, wire = rig
    board.faults = Faults(switches="closed")
    with pytest.raises(BackendFault) as exc:
        backend.start((1, 1, 1, 1, 1, 1))
    msg = str(exc.value)
    assert "the body did not rise after standing up at [1 1 1 1 1 1]" in msg and "read 0000" in msg
    assert "\n" not in msg and "servos released" in msg  # on_fault = "release"
    assert RELEASE.match(wire.tx()[-1]) and not backend.standing


def test_switches_stuck_open_hide_a_fall(robot, hw, rig):
    board, backend, wire = rig
    board.faults = Faults(switches="open")
    backend.start((0, 5, 0, 3, 5, 0))
    out = backend.execute(Iteration(1, 1, (0, 5, 0, 3, 5, 0), (1, 0, 4, 0, 0, 0), 1, robot.landing_rule))
    assert board.falls == 1 and not out.fell  # the body fell, the switches never said so


def test_faults_refuse_an_unknown_switch_level():
    with pytest.raises(ValueError, match="Faults.switches"):
        Faults(switches="half")
