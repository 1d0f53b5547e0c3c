"""we_filter_node on real rclpy (the fixtures of we_common.testing).

The node runs on simulated time driven by the ``sim_clock`` fixture, so timeouts are exact and no
assertion depends on wall-clock speed.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np
import pytest
from builtin_interfaces.msg import Time
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Twist, TwistStamped
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.parameter import Parameter
from std_msgs.msg import Bool, Float64, Float64MultiArray
from std_srvs.srv import SetBool, Trigger
from we_filter.errors import WEFilterError
from we_filter.factory import make_filter
from we_filter.we_filter_node import WEFilterNode, main

T0 = 100.0  # s of simulated time at the start of each test
FRAME = "panda_link0"
H = [0.1, -0.05, 0.02, 0.2, -0.1, 0.05]
R = [0.08, 0.04, 0.02, 0.1, 0.1, -0.05]
# Tests written before the output limiter keep it off where it would change their assertions.
LIMITER_OFF = {"max_linear_accel": 0.0, "max_angular_accel": 0.0}


def stamp(seconds: float) -> Time:
    ns = round(seconds * 1e9)
    return Time(sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def twist_stamped(seconds: float, vec, frame: str = FRAME) -> TwistStamped:
    msg = TwistStamped()
    msg.header.stamp = stamp(seconds)
    msg.header.frame_id = frame
    fill_twist(msg.twist, vec)
    return msg


def fill_twist(twist: Twist, vec) -> Twist:
    (twist.linear.x, twist.linear.y, twist.linear.z) = (float(v) for v in vec[:3])
    (twist.angular.x, twist.angular.y, twist.angular.z) = (float(v) for v in vec[3:])
    return twist


def as_vec(msg: TwistStamped) -> list[float]:
    t = msg.twist
    return [t.linear.x, t.linear.y, t.linear.z, t.angular.x, t.angular.y, t.angular.z]


def to_ns(t: Time) -> int:
    return t.sec * 1_000_000_000 + t.nanosec


@dataclass
class Rig:
    node: WEFilterNode
    pubs: dict
    spin_until: object
    sim_clock: object
    probe: object = None
    now: float = T0  # s, the simulated time last set
    twists: list = field(default_factory=list)
    grippers: list = field(default_factory=list)
    debug: list = field(default_factory=list)
    diagnostics: list = field(default_factory=list)

    def send(self, topic: str, msg) -> None:
        self.pubs[topic].publish(msg)

    def human(self, vec=H, at: float | None = None, frame: str = FRAME) -> None:
        t = self.now if at is None else at
        self.send("human_twist", twist_stamped(t, vec, frame))

    def robot(self, vec=R, at: float | None = None, frame: str = FRAME) -> None:
        t = self.now if at is None else at
        self.send("robot_twist", twist_stamped(t, vec, frame))

    def advance(self, seconds: float) -> None:
        self.now += seconds
        assert self.sim_clock.set(self.now)

    def wait_twists(self, n: int) -> list[list[float]]:
        assert self.spin_until(lambda: len(self.twists) >= n), f"{len(self.twists)} of {n} twists"
        return [as_vec(m) for m in self.twists]

    def settle(self) -> None:
        """Spin until nothing more arrives (bounded by iterations, not time)."""
        self.spin_until(lambda: False, timeout_sec=0.3, max_iterations=30)


@pytest.fixture
def rig(make_node, sim_clock, spin_until):
    sim = [Parameter("use_sim_time", value=True)]

    def build(*, human_type=TwistStamped, **params) -> Rig:
        sim_clock.set(T0)
        overrides = sim + [Parameter(k, value=v) for k, v in params.items()]
        node = make_node(WEFilterNode, namespace="/teleop", parameter_overrides=overrides)
        probe = make_node("probe", namespace="/teleop", parameter_overrides=sim)
        types = {
            "human_twist": human_type,
            "robot_twist": TwistStamped,
            "human_gripper": Float64,
            "robot_gripper": Float64,
            "hand_tracked": Bool,
        }
        pubs = {name: probe.create_publisher(t, name, 10) for name, t in types.items()}
        r = Rig(node, pubs, spin_until, sim_clock, probe)
        probe.create_subscription(TwistStamped, "filtered_twist", r.twists.append, 10)
        probe.create_subscription(Float64, "filtered_gripper", r.grippers.append, 10)
        probe.create_subscription(Float64MultiArray, "filter_debug", r.debug.append, 10)
        probe.create_subscription(DiagnosticArray, "/diagnostics", r.diagnostics.append, 10)
        assert spin_until(
            lambda: all(p.get_subscription_count() > 0 for p in pubs.values())
            and node.count_subscribers("/teleop/filtered_twist") > 0
        )
        sim_clock.set(T0)
        return r

    return build


# ---------------------------------------------------------------- filtering


def test_node_publishes_the_core_filter_output_for_each_human_twist(rig):
    r = rig(mode="we")
    ref = make_filter("we", dof=6)
    r.robot()
    r.settle()
    r.human()
    (got,) = r.wait_twists(1)
    np.testing.assert_allclose(got, ref.step(H, R).u_con, rtol=0, atol=0)
    assert r.twists[0].header.frame_id == FRAME


def test_node_runs_the_numeric_reading_of_the_paper_as_mode_we_numeric(rig):
    r = rig(mode="we_numeric")
    ref = make_filter("we_numeric", dof=6)
    r.robot()
    r.settle()
    r.human()
    (got,) = r.wait_twists(1)
    np.testing.assert_allclose(got, ref.step(H, R).u_con, rtol=0, atol=0)


def test_output_stamp_is_the_node_clock_at_publication(rig):
    r = rig(mode="passthrough")
    r.robot()
    r.settle()
    r.human(at=T0 - 0.05)  # an older (but fresh enough) hand-tracker stamp
    r.wait_twists(1)
    assert to_ns(r.twists[0].header.stamp) == round(T0 * 1e9)


def test_debug_topic_carries_the_labelled_layout(rig):
    r = rig(mode="we")
    r.robot()
    r.settle()
    r.human()
    assert r.spin_until(lambda: r.debug)
    dims = r.debug[0].layout.dim
    assert [d.label for d in dims] == ["e_R,e_c,W_c,accepted", "vx,vy,vz,wx,wy,wz"]
    expected = make_filter("we", dof=6).step(H, R)
    np.testing.assert_array_equal(np.array(r.debug[0].data[18:24]), expected.accepted.astype(float))


def test_plain_twist_human_input_takes_the_frame_parameter(rig):
    r = rig(human_type=Twist, mode="passthrough", human_input_stamped=False, frame_id="base")
    r.robot(frame="base")
    r.settle()
    r.send("human_twist", fill_twist(Twist(), H))
    (got,) = r.wait_twists(1)
    assert got == H
    assert r.twists[0].header.frame_id == "base"


def test_gripper_channel_is_filtered_and_published(rig):
    r = rig(mode="passthrough")
    r.send("robot_gripper", Float64(data=0.01))
    r.settle()
    r.send("human_gripper", Float64(data=0.03))
    assert r.spin_until(lambda: r.grippers)
    assert r.grippers[0].data == 0.03


# ---------------------------------------------------------------- safety


def test_missing_robot_twist_publishes_zero_not_the_human_twist(rig):
    r = rig(mode="passthrough")
    r.human()
    (got,) = r.wait_twists(1)
    assert got == [0.0] * 6


def test_stale_robot_twist_publishes_zero(rig):
    r = rig(mode="passthrough", robot_timeout_s=0.1, human_timeout_s=1.0)
    r.robot()
    r.settle()
    r.advance(0.15)
    r.human()
    (got,) = r.wait_twists(1)
    assert got == [0.0] * 6


def test_deadman_publishes_the_final_zero_three_times_then_holds(rig):
    # Issue 18: three zeros on consecutive ticks (it was one), then silence.
    r = rig(mode="passthrough", human_timeout_s=0.2, robot_timeout_s=5.0, max_output_gap_s=1.0)
    r.robot()
    r.settle()
    r.human()
    r.wait_twists(1)
    r.advance(0.25)
    got = r.wait_twists(2)
    assert got[1] == [0.0] * 6
    for _ in range(5):
        r.advance(0.1)
    r.settle()
    assert [as_vec(m) for m in r.twists[1:]] == [[0.0] * 6] * 3


def test_non_finite_human_twist_is_dropped_and_counted(rig):
    r = rig(mode="passthrough")
    r.robot()
    r.settle()
    r.human(vec=[math.nan, 0, 0, 0, 0, 0])
    r.settle()
    assert r.twists == []
    assert r.node.session.counters["dropped_nonfinite"] == 1


def test_frame_mismatch_is_refused_with_a_logged_error(rig, capfd):
    r = rig(mode="passthrough")
    r.robot()
    r.settle()
    r.human(frame="world")
    assert r.spin_until(lambda: r.node.session.counters["frame_refused"] == 1)
    r.settle()
    assert r.twists == []
    assert "frame_id 'world' differs from the expected 'panda_link0'" in capfd.readouterr().err


def test_a_warning_then_an_error_are_both_logged_and_publish_nothing(rig, capfd):
    # On real rclpy one logger call site may not change severity: a single call site for both
    # levels raised on the second event, and the callback's fallback published a zero twist.
    r = rig(mode="passthrough")
    r.robot()
    r.settle()
    r.human(vec=[math.nan, 0, 0, 0, 0, 0])
    assert r.spin_until(lambda: r.node.session.counters["dropped_nonfinite"] == 1)
    r.human(frame="world")
    assert r.spin_until(lambda: r.node.session.counters["frame_refused"] == 1)
    r.settle()
    assert r.twists == []
    lines = capfd.readouterr().err.splitlines()
    assert any(line.startswith("[WARN]") and "dropped human twist input" in line for line in lines)
    assert any(
        line.startswith("[ERROR]") and "frame_id 'world' differs" in line for line in lines
    ), lines
    assert not any("internal error" in line for line in lines), lines


def test_output_is_clamped_to_the_limits(rig):
    r = rig(mode="passthrough", max_linear=0.05, max_angular=0.1)
    r.robot()
    r.settle()
    r.human(vec=[0.3, 0.4, 0.0, 0.0, 0.0, 1.0])
    (got,) = r.wait_twists(1)
    np.testing.assert_allclose(got, [0.03, 0.04, 0.0, 0.0, 0.0, 0.1])


# ---------------------------------------------------------------- parameters and services


def test_parameters_are_declared_with_ranges(rig):
    r = rig()
    desc = r.node.describe_parameters(["m_r"])[0]
    assert desc.floating_point_range[0].from_value == pytest.approx(1e-3)
    assert r.node.get_parameter("mode").value == "we"


@pytest.mark.parametrize(
    ("param", "reason"),
    [
        (Parameter("mode", value="mig"), "one of we, mda"),
        (Parameter("e_bound", value=-1.0), ""),
        (Parameter("human_input_stamped", value=False), ""),
    ],
    ids=["unknown_mode", "out_of_range", "read_only"],
)
def test_invalid_parameter_change_is_refused_and_changes_nothing(rig, param, reason):
    r = rig(mode="passthrough")
    (result,) = r.node.set_parameters([param])
    assert not result.successful
    assert reason in result.reason
    assert r.node.session.config.mode == "passthrough"
    assert r.node.get_parameter("e_bound").value == 1.0
    assert r.node.get_parameter("human_input_stamped").value is True


def test_valid_parameter_change_applies_to_the_session(rig):
    r = rig(mode="passthrough")
    (result,) = r.node.set_parameters([Parameter("max_linear", value=0.05)])
    assert result.successful
    assert r.node.session.config.max_linear == 0.05


def test_changing_the_mode_resets_the_filter_state(rig):
    r = rig(mode="we", **LIMITER_OFF)  # the 3x step would be rate limited
    ref = make_filter("we", dof=6)
    r.robot()
    r.settle()
    r.human()
    r.wait_twists(1)
    assert r.node.set_parameters([Parameter("mode", value="mda")])[0].successful
    assert r.node.set_parameters([Parameter("mode", value="we")])[0].successful
    r.advance(0.01)
    r.robot()
    r.settle()
    r.human(vec=[3 * v for v in H])
    got = r.wait_twists(2)
    np.testing.assert_array_equal(got[1], ref.step([3 * v for v in H], R).u_con)


def test_reset_service_resets_the_filter_state(rig, make_node):
    r = rig(mode="we", **LIMITER_OFF)  # the 3x step would be rate limited
    r.robot()
    r.settle()
    r.human()
    r.wait_twists(1)
    client_node = make_node("reset_client", namespace="/teleop")
    client = client_node.create_client(Trigger, "/teleop/we_filter/reset")
    assert client.wait_for_service(timeout_sec=5.0)
    future = client.call_async(Trigger.Request())
    assert r.spin_until(future.done)
    assert future.result().success
    r.advance(0.01)
    r.robot()
    r.settle()
    r.human(vec=[3 * v for v in H])
    got = r.wait_twists(2)
    np.testing.assert_array_equal(
        got[1], make_filter("we", dof=6).step([3 * v for v in H], R).u_con
    )


def test_invalid_startup_parameters_refuse_to_start(make_node):
    with pytest.raises(WEFilterError, match="'mode' = 'bogus'"):
        make_node(WEFilterNode, parameter_overrides=[Parameter("mode", value="bogus")])


@pytest.mark.parametrize(
    ("param", "error"),
    [
        (Parameter("m_r", value=-1.0), InvalidParameterValueException),
        (Parameter("m_r", value=1), InvalidParameterTypeException),
        (Parameter("max_linear", value=7.5), InvalidParameterValueException),  # no arm does
        (Parameter("human_timeout_s", value=5.0), InvalidParameterValueException),
    ],
    ids=["out_of_range", "int_for_double", "faster_than_any_arm", "deadman_over_1_s"],
)
def test_startup_parameters_outside_their_descriptor_are_refused(make_node, param, error):
    with pytest.raises(error):
        make_node(WEFilterNode, parameter_overrides=[param])


def test_main_exits_with_status_1_on_refused_parameters(capfd):
    status = main(["we_filter_node", "--ros-args", "-p", "mode:=bogus"])
    assert status == 1
    assert "refusing to start" in capfd.readouterr().err


def test_diagnostics_are_published_every_second(rig):
    r = rig(mode="mda")
    r.robot()
    r.settle()
    r.human()
    r.wait_twists(1)
    before = len(r.diagnostics)
    r.advance(1.0)
    assert r.spin_until(lambda: len(r.diagnostics) > before)
    (status,) = r.diagnostics[-1].status
    values = {kv.key: kv.value for kv in status.values}
    assert status.name == "we_filter: filter"
    assert values["mode"] == "mda"
    assert values["twist_steps"] == "1"
    assert {"action_acceptance_eq8", "per_dof_acceptance_eq5"} <= set(values)


# ---------------------------------------------------------------- output limiter (on by default)


def test_default_limiter_ramps_a_deadman_stop_to_zero_by_the_deadline_then_holds(rig):
    from we_filter.limiter import MAX_STEP_S
    from we_filter.parameters import FilterSessionConfig
    from we_filter.session import WATCHDOG_PERIOD_S

    cfg = FilterSessionConfig()
    a_lin, a_ang = cfg.max_linear_accel, cfg.max_angular_accel
    fast = [cfg.max_linear, 0.0, 0.0, 0.0, 0.0, cfg.max_angular]  # the largest allowed speeds
    r = rig(mode="passthrough", robot_timeout_s=5.0, max_output_gap_s=1.0)
    r.robot()
    r.settle()
    for _ in range(4):  # from rest the limiter needs four 50 ms steps to reach full speed
        r.human(vec=fast)
        r.wait_twists(len(r.twists) + 1)
        r.advance(0.05)  # the watchdog may catch up towards the step's output in between
    r.settle()
    assert as_vec(r.twists[-1]) == fast
    at_speed = len(r.twists)
    last_human = r.now - 0.05
    deadline = last_human + cfg.human_timeout_s
    begin = deadline - cfg.stop_ramp_bound_s - WATCHDOG_PERIOD_S  # the early stop's latest start
    r.advance(begin - 0.005 - r.now)
    r.settle()
    assert len(r.twists) == at_speed  # nothing before the ramp must begin
    r.advance(0.0055)  # the first tick at or after the begin time
    got = r.wait_twists(at_speed + 1)
    while got[-1] != [0.0] * 6 and len(got) < 40:
        r.advance(WATCHDOG_PERIOD_S)
        got = r.wait_twists(len(got) + 1)
    r.advance(deadline - r.now + 0.01)  # the dead-man commits at the deadline
    r.advance(0.1)
    r.settle()
    ramp = r.twists[at_speed - 1 : len(got)]
    # Issue 18: the zero goes out on three consecutive ticks (it was once), then it holds.
    assert [as_vec(m) for m in r.twists[len(got) - 1 :]] == [[0.0] * 6] * 3
    assert as_vec(ramp[-1]) == [0.0] * 6
    assert len(ramp) > 3
    for prev, cur in itertools.pairwise(ramp):
        dt = min((to_ns(cur.header.stamp) - to_ns(prev.header.stamp)) / 1e9, MAX_STEP_S)
        step = np.subtract(as_vec(cur), as_vec(prev))
        assert np.linalg.norm(step[:3]) <= a_lin * dt * (1 + 1e-9)
        assert np.linalg.norm(step[3:]) <= a_ang * dt * (1 + 1e-9)
        assert np.linalg.norm(as_vec(cur)[:3]) <= np.linalg.norm(as_vec(prev)[:3])
    assert to_ns(ramp[1].header.stamp) >= round(begin * 1e9)
    assert to_ns(ramp[-1].header.stamp) <= round(deadline * 1e9)


def test_empty_frame_default_takes_the_first_frame_seen(rig):
    r = rig(mode="passthrough", **LIMITER_OFF)
    r.robot(frame="base_link")  # a UR or Kinova arm
    r.settle()
    r.human(frame="base_link")
    (got,) = r.wait_twists(1)
    assert got == H
    assert r.twists[0].header.frame_id == "base_link"


def test_a_speed_limit_without_a_fast_enough_stop_is_refused(rig):
    r = rig(mode="passthrough")
    (result,) = r.node.set_parameters([Parameter("max_linear", value=2.0)])
    assert not result.successful
    assert "max_linear_accel to at least 13.33" in result.reason
    assert r.node.session.config.max_linear == 0.5


def test_main_reports_malformed_ros_arguments_in_one_line(capfd):
    status = main(["we_filter_node", "--ros-args", "-p", "no_separator"])
    err = capfd.readouterr().err
    assert status == 2
    assert "we_filter: cannot start" in err
    assert "Traceback" not in err


# ---------------------------------------------------------------- issue 18 over DDS


def tick_to(r: Rig, seconds: float) -> None:
    """Advance the simulated clock to ``seconds`` and wait until the node's watchdog ran there,
    or until nothing is due by then (the watchdog sleeps until the session's next deadline)."""
    r.advance(seconds - r.now)
    target = round(r.now * 1e9)
    session = r.node.session

    def done() -> bool:
        due = session.deadline_ns()
        return session.clock_ns == target or due is None or due > target

    assert r.spin_until(done, timeout_sec=10.0)


def settle_all(r: Rig) -> None:
    """Spin until every message published so far has been taken (bounded by iterations)."""
    r.spin_until(lambda: False, timeout_sec=0.5, max_iterations=50)


def test_no_gap_over_60_ms_between_filtered_twists_before_the_final_zero(rig):
    r = rig(mode="passthrough", robot_timeout_s=5.0)
    r.robot()
    settle_all(r)
    start = r.now
    for k in range(6):  # 30 Hz operator input
        r.human(vec=H)
        r.wait_twists(len(r.twists) + 1)
        tick_to(r, start + (k + 1) * 0.033)
    stop = len(r.twists)
    for _ in range(50):  # the operator let go: 500 ms of 10 ms ticks
        tick_to(r, r.now + 0.01)
        settle_all(r) if len(r.twists) == stop else None
    settle_all(r)
    stamps = [to_ns(m.header.stamp) for m in r.twists]
    vecs = [as_vec(m) for m in r.twists]
    first_zero = vecs.index([0.0] * 6)
    assert first_zero > stop  # repeats and the ramp came between
    gaps = [b - a for a, b in itertools.pairwise(stamps[: first_zero + 1])]
    assert max(gaps) <= 60_000_000, gaps
    assert vecs[first_zero:] == [[0.0] * 6] * 3  # the final zero on three ticks, then silence
    assert [b - a for a, b in itertools.pairwise(stamps[first_zero:])] == [10_000_000] * 2


def test_hand_tracked_false_stops_ocip_robot_mode(rig):
    r = rig(mode="ocip_robot", robot_timeout_s=5.0, **LIMITER_OFF)
    r.send("hand_tracked", Bool(data=True))
    for _ in range(3):  # a zero human twist: the baseline substitutes the planner's
        r.robot()
        r.human(vec=[0.0] * 6)
        r.wait_twists(len(r.twists) + 1)
        tick_to(r, r.now + 0.033)
    assert as_vec(r.twists[-1]) == pytest.approx(R)
    r.send("hand_tracked", Bool(data=False))
    assert r.spin_until(lambda: as_vec(r.twists[-1]) == [0.0] * 6, timeout_sec=10.0)
    absent = len(r.twists)
    for _ in range(10):  # the operator is absent; the tracker and the planner go on
        r.robot()
        r.human(vec=[0.0] * 6)
        tick_to(r, r.now + 0.033)
    settle_all(r)
    assert all(as_vec(m) == [0.0] * 6 for m in r.twists[absent - 1 :])
    assert len(r.twists) <= absent + 2  # the final zeros, then silence


def call_pause(r: Rig, client, value: bool) -> str:
    future = client.call_async(SetBool.Request(data=value))
    assert r.spin_until(future.done, timeout_sec=10.0)
    assert future.result().success
    return future.result().message


def test_the_pause_service_stops_the_output_and_resume_resumes(rig):
    r = rig(mode="passthrough", robot_timeout_s=5.0, **LIMITER_OFF)
    client = r.probe.create_client(SetBool, "/teleop/we_filter/pause")
    assert client.wait_for_service(timeout_sec=10.0)
    r.robot()
    r.human()
    r.wait_twists(1)
    assert "paused" in call_pause(r, client, True)
    assert r.spin_until(lambda: as_vec(r.twists[-1]) == [0.0] * 6, timeout_sec=10.0)
    for _ in range(5):  # inputs move nothing while paused
        r.robot()
        r.human()
        tick_to(r, r.now + 0.033)
    settle_all(r)
    assert all(as_vec(m) == [0.0] * 6 for m in r.twists[1:])
    assert r.node.session.paused
    assert "resumed" in call_pause(r, client, False)
    n = len(r.twists)
    r.robot()
    r.human()
    assert r.spin_until(lambda: len(r.twists) > n and as_vec(r.twists[-1]) != [0.0] * 6)
    assert as_vec(r.twists[-1]) == pytest.approx(H)


def test_with_the_clamp_active_the_outputs_follow_c0_the_command_sent(rig):
    r = rig(mode="we", max_linear=0.05, robot_timeout_s=5.0, human_timeout_s=1.0, **LIMITER_OFF)
    cfg = r.node.session.config
    rng = np.random.default_rng(3)
    sent, h0, clamped = np.zeros(6), np.zeros(6), 0
    r.robot()  # one planner twist (fresh for 5 s), taken before the first human step
    settle_all(r)
    for _ in range(15):
        h = rng.uniform(-0.3, 0.3, 6)
        r.human(vec=h)
        r.wait_twists(len(r.twists) + 1)
        assert r.spin_until(lambda: len(r.debug) == len(r.twists))
        debug = np.array(r.debug[-1].data).reshape(4, 6)
        e_c, effort = debug[1], debug[2]
        diff = sent - h0
        u_con = h - e_c * (diff + np.where(diff >= 0.0, cfg.tolerance, -cfg.tolerance))  # Eq. 2
        # Eq. 3 with c0 the command published before: W_c = m_R/2 (c0^2 - c^2) + m_H/2 (...)
        expected = 0.5 * cfg.m_r * (sent**2 - u_con**2) + 0.5 * cfg.m_h * (h0**2 - h**2)
        np.testing.assert_allclose(effort, expected, rtol=1e-9, atol=1e-12)
        out = np.array(as_vec(r.twists[-1]))
        clamped += int(not np.allclose(out, u_con))
        sent, h0 = out, h
        tick_to(r, r.now + 0.02)
    assert clamped >= 10  # the clamp acted: c0 = the command sent, not the filter's output


def test_debug_topics_name_each_quantity_and_dof_for_plotting_tools(rig):
    r = rig(mode="we", robot_timeout_s=5.0, **LIMITER_OFF)
    got: dict = {}
    for q in ("u_h", "u_r", "u_con", "e_r", "e_c", "w_c", "accepted"):
        r.probe.create_subscription(
            TwistStamped, f"/teleop/we_filter/debug/twist/{q}", got.setdefault(q, []).append, 10
        )
    grip: list = []
    r.probe.create_subscription(Float64, "/teleop/we_filter/debug/gripper/u_h", grip.append, 10)
    tick_to(r, r.now + 1.0)  # the node looks for ~/debug/ subscribers once a second
    r.robot()
    settle_all(r)
    r.human(vec=H)
    r.send("robot_gripper", Float64(data=0.01))
    settle_all(r)
    r.send("human_gripper", Float64(data=0.02))
    assert r.spin_until(lambda: all(got.values()) and grip and r.debug, timeout_sec=10.0)
    assert as_vec(got["u_h"][0]) == pytest.approx(H)
    assert as_vec(got["u_r"][0]) == pytest.approx(R)
    twist_debug = next(d for d in r.debug if d.layout.dim[1].size == 6)
    rows = np.array(twist_debug.data).reshape(4, 6)
    assert as_vec(got["e_r"][0]) == pytest.approx(rows[0].tolist())
    assert as_vec(got["w_c"][0]) == pytest.approx(rows[2].tolist())
    assert got["u_con"][0].header.frame_id == FRAME
    assert grip[0].data == pytest.approx(0.02)


def test_diagnostics_carry_the_hardware_id_the_output_state_and_are_ok_when_idle(rig):
    r = rig(mode="passthrough")
    tick_to(r, r.now + 1.0)
    assert r.spin_until(lambda: r.diagnostics, timeout_sec=10.0)
    status = r.diagnostics[-1].status[0]
    values = {kv.key: kv.value for kv in status.values}
    assert status.hardware_id == "/teleop/we_filter"
    assert status.level == b"\x00"
    assert values["output_state_twist"] == "IDLE"
    assert values["paused"] == "false"
