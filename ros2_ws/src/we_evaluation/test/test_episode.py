"""One closed-loop episode: determinism, modes, recorded traces and the MIG cost gradient."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from robot_policy.config import PlannerConfig
from robot_policy.planner import Phase, PlannerOutput
from robot_policy.session import PolicySession, Verdict
from scipy.spatial.transform import Rotation
from sim_operator.profiles import PROFILES
from sim_robot.config import SceneLayout
from sim_robot.session import SimSession, SimSessionConfig
from sim_robot.sim import PandaSim
from we_common.geometry import orientation_error
from we_evaluation.episode import (
    EPISODE_MODES,
    ClosedLoop,
    EpisodeSettings,
    EpisodeSpec,
    episode_seeds,
    filter_session_config,
    run_episode,
    task_cost_gradient,
)
from we_evaluation.errors import EvaluationError
from we_evaluation.metrics import (
    action_acceptance,
    mean_cosine_distance,
    per_dof_acceptance,
    zero_fallback_slack,
)
from we_filter.limiter import MAX_STEP_S
from we_filter.parameters import FilterSessionConfig
from we_filter.session import FilterSession

SHORT = EpisodeSettings(time_limit=4.0)
THREE_SECONDS = EpisodeSettings(time_limit=3.0)


def _spec(mode: str = "we", index: int = 0, **changes) -> EpisodeSpec:
    base = EpisodeSpec(mode=mode, index=index, seed=7, profile="careful", settings=SHORT)
    return dataclasses.replace(base, **changes)


def _assert_same_trace(a, b) -> None:
    for f in dataclasses.fields(a):
        x, y = getattr(a, f.name), getattr(b, f.name)
        if isinstance(x, np.ndarray):
            np.testing.assert_array_equal(x, y, err_msg=f.name)
        elif f.name == "status":
            assert x == y


@pytest.mark.parametrize("mode", ["we", "mda", "autonomy"])
def test_same_spec_gives_the_same_episode(mode):
    a = run_episode(_spec(mode, record=True))
    b = run_episode(_spec(mode, record=True))
    assert a == b
    _assert_same_trace(a.trace, b.trace)


def test_different_episode_indices_meet_different_scenarios():
    a = run_episode(_spec(index=0, record=True))
    b = run_episode(_spec(index=1, record=True))
    assert not np.array_equal(a.trace.u_h, b.trace.u_h)


def test_episode_seeds_do_not_depend_on_the_mode_and_differ_by_index():
    first, again, second = episode_seeds(3, 0), episode_seeds(3, 0), episode_seeds(3, 1)
    assert first.scene == again.scene != second.scene
    assert first.planner == again.planner != second.planner
    assert first.operator_rng().random() == again.operator_rng().random()
    assert first.operator_rng().random() != second.operator_rng().random()


def test_recorded_trace_gives_the_reported_figures():
    result = run_episode(_spec("mda", record=True))
    tr = result.trace
    n = result.steps
    assert tr.u_h.shape == tr.u_con.shape == tr.accepted.shape == (n, 7)
    assert len(tr.status) == n
    # Eq. 7 and Eq. 8 recomputed by hand from the trace.
    h, c = tr.u_h, tr.u_con
    nh, nc = np.linalg.norm(h, axis=1), np.linalg.norm(c, axis=1)
    moving = nc > 0.0
    d = np.ones(len(h))  # a zero command against a moving operator counts as orthogonal
    d[moving] = 1.0 - np.sum(h[moving] * c[moving], axis=1) / (nh[moving] * nc[moving])
    assert np.all(nh > 0.0)
    assert result.cosine_distance_eq7 == pytest.approx(float(np.mean(d)))
    assert result.action_acceptance_eq8 == pytest.approx(float(np.mean(np.sum(h * c, axis=1) > 0)))
    assert result.per_dof_acceptance_eq5 == pytest.approx(float(np.mean(tr.accepted)))
    assert result.cosine_distance_eq7 == pytest.approx(mean_cosine_distance(h, c))
    assert result.action_acceptance_eq8 == pytest.approx(action_acceptance(h, c))
    assert result.per_dof_acceptance_eq5 == pytest.approx(per_dof_acceptance(tr.accepted, h))
    summary = result.summary()
    assert summary["action_acceptance_eq8"] == result.action_acceptance_eq8
    assert summary["per_dof_acceptance_eq5"] == result.per_dof_acceptance_eq5
    assert "acceptance_ratio" not in summary


@pytest.mark.parametrize("mode", ["we", "mda"])
def test_the_episodes_acceptance_metrics_are_those_of_the_filter_nodes_diagnostics(mode):
    tr = run_episode(_spec(mode, record=True)).trace
    report = tr.diagnostics[-1]
    n = report.window_steps
    assert report.counters["clamped"] == 0  # the node's clamp would change u_con, not Eq. 5
    assert report.action_acceptance_eq8 == pytest.approx(
        action_acceptance(tr.u_h[-n:], tr.u_con[-n:]), abs=1e-12
    )
    assert report.per_dof_acceptance_eq5 == pytest.approx(np.mean(tr.accepted[-n:, :6]))


def test_a_we_numeric_episode_reports_its_filter_sessions_solver_counts():
    loop = ClosedLoop(_spec("we_numeric", settings=THREE_SECONDS, record=True))
    try:
        result = loop.run()
    finally:
        loop.close()
    stats = loop.filter.solver_stats()
    counts = (result.numeric_solved, result.numeric_converged, result.numeric_returned_x0,
              result.numeric_violated)  # fmt: skip
    assert counts == (stats.solved, stats.converged, stats.returned_x0, stats.violated)
    assert stats.solved == int(np.sum(~result.trace.accepted)) > 0  # one solve per rejection
    summary = result.summary()
    assert (summary["numeric_solved"], summary["numeric_violated"]) == counts[::3]


@pytest.mark.parametrize("mode", ["we", "autonomy"])
def test_episodes_of_other_modes_have_no_solver_counts(mode):
    result = run_episode(_spec(mode, settings=THREE_SECONDS))
    names = ("numeric_solved", "numeric_converged", "numeric_returned_x0", "numeric_violated")
    assert [getattr(result, name) for name in names] == [None] * 4
    assert [result.summary()[name] for name in names] == [None] * 4


def test_a_whole_action_mda_episode_has_eq_7_equal_to_1_minus_eq_8_minus_its_idle_share():
    whole = dataclasses.replace(SHORT, whole_action=True)
    result = run_episode(_spec("mda", settings=whole, record=True))
    assert result.trace.diagnostics[-1].counters["clamped"] == 0
    idle = float(np.mean(~result.trace.u_h.any(axis=1)))
    slack = zero_fallback_slack(result.cosine_distance_eq7, result.action_acceptance_eq8)
    assert slack == pytest.approx(idle, abs=1e-12)
    assert 0.0 < result.action_acceptance_eq8 < 1.0  # both kinds of step occur


def test_mda_applies_the_human_action_or_nothing():
    tr = run_episode(_spec("mda", record=True)).trace
    twist_accepted = tr.accepted[:, :6].all(axis=1)
    np.testing.assert_allclose(tr.u_con[twist_accepted, :6], tr.u_h[twist_accepted, :6])
    np.testing.assert_array_equal(tr.u_con[~twist_accepted, :6], 0.0)


def test_passthrough_applies_the_human_action_within_the_limits():
    tr = run_episode(_spec("passthrough", record=True)).trace
    assert tr.accepted.all()
    np.testing.assert_allclose(tr.u_con, tr.u_h)


def test_autonomy_runs_the_planner_alone_and_reports_no_operator_figures():
    result = run_episode(_spec("autonomy", record=True))
    assert result.profile == "none"
    assert result.cosine_distance_eq7 is None
    assert result.action_acceptance_eq8 is None
    assert result.per_dof_acceptance_eq5 is None
    np.testing.assert_array_equal(result.trace.u_con, result.trace.u_r)
    assert np.isnan(result.trace.u_h).all()


def test_status_trace_is_the_task_monitors_json():
    result = run_episode(_spec(record=True))
    last = json.loads(result.trace.status[-1])
    assert last["elapsed"] == pytest.approx(result.duration)
    assert last["success"] is result.success


@pytest.mark.parametrize("mode", ["mda", "autonomy"])
def test_an_episode_ends_at_the_time_limit(mode):
    result = run_episode(_spec(mode, settings=EpisodeSettings(time_limit=1.0)))
    assert not result.success
    assert result.outcome == "timeout"
    assert result.duration == pytest.approx(1.0)
    assert result.steps == 30


@pytest.mark.slow
def test_wef_operator_and_planner_complete_the_task():
    result = run_episode(_spec("we", settings=EpisodeSettings(time_limit=60.0)))
    assert result.success
    assert 3.0 < result.completion_time < 60.0


def test_cost_gradient_is_minus_the_unsaturated_planner_action():
    config = PlannerConfig()
    p = np.array([0.5, -0.1, 0.3])
    q = (Rotation.from_rotvec([0.1, -0.2, 0.3]) * Rotation.from_quat([1.0, 0, 0, 0])).as_quat()
    goal_p, goal_q = np.array([0.52, -0.12, 0.28]), np.array([1.0, 0.0, 0.0, 0.0])
    out = PlannerOutput(np.zeros(7), Phase.DESCEND, goal_p, goal_q, 0.08)
    grad = task_cost_gradient(out, config, p, q, 0.05)
    np.testing.assert_allclose(grad[:3], -config.k_position * (goal_p - p))
    np.testing.assert_allclose(grad[3:6], -config.k_orientation * orientation_error(q, goal_q))
    assert grad[6] == pytest.approx(-config.k_gripper * 0.03)  # opening lowers the cost


def test_cost_gradient_matches_a_finite_difference_of_the_cost():
    config = PlannerConfig()
    p = np.array([0.45, 0.05, 0.25])
    q = (Rotation.from_rotvec([0.3, 0.1, -0.2]) * Rotation.from_quat([1.0, 0, 0, 0])).as_quat()
    goal_p, goal_q = np.array([0.5, 0.0, 0.2]), np.array([1.0, 0.0, 0.0, 0.0])
    out = PlannerOutput(np.zeros(7), Phase.CARRY, goal_p, goal_q, 0.0)
    grad = task_cost_gradient(out, config, p, q, 0.0)

    def cost(pos, quat):
        theta = orientation_error(quat, goal_q)
        return 0.5 * config.k_position * np.sum((pos - goal_p) ** 2) + 0.5 * (
            config.k_orientation * np.sum(theta**2)
        )

    eps = 1e-6
    for i in range(3):
        step = np.zeros(3)
        step[i] = eps
        lin = (cost(p + step, q) - cost(p - step, q)) / (2 * eps)
        rot_plus = (Rotation.from_rotvec(step) * Rotation.from_quat(q)).as_quat()
        rot_minus = (Rotation.from_rotvec(-step) * Rotation.from_quat(q)).as_quat()
        ang = (cost(p, rot_plus) - cost(p, rot_minus)) / (2 * eps)
        assert grad[i] == pytest.approx(lin, rel=1e-5)
        assert grad[3 + i] == pytest.approx(ang, rel=1e-4, abs=1e-7)


@pytest.mark.parametrize(
    ("changes", "message"),
    [
        ({"control_rate": 7.0}, "must divide"),
        ({"control_rate": 0.0}, "control_rate"),
        ({"time_limit": -1.0}, "time_limit"),
        ({"goal_noise": float("nan")}, "goal_noise"),
    ],
)
def test_bad_settings_are_refused_by_name(changes, message):
    with pytest.raises(EvaluationError, match=message):
        EpisodeSettings(**changes)


def test_unknown_mode_is_refused_with_the_choices():
    with pytest.raises(EvaluationError, match="autonomy"):
        EpisodeSpec(mode="shared", index=0, seed=0, profile="careful")


def test_negative_episode_index_is_refused():
    with pytest.raises(EvaluationError, match="index"):
        EpisodeSpec(mode="we", index=-1, seed=0, profile="careful")


def test_every_filter_mode_and_autonomy_is_an_episode_mode():
    from we_filter.factory import MODES

    assert set(EPISODE_MODES) == {*MODES, "autonomy"}


def test_whole_action_mda_accepts_or_rejects_all_seven_components_together():
    settings = EpisodeSettings(time_limit=4.0, whole_action=True)
    tr = run_episode(_spec("mda", settings=settings, record=True)).trace
    accepted = tr.accepted.all(axis=1)
    np.testing.assert_array_equal(tr.accepted, np.repeat(accepted[:, None], 7, axis=1))
    np.testing.assert_allclose(tr.u_con[accepted], tr.u_h[accepted])
    np.testing.assert_array_equal(tr.u_con[~accepted], 0.0)
    # Eq. 1 over the whole vector u, gripper included
    np.testing.assert_array_equal(accepted, np.sum(tr.u_h * tr.u_r, axis=1) > 0.0)
    assert tr.debug[0].labels == ("vx", "vy", "vz", "wx", "wy", "wz", "g")


def test_whole_action_episodes_are_deterministic_too():
    settings = EpisodeSettings(time_limit=3.0, whole_action=True)
    assert run_episode(_spec("we", settings=settings)) == run_episode(
        _spec("we", settings=settings)
    )


@pytest.mark.parametrize("profile", sorted(PROFILES))
def test_every_profile_steers_the_arm_towards_the_object(profile):
    spec = _spec("passthrough", profile=profile, record=True)
    tr = run_episode(spec).trace
    first = np.linalg.norm(tr.ee_position[0, :2] - tr.object_position[0, :2])
    last = np.linalg.norm(tr.ee_position[-1, :2] - tr.object_position[-1, :2])
    assert last < 0.5 * first
    p = PROFILES[profile]
    speed = np.linalg.norm(tr.u_h[:, :3], axis=1)
    assert speed.max() <= p.max_speed * p.overspeed_factor + 5 * p.tremor


# ---------------------------------------------------------------- the node's output limiter


def test_table_i_runs_the_filter_without_the_output_limiter_unless_asked():
    off = filter_session_config("we", EpisodeSettings())
    on = filter_session_config("we", EpisodeSettings(output_limiter=True))
    node = FilterSessionConfig()
    assert (off.max_linear_accel, off.max_angular_accel) == (0.0, 0.0)
    assert (on.max_linear_accel, on.max_angular_accel) == (
        node.max_linear_accel,
        node.max_angular_accel,
    )
    assert on.max_linear_accel > 0.0


def test_largest_step_is_the_largest_tick_to_tick_change_of_the_applied_command():
    result = run_episode(_spec("mda", record=True))
    steps = np.diff(np.vstack([np.zeros(7), result.trace.u_con]), axis=0)  # from rest
    assert result.max_linear_step == pytest.approx(np.linalg.norm(steps[:, :3], axis=1).max())
    assert result.max_angular_step == pytest.approx(np.linalg.norm(steps[:, 3:6], axis=1).max())
    assert result.max_gripper_step == pytest.approx(np.abs(steps[:, 6]).max())
    assert result.summary()["max_linear_step"] == result.max_linear_step


def test_output_limiter_bounds_every_tick_to_tick_change_of_the_twist():
    # The aggressive operator's bursts, which MDA passes or drops whole, step the command by more.
    spec = _spec("mda", index=1, profile="aggressive", settings=EpisodeSettings(time_limit=20.0))
    limited = dataclasses.replace(
        spec, settings=EpisodeSettings(time_limit=20.0, output_limiter=True)
    )
    off, on = run_episode(spec), run_episode(limited)
    node = FilterSessionConfig()
    lin, ang = node.max_linear_accel * MAX_STEP_S, node.max_angular_accel * MAX_STEP_S
    assert off.max_linear_step > lin
    assert on.max_linear_step <= lin * (1 + 1e-9)
    assert on.max_angular_step <= ang * (1 + 1e-9)


def test_whole_action_runs_with_the_output_limiter_too():
    settings = EpisodeSettings(time_limit=4.0, whole_action=True, output_limiter=True)
    result = run_episode(_spec("mda", index=1, profile="aggressive", settings=settings))
    node = FilterSessionConfig()
    assert result.max_linear_step <= node.max_linear_accel * MAX_STEP_S * (1 + 1e-9)
    assert result.max_angular_step <= node.max_angular_accel * MAX_STEP_S * (1 + 1e-9)


# ---------------------------------------------------------------- the sessions the nodes run


def test_every_tick_records_the_filter_sessions_step_over_the_seven_dof():
    tr = run_episode(_spec("we", record=True)).trace
    assert len(tr.debug) == len(tr.t)
    assert all(d.labels == ("vx", "vy", "vz", "wx", "wy", "wz", "g") for d in tr.debug)
    np.testing.assert_array_equal(np.array([d.accepted for d in tr.debug]), tr.accepted)
    np.testing.assert_array_equal(np.array([d.e_c for d in tr.debug]), tr.e_c)


@pytest.mark.parametrize("whole_action", [False, True], ids=["split", "whole_action"])
def test_the_filter_sessions_velocity_limits_bound_the_command(whole_action):
    # The aggressive operator's bursts ask for more than the node's 0.5 m/s and 1 rad/s.
    settings = EpisodeSettings(time_limit=4.0, whole_action=whole_action)
    tr = run_episode(_spec("passthrough", profile="aggressive", settings=settings,
                           record=True)).trace  # fmt: skip
    node = FilterSessionConfig()
    human_linear = np.linalg.norm(tr.u_h[:, :3], axis=1)
    human_angular = np.linalg.norm(tr.u_h[:, 3:6], axis=1)
    assert human_linear.max() > node.max_linear
    assert human_angular.max() > node.max_angular
    assert np.linalg.norm(tr.u_con[:, :3], axis=1).max() <= node.max_linear
    assert np.linalg.norm(tr.u_con[:, 3:6], axis=1).max() <= node.max_angular
    within = (human_linear <= node.max_linear) & (human_angular <= node.max_angular)
    np.testing.assert_allclose(tr.u_con[within, :6], tr.u_h[within, :6])


def test_camera_frames_come_from_the_arm_session_at_the_image_rate():
    result = run_episode(_spec("we", record=True))
    times = [t for t, _ in result.trace.images]
    assert len(times) == pytest.approx(result.duration * 2.0, abs=1)
    np.testing.assert_allclose(np.diff(times), 0.5)
    assert result.trace.images[0][1].dtype == np.uint8


def _slow_arm(loop: ClosedLoop, max_linear_speed: float) -> None:
    """The loop's arm replaced by the same scene with a lower linear speed limit."""
    config = dataclasses.replace(loop.arm.sim.config, max_linear_speed=max_linear_speed)
    loop.close()
    loop.arm = SimSession(PandaSim(config), SimSessionConfig(camera_rate=0.0))


def test_commands_within_the_arms_limits_are_never_clamped():
    result = run_episode(_spec("passthrough", index=1, profile="aggressive"))
    assert result.clamped_steps == 0


def test_a_command_beyond_the_arms_limit_is_clamped_by_the_arm_session_and_counted():
    loop = ClosedLoop(_spec("passthrough"))
    _slow_arm(loop, 0.05)  # the careful operator asks for up to 0.1 m/s, below 5 x 0.05
    try:
        result = loop.run()
    finally:
        loop.close()
    assert result.clamped_steps > 0


def _refused(loop: ClosedLoop, match: str) -> None:
    """``loop`` run until the EvaluationError matching ``match``; the simulator closed after."""
    try:
        with pytest.raises(EvaluationError, match=match):
            loop.run()
    finally:
        loop.close()


def test_a_command_the_arm_session_refuses_for_its_speed_ends_the_episode_naming_the_step():
    loop = ClosedLoop(_spec("passthrough"))
    _slow_arm(loop, 0.005)  # 5 x 0.005 = 0.025 m/s: below the careful operator's approach
    _refused(loop, r"arm session refused the twist command at t=\d+\.\d{3} s: linear speed "
                   r".* more than 5 x the limit 0\.005 m/s")  # fmt: skip


def test_a_command_in_a_frame_the_arm_session_refuses_ends_the_episode_naming_the_step():
    loop = ClosedLoop(_spec("autonomy"))
    loop.arm = SimSession(loop.arm.sim, SimSessionConfig(accepted_frames=("world",)))
    _refused(loop, r"arm session refused the twist command at t=0\.000 s: twist frame_id "
                   r"'panda_link0' is not one of \['world'\]")  # fmt: skip


def test_inputs_the_filter_session_refuses_end_the_episode_naming_the_step():
    loop = ClosedLoop(_spec("we"))
    config = dataclasses.replace(filter_session_config("we", SHORT), frame_id="world")
    loop.filter = FilterSession(config)
    _refused(loop, r"filter session gave no filter step at t=0\.000 s: .*'panda_link0' differs "
                   r"from the expected 'world'")  # fmt: skip


class _OpeningRefused(PolicySession):
    def on_opening(self, opening: float, now_ns: int) -> Verdict:
        return Verdict(False, f"gripper_opening {opening!r} m refused by the test")


def test_state_the_planner_session_refuses_ends_the_episode_naming_the_step():
    loop = ClosedLoop(_spec("autonomy"))
    loop.policy = _OpeningRefused(loop.policy.planner)
    _refused(loop, r"planner session refused the arm's gripper_opening at t=0\.000 s: "
                   r"gripper_opening .* refused by the test")  # fmt: skip


# ---------------------------------------------------------------- the planner alone (autonomy)


def test_planner_defaults_are_the_scene_goals():
    """robot_policy cannot import sim_robot; its defaults must still be this scene's goals."""
    layout, config = SceneLayout(), PlannerConfig()
    np.testing.assert_allclose(config.pick_position, layout.pick_position)
    np.testing.assert_allclose(config.place_position, layout.place_position)


def test_the_planners_believed_goals_are_within_the_goal_noise_of_the_true_ones():
    true_pick = np.asarray(PlannerConfig().pick_position)
    for index in range(5):
        loop = ClosedLoop(_spec("autonomy", index=index))
        try:
            believed = loop.policy.planner.pick_position
        finally:
            loop.close()
        assert np.all(np.abs(believed - true_pick) <= SHORT.goal_noise)
        assert not np.array_equal(believed, true_pick)


@pytest.mark.slow
def test_planner_alone_with_exact_goals_succeeds_in_at_least_9_of_10_episodes_within_60_s():
    settings = EpisodeSettings(control_rate=60.0, time_limit=60.0, goal_noise=0.0)
    results = [run_episode(EpisodeSpec("autonomy", i, 0, "careful", settings)) for i in range(10)]
    successes = [r for r in results if r.success]
    assert len(successes) >= 9, [(r.index, r.outcome) for r in results]
    assert all(r.completion_time is not None and r.completion_time <= 60.0 for r in successes)


@pytest.mark.slow
def test_planner_alone_with_2_cm_goal_noise_success_rate_is_recorded(record_property):
    """The gap the operator fills. The rate itself is measured, not asserted (see
    docs/robot_policy.md and bench/bench_sim.py for the figure over more seeds); what holds by
    construction is asserted: every episode ends with a known outcome within the time limit."""
    settings = EpisodeSettings(control_rate=60.0, time_limit=60.0, goal_noise=0.02)
    results = [run_episode(EpisodeSpec("autonomy", i, 0, "careful", settings)) for i in range(10)]
    rate = sum(r.success for r in results) / len(results)
    record_property("noisy_goal_success_rate", rate)
    print(f"planner alone, +-2 cm goal noise: {rate:.0%} of {len(results)} episodes succeed")
    known = {"success", "knocked_over", "dropped", "timeout", "gave_up"}
    assert all(r.outcome in known for r in results)
    assert all(r.duration <= settings.time_limit + 1e-9 for r in results)
    assert all(r.success == (r.failure_reason == "") for r in results)
