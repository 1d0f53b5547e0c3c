"""The operator's input from a recording, e.g. the hand tracker's ``human_twist``/``human_gripper``.

A drop-in for :class:`~sim_operator.operator.SimulatedOperator` in an episode: ``act``
returns the recorded action in force at the episode's time (zero-order hold, as the filter node
holds the latest message). The recording is open loop: it does not react to the arm, so it fits
recordings made against the same scene (for example a person teleoperating the ``sim_robot``
node through the hand tracker, recorded with ``ros2 bag record``).

Time line: episode time 0 is the first ``human_twist`` message; a twist's time is its header
stamp (its log time when the stamp is zero), a gripper message's its log time (std_msgs/Float64
has no header). After the last twist the operator has let go: zero action, ``finished``.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import numpy.typing as npt
from sim_operator.operator import OperatorObservation
from sim_robot.config import BASE_FRAME
from we_bags.bag_io import FLOAT64, TWIST, TWIST_STAMPED, bag_topics, read_bag
from we_filter.errors import WEFilterError
from we_filter.stamped import NS_PER_S, stamp_to_ns

from we_evaluation.errors import EvaluationError

__all__ = ["RecordedOperator"]

FloatArray = npt.NDArray[np.float64]

#: How long after the last recorded twist it still holds (s): the filter node's dead-man.
HOLD_AFTER_END = 0.2


def _topic(topics: dict[str, str], name: str, given: str | None) -> str | None:
    """``given``, else the one topic called ``name`` in any namespace (``/teleop/`` first)."""
    if given is not None:
        if given not in topics:
            raise EvaluationError(f"topic {given!r} is not in the bag; it has {sorted(topics)}")
        return given
    matches = sorted(t for t in topics if t == f"/{name}" or t.endswith(f"/{name}"))
    if f"/teleop/{name}" in matches:
        return f"/teleop/{name}"
    if len(matches) > 1:
        raise EvaluationError(f"several {name} topics in the bag ({matches}); name one")
    return matches[0] if matches else None


class RecordedOperator:
    """Recorded operator actions ``u_H`` (7,) replayed on the episode's clock."""

    def __init__(
        self,
        twist_times: npt.ArrayLike,
        twists: npt.ArrayLike,
        gripper_times: npt.ArrayLike = (),
        grippers: npt.ArrayLike = (),
    ) -> None:
        t = np.asarray(twist_times, dtype=np.float64).reshape(-1)
        v = np.asarray(twists, dtype=np.float64).reshape(len(t), -1) if len(t) else np.zeros((0, 6))
        tg = np.asarray(gripper_times, dtype=np.float64).reshape(-1)
        g = np.asarray(grippers, dtype=np.float64).reshape(-1)
        if len(t) == 0:
            raise EvaluationError("a recorded operator needs at least one human_twist message")
        if v.shape != (len(t), 6):
            raise EvaluationError(f"recorded twists must be (N, 6), got {v.shape}")
        if g.shape != tg.shape:
            raise EvaluationError(f"{len(tg)} gripper times but {len(g)} gripper values")
        for name, arr in (("twist times", t), ("twists", v), ("gripper times", tg),
                          ("gripper values", g)):  # fmt: skip
            if not np.all(np.isfinite(arr)):
                raise EvaluationError(f"recorded {name} contain NaN or inf")
        for name, arr in (("twist", t), ("gripper", tg)):
            if np.any(np.diff(arr) < 0.0):
                raise EvaluationError(f"recorded {name} times go backwards")
        self._t, self._v, self._tg, self._g = t, v, tg, g
        self._now = -np.inf

    @classmethod
    def from_bag(
        cls,
        path: str | os.PathLike[str],
        *,
        twist_topic: str | None = None,
        gripper_topic: str | None = None,
    ) -> RecordedOperator:
        """Read ``human_twist`` (TwistStamped or Twist) and ``human_gripper`` (Float64) from the
        rosbag2 at ``path``; topics are found by name in any namespace unless given.

        Raises:
            EvaluationError: no such bag, no ``human_twist`` topic, a twist in another frame than
                ``panda_link0``, or an unreadable bag.
        """
        path = Path(path)
        try:
            topics = bag_topics(path)
            twist = _topic(topics, "human_twist", twist_topic)
            if twist is None:
                raise EvaluationError(
                    f"bag {str(path)!r} has no human_twist topic; it has {sorted(topics)}"
                )
            gripper = _topic(topics, "human_gripper", gripper_topic)
            wanted = {twist: (TWIST_STAMPED, TWIST)}
            if gripper is not None:
                wanted[gripper] = FLOAT64
            times: list[int] = []
            twists: list[list[float]] = []
            gtimes: list[int] = []
            grips: list[float] = []
            for rec in read_bag(path, wanted, required=[twist]):
                if rec.topic == twist:
                    msg = rec.msg
                    stamp = rec.log_time_ns
                    if rec.msgtype == TWIST_STAMPED:
                        frame = msg.header.frame_id
                        if frame and frame != BASE_FRAME:
                            raise EvaluationError(
                                f"recorded human_twist is in frame {frame!r}, not {BASE_FRAME!r}"
                            )
                        stamp = stamp_to_ns(msg.header.stamp) or stamp
                        msg = msg.twist
                    times.append(stamp)
                    twists.append([msg.linear.x, msg.linear.y, msg.linear.z,
                                   msg.angular.x, msg.angular.y, msg.angular.z])  # fmt: skip
                else:
                    gtimes.append(rec.log_time_ns)
                    grips.append(float(rec.msg.data))
        except WEFilterError as err:
            raise EvaluationError(f"cannot read operator bag {str(path)!r}: {err}") from err
        if not times:
            raise EvaluationError(f"bag {str(path)!r} has no {twist} messages")
        order = np.argsort(np.asarray(times), kind="stable")
        origin = times[order[0]]
        t = (np.asarray(times, dtype=np.int64)[order] - origin) / NS_PER_S
        tg = (np.asarray(gtimes, dtype=np.int64) - origin) / NS_PER_S
        return cls(t, np.asarray(twists)[order], tg, grips)

    @property
    def duration(self) -> float:
        """Time (s) of the last recorded twist on the episode's clock."""
        return float(self._t[-1])

    @property
    def finished(self) -> bool:
        """True once the recording has ended (and its last twist no longer holds)."""
        return self._now > self.duration + HOLD_AFTER_END

    def act(self, obs: OperatorObservation) -> FloatArray:
        """The recorded action in force at ``obs.t`` (s): twist and gripper held from their last
        message; zero before the first message of each and after the recording has ended."""
        t = float(obs.t)
        if not t > self._now:
            raise EvaluationError(f"operator observation t={t!r} s is not after {self._now!r} s")
        self._now = t
        u = np.zeros(7)
        k = int(np.searchsorted(self._t, t, side="right")) - 1
        if k >= 0 and not self.finished:
            u[:6] = self._v[k]
            j = int(np.searchsorted(self._tg, t, side="right")) - 1
            if j >= 0:
                u[6] = self._g[j]
        return u
