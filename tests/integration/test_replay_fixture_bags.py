"""we_filter_replay over the generated fixture bags, checked message by message against the core
filters (``we_filter.factory.make_filter``) stepped directly on the recorded inputs; and the
bag files read back by the MCAP library's own reader (the CRCs that ``BagWriter``, through the
same library, writes as it writes), and files the library writes with other settings (chunk
sizes, zstd and lz4) replayed to the same output.

The bags are generated into a temporary directory by ``tests/fixtures/make_fixture_bags.py``
(deterministic, seeded), not committed: they are regenerated in well under a second.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap.records import Chunk, DataEnd, Footer
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer
from we_bags.bag_integrity import scan_mcap
from we_bags.bag_io import (
    DIAGNOSTIC_ARRAY,
    FLOAT64,
    FLOAT64_MULTI_ARRAY,
    TWIST,
    TWIST_STAMPED,
    read_bag,
)
from we_bags.replay import main
from we_filter.factory import make_filter
from we_filter.messages import twist_from_msg, twist_from_twist_stamped
from we_filter.stamped import NS_PER_S, stamp_to_ns

_GENERATOR = Path(__file__).resolve().parents[1] / "fixtures" / "make_fixture_bags.py"
_spec = importlib.util.spec_from_file_location("make_fixture_bags", _GENERATOR)
fixtures = importlib.util.module_from_spec(_spec)
sys.modules.setdefault(_spec.name, fixtures)  # dataclasses look their module up there
_spec.loader.exec_module(fixtures)

NS = "/teleop"
INPUTS = {
    f"{NS}/human_twist": (TWIST_STAMPED, TWIST),
    f"{NS}/robot_twist": TWIST_STAMPED,
    f"{NS}/human_gripper": FLOAT64,
    f"{NS}/robot_gripper": FLOAT64,
}
OUTPUTS = {
    f"{NS}/filtered_twist": TWIST_STAMPED,
    f"{NS}/filtered_gripper": FLOAT64,
    f"{NS}/filter_debug": FLOAT64_MULTI_ARRAY,
    "/diagnostics": DIAGNOSTIC_ARRAY,
}
# Limits wide enough, and the rate limiter off, so that nothing hides the filter's own output (the
# fixtures move below 0.3 m/s and 0.5 rad/s; the limits are the top of the parameters' ranges, and
# the tests check that the clamp never acted); the frame explicit (the default frame_id is empty:
# the first frame seen).
WIDE = ["-p", "max_linear:=3.0", "-p", "max_angular:=6.0", "-p", "max_gripper:=1.0",
        "-p", "max_linear_accel:=0.0", "-p", "max_angular_accel:=0.0",
        "-p", "frame_id:=panda_link0"]  # fmt: skip
TIMEOUT_NS = NS_PER_S // 5  # human_timeout_s default 0.2
# Continuous output (issue 18): after max_output_gap_s (default 0.05 s) without an output the
# command is repeated, freshly stamped; the final zero of a stop goes out on three consecutive
# ticks of the 10 ms watchdog (the first of them the stop's own zero), then the channel is silent.
GAP_NS = NS_PER_S // 20
TICK_NS = NS_PER_S // 100
FINAL_ZEROS = 3
NOMINAL = [f for f in fixtures.FIXTURES if f.name in ("nominal_mcap", "nominal_sqlite3")]
ACCEPTED = [f for f in fixtures.FIXTURES if not f.refused]


@pytest.fixture(scope="module")
def bags(tmp_path_factory):
    return fixtures.make_fixture_bags(tmp_path_factory.mktemp("fixtures"))


def ros_params(fixture, mode):
    args = ["--ros-args", "-p", f"mode:={mode}", *WIDE]
    for name, value in fixture.parameters.items():
        args += ["-p", f"{name}:={str(value).lower() if isinstance(value, bool) else value}"]
    return args


def run(bag, out, args):
    code = main([str(bag), str(out), *args])
    assert code == 0
    return list(read_bag(out, OUTPUTS))


class _Channel:
    """Reference for one channel: the core filter, the latest robot input, the dead-man."""

    def __init__(self, mode, dof, zero):
        self.filter = make_filter(mode, dof=dof)
        self.zero = zero
        self.robot = self.robot_time = None
        self.last_human_stamp = self.human_time = None
        self.active = False

    def deadman(self, outputs, until):
        """The zero the watchdog sends once the human input is TIMEOUT_NS old (before ``until``);
        after a stop's zero (a stale robot input) the dead-man commits without another zero."""
        if self.active and until - self.human_time >= TIMEOUT_NS:
            if outputs and outputs[-1][2] == "step":
                outputs.append((self.human_time + TIMEOUT_NS, self.zero, "stop"))
            self.filter.reset()
            self.active = False

    def robot_stop(self, outputs, until):
        """The zero the watchdog sends once the robot input is TIMEOUT_NS old while the channel
        follows (before ``until``, and not after the dead-man's): no repeat goes past it."""
        if (
            self.active
            and outputs
            and outputs[-1][2] == "step"
            and self.robot_time <= self.human_time
            and until - self.robot_time >= TIMEOUT_NS
        ):
            outputs.append((self.robot_time + TIMEOUT_NS, self.zero, "stop"))
            self.filter.reset()


def expected_outputs(bag, mode):
    """The outputs that answer an input, from the core filters stepped on the recorded inputs:
    ``(time, command, kind)`` per channel, kind ``"step"`` (a filter step) or ``"stop"`` (a
    stop's zero); and the debug records.

    One filter step per human input with the latest robot input (twist and gripper separately);
    zero (and a filter reset) when the robot input is TIMEOUT_NS old, at a human input or, while
    the channel follows, at the robot's deadline itself; a human input that is not
    finite, in another frame or out of order is skipped; the dead-man zero TIMEOUT_NS after the
    last human input of a burst. The repeats and final zeros between them are
    :func:`check_channel`'s. c0 (Eq. 6) is the command sent: with the clamp and the limiter
    inactive (the tests check the counters) a step sends the filter's own output and a repeat
    the same again, and every stop resets the filter, so the core filter's own c0 is the
    command sent.
    """
    twist, grip = _Channel(mode, 6, np.zeros(6)), _Channel(mode, 1, 0.0)
    twists, grips, debug = [], [], []
    for rec in read_bag(bag, INPUTS):
        t = rec.log_time_ns
        for channel, outputs in ((twist, twists), (grip, grips)):
            channel.robot_stop(outputs, t)
            channel.deadman(outputs, t)
        if rec.topic.endswith("robot_twist"):
            plain = twist_from_twist_stamped(rec.msg)
            twist.robot, twist.robot_time = plain.twist, min(plain.stamp_ns, t)
        elif rec.topic.endswith("robot_gripper"):
            grip.robot, grip.robot_time = np.array([rec.msg.data]), t
        elif rec.topic.endswith("human_twist"):
            plain = (
                twist_from_msg(rec.msg, t, "panda_link0")
                if rec.msgtype == TWIST
                else twist_from_twist_stamped(rec.msg)
            )
            if (
                not np.isfinite(plain.twist).all()
                or plain.frame_id != "panda_link0"
                or (twist.last_human_stamp is not None and plain.stamp_ns < twist.last_human_stamp)
            ):
                continue
            twist.last_human_stamp, twist.human_time = plain.stamp_ns, min(plain.stamp_ns, t)
            twist.active = True
            if t - twist.robot_time >= TIMEOUT_NS:
                twist.filter.reset()
                twists.append((t, np.zeros(6), "stop"))
                continue
            res = twist.filter.step(plain.twist, twist.robot)
            twists.append((t, res.u_con, "step"))
            debug.append((t, "vx,vy,vz,wx,wy,wz", res))
        else:
            grip.last_human_stamp = grip.human_time = t
            grip.active = True
            if t - grip.robot_time >= TIMEOUT_NS:
                grip.filter.reset()
                grips.append((t, np.zeros(1), "stop"))
                continue
            res = grip.filter.step([rec.msg.data], grip.robot)
            grips.append((t, res.u_con, "step"))
            debug.append((t, "g", res))
    end = 2**62
    for channel, outputs in ((twist, twists), (grip, grips)):
        channel.robot_stop(outputs, end)
        channel.deadman(outputs, end)
    return twists, grips, debug


def check_channel(outputs, answers):
    """``outputs`` (``(log time, command)``, in order) are ``answers`` (:func:`expected_outputs`)
    with, between an answer and the next one, what continuous output adds: after a filter step
    the same command repeated every GAP_NS from the previous output while the next answer has
    not come; after a stop's zero FINAL_ZEROS - 1 more zeros, each on a watchdog tick (at least
    half a tick, at most a tick after the previous output), then silence. Returns how many
    repeats and final zeros it found."""
    added = {"repeat": 0, "zero": 0}
    k = 0
    for i, (t, command, kind) in enumerate(answers):
        until = answers[i + 1][0] if i + 1 < len(answers) else None
        assert k < len(outputs), f"the answer at {t} is missing"
        assert outputs[k][0] == t, f"output {k}: expected the answer at {t}"
        np.testing.assert_array_equal(outputs[k][1], command)
        k += 1
        if kind == "step":
            while until is not None and outputs[k - 1][0] + GAP_NS < until:
                assert k < len(outputs), f"a repeat after {outputs[k - 1][0]} is missing"
                assert outputs[k][0] == outputs[k - 1][0] + GAP_NS  # a repeat, on time
                np.testing.assert_array_equal(outputs[k][1], command)  # of the command sent
                k, added["repeat"] = k + 1, added["repeat"] + 1
        else:
            for _ in range(FINAL_ZEROS - 1):
                assert k < len(outputs), f"a final zero after the stop at {t} is missing"
                dt = outputs[k][0] - outputs[k - 1][0]
                assert TICK_NS // 2 <= dt <= TICK_NS  # the next tick
                assert until is None or outputs[k][0] < until
                assert not np.any(outputs[k][1])
                k, added["zero"] = k + 1, added["zero"] + 1
    assert k == len(outputs)  # then silent
    return added


@pytest.mark.parametrize("mode", ["we", "mda", "ocip_robot", "passthrough"])
@pytest.mark.parametrize("fixture", ACCEPTED, ids=lambda f: f.name)
def test_every_output_message_matches_the_core_filter(bags, tmp_path, capsys, fixture, mode):
    got = run(bags[fixture.name], tmp_path / "out", ros_params(fixture, mode))
    counters = capsys.readouterr().out.rpartition("safety counters: ")[2]
    assert "'clamped'" not in counters  # WIDE: nothing hides the filter's output
    assert "'rate_limited'" not in counters
    twists, grips, debug = expected_outputs(bags[fixture.name], mode)

    out_twists = [r for r in got if r.topic.endswith("filtered_twist")]
    for rec in out_twists:
        plain = twist_from_twist_stamped(rec.msg)
        assert plain.stamp_ns == rec.log_time_ns  # a fresh stamp from the (recorded) clock
        assert plain.frame_id == "panda_link0"
    check_channel(
        [(r.log_time_ns, twist_from_twist_stamped(r.msg).twist) for r in out_twists], twists
    )

    out_grips = [r for r in got if r.topic.endswith("filtered_gripper")]
    check_channel([(r.log_time_ns, np.array([r.msg.data])) for r in out_grips], grips)

    out_debug = [r for r in got if r.topic.endswith("filter_debug")]
    assert len(out_debug) == len(debug)
    for rec, (t, labels, res) in zip(out_debug, debug, strict=True):
        assert rec.log_time_ns == t
        assert rec.msg.layout.dim[1].label == labels
        rows = np.asarray(rec.msg.data).reshape(4, -1)
        np.testing.assert_array_equal(rows[0], res.e_r)
        np.testing.assert_array_equal(rows[1], res.e_c)
        np.testing.assert_array_equal(rows[2], res.effort)
        np.testing.assert_array_equal(rows[3], res.accepted.astype(float))


def test_diagnostics_report_both_acceptance_metrics_of_the_recording(bags, tmp_path):
    got = run(bags["nominal_mcap"], tmp_path / "out", ros_params(NOMINAL[0], "mda"))
    diags = [r for r in got if r.topic == "/diagnostics"]
    records = list(read_bag(bags["nominal_mcap"], INPUTS))
    start = records[0].log_time_ns
    assert [r.log_time_ns - start for r in diags] == [k * NS_PER_S for k in range(1, 5)]
    values = {kv.key: kv.value for kv in diags[0].msg.status[0].values}
    _, _, debug = expected_outputs(bags["nominal_mcap"], "mda")
    steps = [(t, lbl, res) for t, lbl, res in debug if t <= start + NS_PER_S]
    window = [res.accepted for t, lbl, res in steps if lbl != "g"][-100:]
    expected = np.mean(np.array(window, dtype=float))
    assert float(values["per_dof_acceptance_eq5"]) == pytest.approx(expected, rel=1e-5)
    # Eq. 8: each twist step's u_H·u_con plus the latest gripper step's (none held here).
    human = {(r.topic.rsplit("/", 1)[-1], r.log_time_ns): r.msg for r in records}
    products, gripper = [], 0.0
    for t, lbl, res in steps:
        if lbl == "g":
            gripper = human["human_gripper", t].data * res.u_con[0]
        else:
            u_h = twist_from_twist_stamped(human["human_twist", t]).twist
            products.append((float(np.dot(u_h, res.u_con)), gripper))
    twist, grip = np.array(products[-100:]).T
    expected_eq8 = np.mean(twist + grip > 0.0)
    assert float(values["action_acceptance_eq8"]) == pytest.approx(expected_eq8, rel=1e-5)
    assert float(values["twist_acceptance_eq8"]) == pytest.approx(np.mean(twist > 0.0), rel=1e-5)
    assert stamp_to_ns(diags[0].msg.header.stamp) == start + NS_PER_S


def test_faults_bag_drops_stops_and_resumes_where_the_faults_are(bags, tmp_path, capsys):
    got = run(bags["faults"], tmp_path / "out", ros_params(ACCEPTED[0], "we"))
    summary = capsys.readouterr().out
    assert "'dropped_nonfinite': 1" in summary
    assert "'dropped_out_of_order': 1" in summary
    assert "'frame_refused': 1" in summary
    t0 = fixtures.T0_NS
    twists = [
        ((r.log_time_ns - t0) / NS_PER_S, twist_from_twist_stamped(r.msg).twist)
        for r in got
        if r.topic.endswith("filtered_twist")
    ]
    gap_start, gap_end = fixtures.FAULT_ROBOT_GAP_S
    in_robot_gap = [u for t, u in twists if gap_start + 0.21 < t < gap_end]
    assert in_robot_gap
    assert all(not u.any() for u in in_robot_gap)  # stale robot: zero, never the human command
    pause_start, pause_end = fixtures.FAULT_HUMAN_GAP_S
    during_pause = [(t, u) for t, u in twists if pause_start < t < pause_end]
    # The last command repeated every max_output_gap_s until the dead-man's deadline (the last
    # human stamp + human_timeout_s), then its zero on FINAL_ZEROS consecutive ticks, then the
    # node holds: nothing more.
    last_human = [
        r for r in read_bag(bags["faults"], INPUTS)
        if r.topic.endswith("human_twist") and r.log_time_ns < t0 + pause_start * NS_PER_S
    ][-1]  # fmt: skip
    human_time = min(stamp_to_ns(last_human.msg.header.stamp), last_human.log_time_ns)
    deadline = (human_time + TIMEOUT_NS - t0) / NS_PER_S
    last_t, last_u = [(t, u) for t, u in twists if t < pause_start][-1]
    assert last_t == (last_human.log_time_ns - t0) / NS_PER_S  # the last human step's command
    gap = GAP_NS / NS_PER_S
    expected_times = [last_t + k * gap for k in range(1, 10) if last_t + k * gap < deadline]
    assert len(expected_times) == 3  # 0.2 s to the deadline, less a latency of under 0.05 s
    repeats = [(t, u) for t, u in during_pause if t < deadline]
    assert [t for t, _u in repeats] == pytest.approx(expected_times, abs=1e-9)
    assert all(np.array_equal(u, last_u) for _t, u in repeats)
    zeros = during_pause[len(repeats) :]
    assert len(zeros) == FINAL_ZEROS
    assert zeros[0][0] == pytest.approx(deadline, abs=1e-9)
    assert all(not u.any() for _t, u in zeros)
    after = [u for t, u in twists if pause_end + 0.05 < t < pause_end + 0.5]
    assert after
    assert all(u.any() for u in after)  # resumed filtering


@pytest.mark.parametrize("name", ["wrong_type", "missing_robot"])
def test_refused_bags_exit_non_zero_without_an_output_bag(bags, tmp_path, capsys, name):
    assert main([str(bags[name]), str(tmp_path / "out")]) == 1
    err = capsys.readouterr().err
    assert "robot_twist" in err
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("fixture", ACCEPTED, ids=lambda f: f.name)
def test_two_replays_give_identical_bags(bags, tmp_path, fixture):
    for run_dir in ("a", "b"):
        (tmp_path / run_dir).mkdir()
        run(bags[fixture.name], tmp_path / run_dir / "out", ros_params(fixture, "we"))
    for name in ("out.mcap", "metadata.yaml"):
        first = (tmp_path / "a" / "out" / name).read_bytes()
        assert first == (tmp_path / "b" / "out" / name).read_bytes()


def test_fixture_generator_is_deterministic(tmp_path):
    a = fixtures.make_fixture_bags(tmp_path / "a")
    b = fixtures.make_fixture_bags(tmp_path / "b")
    for name in a:
        files_a = sorted(p.name for p in a[name].iterdir())
        assert files_a == sorted(p.name for p in b[name].iterdir())
        for f in files_a:
            assert (a[name] / f).read_bytes() == (b[name] / f).read_bytes(), f"{name}/{f}"


# ---------------------------------------------------------------- the mcap library's own reader

MCAP_FIXTURES = [f for f in ACCEPTED if f.storage == "mcap"]


@pytest.mark.parametrize("fixture", MCAP_FIXTURES, ids=lambda f: f.name)
def test_the_crcs_bagwriter_writes_are_those_the_mcap_library_validates(bags, fixture):
    path = next(bags[fixture.name].glob("*.mcap"))
    with path.open("rb") as f:
        records = list(StreamReader(f, validate_crcs=True, emit_chunks=True).records)
    chunks = [r for r in records if isinstance(r, Chunk)]
    assert chunks
    assert all(c.uncompressed_crc != 0 for c in chunks)  # validated by the library
    (data_end,) = (r for r in records if isinstance(r, DataEnd))
    assert data_end.data_section_crc != 0  # validated by the library
    (footer,) = (r for r in records if isinstance(r, Footer))
    assert footer.summary_crc != 0


def rewrite_with_the_mcap_library(bag, out, compression):
    """The same rosbag2 bag, its mcap file rewritten by the mcap library: statistics, all CRCs."""
    out.mkdir()
    (out / "metadata.yaml").write_bytes((bag / "metadata.yaml").read_bytes())
    src = next(bag.glob("*.mcap"))
    with src.open("rb") as f_in, (out / src.name).open("wb") as f_out:
        reader = make_reader(f_in)
        writer = Writer(f_out, chunk_size=4096, compression=compression, enable_data_crcs=True)
        writer.start(profile="ros2", library="mcap-python")
        summary = reader.get_summary()
        schema_ids = {
            sid: writer.register_schema(s.name, s.encoding, s.data)
            for sid, s in summary.schemas.items()
        }
        channel_ids = {
            cid: writer.register_channel(c.topic, c.message_encoding, schema_ids[c.schema_id],
                                         c.metadata)
            for cid, c in summary.channels.items()
        }  # fmt: skip
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            writer.add_message(
                channel_ids[channel.id], message.log_time, message.data, message.publish_time
            )
        writer.finish()
    return out


@pytest.mark.parametrize(
    "compression", [CompressionType.NONE, CompressionType.ZSTD, CompressionType.LZ4], ids=str
)
def test_a_bag_rewritten_by_the_mcap_library_verifies_and_replays_identically(
    bags, tmp_path, capsys, compression
):
    bag = rewrite_with_the_mcap_library(bags["nominal_mcap"], tmp_path / "lib", compression)
    scan = scan_mcap(next(bag.glob("*.mcap")))
    assert "counts of the statistics record" in scan.verified
    assert {"data section CRC", "summary CRC"} <= set(scan.verified)
    assert scan.unverified == ()
    args = ros_params(NOMINAL[0], "we")
    for run_dir in ("a", "b"):
        (tmp_path / run_dir).mkdir()
    run(bags["nominal_mcap"], tmp_path / "a" / "out", args)
    run(bag, tmp_path / "b" / "out", args)
    assert "counts of the statistics record" in capsys.readouterr().out
    for name in ("out.mcap", "metadata.yaml"):
        got = (tmp_path / "b" / "out" / name).read_bytes()
        assert got == (tmp_path / "a" / "out" / name).read_bytes()


def test_a_flipped_byte_in_a_file_of_the_mcap_library_is_refused(bags, tmp_path, capsys):
    bag = rewrite_with_the_mcap_library(
        bags["nominal_mcap"], tmp_path / "lib", CompressionType.NONE
    )
    path = next(bag.glob("*.mcap"))
    data = bytearray(path.read_bytes())
    data[len(data) // 2] ^= 0xFF
    path.write_bytes(bytes(data))
    assert main([str(bag), str(tmp_path / "out")]) == 1
    assert "is corrupt" in capsys.readouterr().err
    assert not (tmp_path / "out").exists()
