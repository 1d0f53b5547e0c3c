"""Simulated human operators: the one model of the closed-loop evaluation and of the live node.

There is no human study here, so the operator is a model. It stands in for a person who watches the
robot camera and moves their hand in front of the hand tracker; what the model produces is what the
tracker would publish: the 7-D action ``u_H = [vx, vy, vz, wx, wy, wz, g]`` (m/s, rad/s, m/s) of the
end effector in the base frame ``panda_link0``.

Assumptions, stated once here and repeated in ``docs/evaluation.md``:

* **Knowledge.** The operator sees the true object and bin poses (the planner knows them only to
  ±2 cm). It does not see the planner's action or the filter's output, only their effect on the arm.
* **Steering.** Closed loop from the arm's *observed* pose, delayed by a reaction delay: a saturated
  proportional law towards the current sub-goal (the classic crossover model of manual tracking,
  ``u = K e(t - τ)``). With ``K τ`` above ``1/e`` a delayed P-law overshoots, so some corrective
  motion comes out of the loop itself and is not scripted.
* **Sub-goals.** The sequence a person follows for pick-and-place: above the object, down to it,
  close the hand, lift, carry over the bin, open. A missed or dropped grasp (object not following
  the hand, or fingers still wide open) sends the operator back to the start of the sequence, as a
  person watching would.
* **Tremor.** Hand tremor and residual hand-tracking jitter as first-order (Ornstein-Uhlenbeck)
  velocity noise per axis with standard deviation ``tremor`` and correlation time ``tremor_tau``.
* **Corrective back-outs near the goal** (named in the paper): within ``backout_radius`` of a
  positioning goal, back-outs start as a Poisson process of rate ``backout_rate``; each moves away
  from the goal at ``backout_speed`` for ``backout_duration``.
* **Stalls.** A person whose arm does not follow their hand does not hold the same command for
  ever: when the arm, as seen, has moved less than 5 mm in the last ``stall_patience`` s although
  the operator asked for at least 1 cm of motion, the operator tries another motion, a back-out in
  a random upward direction (``backout_speed``, ``backout_duration``), then resumes. The
  adaptive operator (below) replaces this with its own judgement and responses.
* **Over-fast motions** (named in the paper): bursts, again a Poisson process (``overspeed_rate``),
  during which gain and speed limits are multiplied by ``overspeed_factor`` for
  ``overspeed_duration``, in translation and rotation alike.
* **Grasp preference.** The operator may prefer a grasp yaw differing from the planner's by
  ``grasp_yaw_offset`` (rad, about the base z axis), and steers to that orientation.

The profile values below are set from what the behaviours are (reaction times of visually guided
manual control, 0.2 to 0.35 s; hand speeds of a few cm/s to 0.2 m/s in careful to hasty
teleoperation; tremor of millimetres per second), not from what the experiment reports: they were
fixed before the first run and must not be tuned to produce a chosen outcome.

**The hand tracker** (profile ``tracker_noise``, :class:`TrackerJitter`). The other profiles'
tremor stands in for hand tremor and tracking jitter together, with an assumed size and an
Ornstein-Uhlenbeck correlation (lag-1 +0.66 at 30 Hz). ``tracker_noise`` is instead a steady hand
(no tremor) seen through our hand tracker: the jitter the tracker measures on a steady hand
(``data/tracker_noise.json``, :mod:`sim_operator.tracker_noise`) is added to the operator's
command, and the sum goes through the tracker's dead band and limits, as the hand tracker would
publish it (:class:`TrackerJitter` has the model and why).

**Adaptation** (``adaptive=True``; off by default, so the experiment without it is unchanged). The
paper's operators had multiple attempts, different strategies and recovery plans, and unlimited
training; without adaptation the model keeps pushing a correction the filter rejects. The adaptive
operator judges rejection as a person can, from what it sees: the arm, seen ``reaction_delay``
late, against its own earlier commands (the efference copy of its hand motion), never from the
filter's flags. Over the last ``stall_patience`` seconds it adds up the motion it asked for
(``asked``, m) and the arm's seen motion along each asked direction (``along``, m); the arm is
*not following* when ``asked`` exceeds 1 cm and ``along`` is less than half of it. Each time that
holds for a full window (the window then starts afresh):

* **farther than ``backout_radius`` from the sub-goal**, the first time, it *backs out and
  retries another approach* (the paper's "multiple attempts" and "recovery plans"): a back-out
  straight up (``backout_speed`` for ``backout_duration``, the sub-goal not judged meanwhile),
  the descent restarted from the approach point, and its grasp-yaw preference halved towards the
  task's nominal grasp (it meets the robot halfway in orientation);
* **near the sub-goal, or again after a retry** (before any progress: a step beyond the descent,
  or a new grasp), the operator *yields* (the paper's "different strategies"): it stops pushing
  towards its own goal and feels out where the arm will go, one trial direction per window at
  ``backout_speed``: the arm's own motion in the window (its seen displacement less the part the
  operator asked for: the robot's apparent direction), when that is at least 5 mm, else a random
  direction. After three trial directions in a row along which the arm went less than 5 mm,
  within ``backout_radius`` of the sub-goal it takes the arm's position as the sub-goal reached
  and goes on (closes the hand, lifts, ...; another attempt follows anyway if the grasp fails),
  farther away it steers to its own goal again. It also steers to its own goal again once the
  arm has been led ``backout_radius`` from where the yielding began.

Why these values (none was tuned to an outcome; they were fixed before any adaptive run):

* the window is the profile's ``stall_patience`` (1.5 s careful, 0.8 s aggressive): people expect
  a visible response to an action within about a second and give up waiting after one or two
  (Miller 1968; Nielsen 1993), i.e. about five visuomotor reaction times (0.2 to 0.35 s) to
  see that the arm does not come along; what is seen is ``reaction_delay`` old;
* "less than half of the asked motion": a clear failure to follow, far beyond the 5 to 20 %
  Weber fraction of visual speed discrimination (McKee 1981; De Bruyn and Orban 1988), so tremor
  and a filter that merely slows the arm do not read as rejection;
* 1 cm asked, 5 mm moved: the stall thresholds above (motion a person sees in the camera view);
* trial motions at ``backout_speed``: the profile's own deliberate corrective motion;
* three failed directions: if the robot still wanted to go somewhere, a direction-gated filter
  would follow about half of all random directions, so three misses in a row leave about a 1 in
  8 chance that it does; a person then concludes the arm is where the robot wants it;
* halving the yaw preference: splitting the difference, the plainest compromise, bounded.

With the tracker (``tracker_noise``) the operator compares the arm with its hand, so hand motions
the dead band swallows (below 1 cm/s per axis) read as the arm not following, as they would to a
person; this drives the stall back-outs of that profile without adaptation too.

All randomness comes from the ``numpy.random.Generator`` handed to the operator, so an episode is a
pure function of its seed.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field
from enum import Enum

import numpy as np
import numpy.typing as npt
from scipy.spatial.transform import Rotation
from we_common.geometry import clamp_norm, orientation_error, vector_norm

from sim_operator.errors import SimOperatorError
from sim_operator.jitter import TrackerJitter
from sim_operator.profiles import OperatorProfile
from sim_operator.task import OperatorTask
from sim_operator.tracker_noise import TrackerNoise, load_tracker_noise

__all__ = ["OperatorObservation", "OperatorPhase", "SimulatedOperator"]

FloatArray = npt.NDArray[np.float64]

#: Seconds an operator keeps closing before lifting anyway: the fingers may stop on the object
#: before reaching ``closed_opening``, and a person lifts once the hand has stopped closing.
_CLOSE_PATIENCE = 2.0
#: A stall: the arm moved less than _STALL_MOVED (m) while the operator asked for _STALL_ASKED (m).
_STALL_MOVED = 0.005
_STALL_ASKED = 0.01
#: The adaptive operator: the arm is not following when it moved less than this share of the
#: motion asked along the asked directions, and a trial direction failed after this many in a row
#: (module docstring, "Why these values").
_FOLLOW_SHARE = 0.5
_TRIAL_DIRECTIONS = 3


@dataclass(frozen=True)
class OperatorObservation:
    """What the operator sees at one control tick (base frame, m, quaternion ``[x, y, z, w]``)."""

    t: float
    ee_position: FloatArray
    ee_quaternion: FloatArray
    gripper_opening: float
    object_position: FloatArray
    bin_position: FloatArray


class OperatorPhase(Enum):
    """Where the operator is in the pick-and-place sequence."""

    REACH = "reach"
    DESCEND = "descend"
    CLOSE = "close"
    LIFT = "lift"
    CARRY = "carry"
    RELEASE = "release"
    DONE = "done"


@dataclass(frozen=True)
class _NotFollowing:
    """A window in which the arm did not follow: ``unasked`` (3,) m is its seen displacement less
    the part along the motion the operator asked for (the robot's apparent own motion)."""

    unasked: FloatArray


class _Following:
    """Whether the arm, as the operator sees it, follows the operator's own linear commands.

    Each tick pairs the seen displacement (seen pose now minus seen pose a tick ago, both
    ``lag`` ticks old) with the command that caused it, issued ``lag + 1`` ticks ago (the arm
    moves in the tick after a command); the last ``window`` pairs are judged.
    """

    def __init__(self, window: int, lag: int, dt: float) -> None:
        self.window, self.dt = window, dt
        self._commands: deque[FloatArray] = deque(maxlen=lag + 1)
        self._pairs: deque[tuple[FloatArray, FloatArray]] = deque(maxlen=window)
        self._previous: FloatArray | None = None

    def see(self, seen_position: FloatArray, history_full: bool) -> None:
        """The pose seen this tick (before this tick's command)."""
        full = len(self._commands) == self._commands.maxlen
        if history_full and self._previous is not None and full:
            self._pairs.append((seen_position - self._previous, self._commands[0]))
        self._previous = seen_position if history_full else None

    def commanded(self, v: FloatArray) -> None:
        """This tick's intended linear command (m/s)."""
        self._commands.append(np.array(v, dtype=np.float64))

    def clear(self) -> None:
        """Start a new window."""
        self._pairs.clear()

    def verdict(self) -> _NotFollowing | None:
        """Not following over a full window (which then starts afresh), else None."""
        if len(self._pairs) < self.window:
            return None
        asked = along = 0.0
        net, total = np.zeros(3), np.zeros(3)
        for moved, command in self._pairs:
            speed = vector_norm(command)
            asked += speed * self.dt
            net += moved
            total += command
            if speed > 0.0:
                along += float(np.dot(moved, command)) / speed
        if asked <= _STALL_ASKED or along >= _FOLLOW_SHARE * asked:
            return None
        self.clear()
        norm = vector_norm(total)
        asked_way = total / norm if norm > 0.0 else np.zeros(3)
        return _NotFollowing(unasked=net - max(float(np.dot(net, asked_way)), 0.0) * asked_way)


@dataclass
class _Episode:
    """Mutable per-episode state of the operator."""

    phase: OperatorPhase = OperatorPhase.REACH
    history: deque[OperatorObservation] = field(default_factory=deque)
    tremor: FloatArray = field(default_factory=lambda: np.zeros(6))
    backout_until: float = -math.inf
    backout_direction: FloatArray = field(default_factory=lambda: np.zeros(3))
    track: deque[tuple[FloatArray, float]] = field(default_factory=deque)
    stalls: int = 0
    overspeed_until: float = -math.inf
    phase_since: float = 0.0
    lift_point: FloatArray = field(default_factory=lambda: np.zeros(3))
    last_t: float | None = None
    regrasps: int = 0
    # the adaptive operator
    yaw_offset: float = 0.0
    retries: int = 0
    yields: int = 0
    trial: FloatArray | None = None  # the trial direction while yielding, else None
    trial_start: FloatArray = field(default_factory=lambda: np.zeros(3))
    yield_start: FloatArray = field(default_factory=lambda: np.zeros(3))
    failed_trials: int = 0
    retried: bool = False  # a retry since the last progress: the next rejection is yielded to
    settled: bool = False
    retry_until: float = -math.inf  # backing out to retry: the sub-goal is not judged meanwhile


class SimulatedOperator:
    """A seeded simulated operator: observations of the arm in, the action ``u_H`` (7,) out.

    Call :meth:`act` once per control tick with increasing ``t``. The operator keeps its own
    observation history for the reaction delay, so it must see every tick. ``adaptive`` turns on
    the adaptation of the module docstring; ``tracker_noise`` is the tracker's measured jitter for
    a profile with ``tracker`` (default: the committed measurement).
    """

    def __init__(
        self,
        profile: OperatorProfile,
        task: OperatorTask,
        rng: np.random.Generator,
        control_period: float,
        *,
        adaptive: bool = False,
        tracker_noise: TrackerNoise | None = None,
    ) -> None:
        if not math.isfinite(control_period) or control_period <= 0.0:
            raise SimOperatorError(f"control_period={control_period!r} s must be > 0")
        self.profile = profile
        self.task = task
        self.dt = float(control_period)
        self.adaptive = bool(adaptive)
        self._rng = rng
        self._delay_ticks = round(profile.reaction_delay / self.dt)
        self._s = _Episode(yaw_offset=profile.grasp_yaw_offset)
        self._goal_quaternion = self._preferred_grasp()
        self._following = _Following(
            max(1, round(profile.stall_patience / self.dt)), self._delay_ticks, self.dt
        )
        self._tracker: TrackerJitter | None = None
        if profile.tracker:
            # its own stream, so that the other draws are those of the profile without it
            noise = tracker_noise if tracker_noise is not None else load_tracker_noise()
            self._tracker = TrackerJitter(noise, rng.spawn(1)[0])

    @property
    def phase(self) -> OperatorPhase:
        """The operator's current phase."""
        return self._s.phase

    @property
    def finished(self) -> bool:
        """True once the operator has released the object over the bin (it does nothing more)."""
        return self._s.phase is OperatorPhase.DONE

    @property
    def stalls(self) -> int:
        """How often the operator found the arm not following and tried another motion."""
        return self._s.stalls

    @property
    def regrasps(self) -> int:
        """How often the operator went back to re-grasp after a missed or dropped object."""
        return self._s.regrasps

    @property
    def yields(self) -> int:
        """How often the adaptive operator began to yield near a sub-goal."""
        return self._s.yields

    @property
    def retries(self) -> int:
        """How often the adaptive operator backed out to retry another approach."""
        return self._s.retries

    @property
    def yielding(self) -> bool:
        """True while the adaptive operator feels out where the arm will go."""
        return self._s.trial is not None

    @property
    def bursting(self) -> bool:
        """Whether the last :meth:`act` fell in an over-fast burst (``overspeed_*``)."""
        return self._s.last_t is not None and self._s.last_t < self._s.overspeed_until

    def act(self, obs: OperatorObservation) -> FloatArray:
        """The operator's action ``u_H`` (7,) for this tick (m/s, rad/s, gripper m/s)."""
        s = self._s
        if s.last_t is not None and not obs.t > s.last_t:
            raise SimOperatorError(
                f"operator observation t={obs.t!r} s is not after {s.last_t!r} s"
            )
        seen_values = (obs.ee_position, obs.ee_quaternion, obs.gripper_opening,
                       obs.object_position, obs.bin_position)  # fmt: skip
        if not all(np.isfinite(value).all() for value in seen_values):
            raise SimOperatorError(f"operator observation at t={obs.t!r} s has a non-finite value")
        s.last_t = obs.t
        s.history.append(obs)
        while len(s.history) > self._delay_ticks + 1:
            s.history.popleft()
        seen = s.history[0]  # the pose observed reaction_delay ago
        p = self.profile
        if self.adaptive:
            self._following.see(seen.ee_position, len(s.history) == self._delay_ticks + 1)
        if obs.t >= s.retry_until:
            self._advance_phase(seen, obs.t)

        goal, want_open = self._goal(seen)
        bursting = obs.t < s.overspeed_until
        if not bursting and self._rng.random() < 1.0 - math.exp(-p.overspeed_rate * self.dt):
            s.overspeed_until = obs.t + p.overspeed_duration
            bursting = True
        boost = p.overspeed_factor if bursting else 1.0

        error = goal - seen.ee_position
        v = clamp_norm(p.gain * boost * error, p.max_speed * boost)
        distance = vector_norm(error)
        if obs.t < s.backout_until:
            v = s.backout_direction * p.backout_speed
        elif s.trial is not None:
            v = self._yield(seen, distance, v)
        elif (
            s.phase in (OperatorPhase.DESCEND, OperatorPhase.CARRY)
            and p.position_tolerance < distance < p.backout_radius
            and self._rng.random() < 1.0 - math.exp(-p.backout_rate * self.dt)
        ):
            s.backout_until = obs.t + p.backout_duration
            s.backout_direction = -error / distance
            v = s.backout_direction * p.backout_speed
        elif self.adaptive:
            v = self._adapt(seen, distance, obs.t, v)
        elif self._stalled(seen.ee_position, vector_norm(v)):
            s.stalls += 1
            direction = self._rng.standard_normal(3)
            direction[2] = abs(direction[2])
            s.backout_until = obs.t + p.backout_duration
            s.backout_direction = direction / vector_norm(direction)
            v = s.backout_direction * p.backout_speed

        w = clamp_norm(
            p.angular_gain * boost * orientation_error(seen.ee_quaternion, self._goal_quaternion),
            p.max_angular_speed * boost,
        )
        if s.phase is OperatorPhase.DONE:
            v, w = np.zeros(3), np.zeros(3)
        elif s.phase in (OperatorPhase.CLOSE, OperatorPhase.RELEASE):
            v = np.zeros(3)  # a person holds the hand still while grasping or letting go
        if self.adaptive:
            self._following.commanded(v)
        g = p.gripper_speed if want_open else -p.gripper_speed
        if want_open and seen.gripper_opening >= self.task.open_opening:
            g = 0.0
        u = np.concatenate([v, w, [g]])
        if s.phase is not OperatorPhase.DONE:
            u[:6] += self._tremor()
            if self._tracker is not None:
                u = self._tracker.publish(u + self._tracker.jitter(obs.t))
        return u

    def _adapt(
        self, seen: OperatorObservation, distance: float, now: float, v: FloatArray
    ) -> FloatArray:
        """The adaptive operator steering to its goal: yield near it, or back out and retry."""
        s, p = self._s, self.profile
        verdict = self._following.verdict()
        if verdict is None or p.stall_patience == 0.0:
            return v
        s.stalls += 1
        if distance <= p.backout_radius or s.retried:
            s.yields += 1
            s.failed_trials = 0
            s.yield_start = seen.ee_position.copy()
            return self._try_direction(seen, verdict)
        s.retries += 1
        s.yaw_offset /= 2.0
        self._goal_quaternion = self._preferred_grasp()
        if s.phase is OperatorPhase.DESCEND:
            self._enter(OperatorPhase.REACH, now, retrying=True)
        s.retried = True
        s.backout_until = s.retry_until = now + p.backout_duration
        s.backout_direction = np.array([0.0, 0.0, 1.0])
        return s.backout_direction * p.backout_speed

    def _yield(self, seen: OperatorObservation, distance: float, v: FloatArray) -> FloatArray:
        """The yielding operator's trial motion, or its own ``v`` once it stops yielding."""
        s, p = self._s, self.profile
        assert s.trial is not None  # only while yielding
        if vector_norm(seen.ee_position - s.yield_start) > p.backout_radius:
            return self._stop_yielding(v)  # the arm has been led far enough
        verdict = self._following.verdict()
        if verdict is None:
            return s.trial * p.backout_speed
        s.stalls += 1
        progress = float(np.dot(seen.ee_position - s.trial_start, s.trial))
        s.failed_trials = 0 if progress >= _STALL_MOVED else s.failed_trials + 1
        if s.failed_trials < _TRIAL_DIRECTIONS:
            return self._try_direction(seen, verdict)
        if distance > p.backout_radius:
            return self._stop_yielding(v)  # too far to be the sub-goal: its own way again
        s.settled = True  # the arm stays here: take it as the sub-goal reached
        return np.zeros(3)

    def _stop_yielding(self, v: FloatArray) -> FloatArray:
        self._s.trial = None
        self._following.clear()
        return v

    def _try_direction(self, seen: OperatorObservation, verdict: _NotFollowing) -> FloatArray:
        """Start a trial: the robot's apparent direction when the arm showed one, else random."""
        s = self._s
        if vector_norm(verdict.unasked) >= _STALL_MOVED:
            direction = verdict.unasked
        else:
            direction = self._rng.standard_normal(3)
        s.trial = direction / vector_norm(direction)
        s.trial_start = seen.ee_position.copy()
        return s.trial * self.profile.backout_speed

    def _preferred_grasp(self) -> FloatArray:
        """The grasp orientation the operator steers to: its yaw preference on the task's."""
        return (
            Rotation.from_rotvec([0.0, 0.0, self._s.yaw_offset])
            * Rotation.from_quat(self.task.grasp_quaternion)
        ).as_quat()

    def _stalled(self, seen_position: FloatArray, speed: float) -> bool:
        """True when the arm has not followed the operator's requests for ``stall_patience``."""
        p, track = self.profile, self._s.track
        if p.stall_patience == 0.0:
            return False
        track.append((seen_position, speed))
        window = max(1, round(p.stall_patience / self.dt))
        while len(track) > window + 1:
            track.popleft()
        if len(track) <= window:
            return False
        moved = vector_norm(track[-1][0] - track[0][0])
        asked = sum(v for _, v in list(track)[1:]) * self.dt
        if moved < _STALL_MOVED and asked > _STALL_ASKED:
            track.clear()
            return True
        return False

    def _tremor(self) -> FloatArray:
        p = self.profile
        if p.tremor == 0.0:
            return np.zeros(6)
        a = math.exp(-self.dt / p.tremor_tau)
        sigma = np.array([p.tremor] * 3 + [p.tremor / 0.1] * 3)
        self._s.tremor = a * self._s.tremor + math.sqrt(1.0 - a * a) * sigma * (
            self._rng.standard_normal(6)
        )
        return self._s.tremor

    def _grasp_point(self, obs: OperatorObservation) -> FloatArray:
        return obs.object_position + self.task.grasp_offset

    def _goal(self, obs: OperatorObservation) -> tuple[FloatArray, bool]:
        """Position goal (m) and whether the hand wants to be open, for the current phase."""
        t = self.task
        up = np.array([0.0, 0.0, 1.0])
        phase = self._s.phase
        if phase is OperatorPhase.REACH:
            return self._grasp_point(obs) + t.approach_height * up, True
        if phase is OperatorPhase.DESCEND:
            return self._grasp_point(obs), True
        if phase is OperatorPhase.CLOSE:
            return self._grasp_point(obs), False
        if phase is OperatorPhase.LIFT:
            return self._s.lift_point, False
        if phase is OperatorPhase.CARRY:
            return obs.bin_position + t.place_offset, False
        return obs.ee_position.copy(), True  # RELEASE and DONE: stay, open

    def _advance_phase(self, obs: OperatorObservation, now: float) -> None:
        s, t, tol = self._s, self.task, self.profile.position_tolerance
        phase = s.phase
        goal, _ = self._goal(obs)
        # settled: the yielding operator takes where the arm stays as the sub-goal reached
        reached = vector_norm(goal - obs.ee_position) < tol or s.settled
        # Held as a person sees it: the object still at the hand, and the fingers not wide open.
        held = (
            vector_norm(self._grasp_point(obs) - obs.ee_position) < t.grasp_hold
            and obs.gripper_opening < t.open_opening
        )
        nxt = phase
        if phase is OperatorPhase.REACH and reached:
            nxt = OperatorPhase.DESCEND
        elif phase is OperatorPhase.DESCEND and reached:
            nxt = OperatorPhase.CLOSE
        elif phase is OperatorPhase.CLOSE and (
            obs.gripper_opening <= t.closed_opening or now - s.phase_since > _CLOSE_PATIENCE
        ):
            s.lift_point = self._grasp_point(obs) + t.lift_height * np.array([0.0, 0.0, 1.0])
            nxt = OperatorPhase.LIFT
        elif phase in (OperatorPhase.LIFT, OperatorPhase.CARRY) and not held:
            s.regrasps += 1
            nxt = OperatorPhase.REACH
        elif phase is OperatorPhase.LIFT and reached:
            nxt = OperatorPhase.CARRY
        elif phase is OperatorPhase.CARRY and reached:
            nxt = OperatorPhase.RELEASE
        elif phase is OperatorPhase.RELEASE and obs.gripper_opening >= t.open_opening:
            nxt = OperatorPhase.DONE
        if nxt is not phase:
            self._enter(nxt, now)

    def _enter(self, phase: OperatorPhase, now: float, *, retrying: bool = False) -> None:
        """Start ``phase``: a new sub-goal, so no back-out, trial or judgement carries over.

        Any step but the descent after the approach point, and but a retry, is progress: the
        next rejection is retried again before it is yielded to.
        """
        s = self._s
        if not retrying and phase is not OperatorPhase.DESCEND:
            s.retried = False
        s.phase = phase
        s.phase_since = now
        s.backout_until = -math.inf
        s.track.clear()
        s.trial = None
        s.settled = False
        self._following.clear()
