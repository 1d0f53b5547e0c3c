"""The plot of a live run's episodes, from its bag (rosbags and matplotlib, no ROS).

One PNG per episode of the bag's ``task_status`` (``episode_<n>.png``, ``n`` sim_robot's episode
number): on the left the top view (x, y in ``panda_link0``, m) of the end-effector path
(``ee_pose``) with the object's start (the object pose topic when recorded, else the holder of
the scene layout) and the bin; on the right the linear part of the three twists against time, one
row per axis: the operator's ``u_H`` (``human_twist``), the planner's ``u_R`` (``robot_twist``)
and the filter's ``u_con`` (``filtered_twist``). A message belongs to the episode whose
``task_status`` log times span its log time. The title gives the episode's outcome and duration.
"""

from __future__ import annotations

import json
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from sim_robot.config import SceneLayout
from we_bags.bag_io import bag_topics, read_bag
from we_common.interfaces import (
    EE_POSE,
    FILTERED_TWIST,
    HUMAN_TWIST,
    OBJECT_POSE,
    ROBOT_TWIST,
    TASK_STATUS,
)

from we_bringup.errors import BringupError
from we_bringup.pipeline import NAMESPACE

__all__ = ["EpisodeSeries", "episode_series", "plot_episodes"]

NS_PER_S = 1_000_000_000
TWISTS = (
    (HUMAN_TWIST, "u_H (operator)"),
    (ROBOT_TWIST, "u_R (planner)"),
    (FILTERED_TWIST, "u_con (filter)"),
)
OBJECT_POSE_TOPICS = (OBJECT_POSE,)  # sim_robot's object pose, when the bag has it


@dataclass
class EpisodeSeries:
    """One episode's samples from the bag: log times (s, from the episode's first status)."""

    episode: int
    start_ns: int
    end_ns: int
    status: dict[str, Any]
    ee: list[tuple[float, float, float]] = field(default_factory=list)
    object_xy: tuple[float, float] | None = None
    twists: dict[str, list[tuple[float, float, float, float]]] = field(default_factory=dict)

    @property
    def outcome(self) -> str:
        if self.status.get("success"):
            return "success"
        if self.status.get("failed"):
            return str(self.status.get("failure_reason") or "failure")
        return "running"


def episode_series(path: str | os.PathLike[str], namespace: str = NAMESPACE) -> list[EpisodeSeries]:
    """The episodes of the bag at ``path``, in order; :class:`BringupError` if it cannot be
    read or has no ``task_status``."""
    ns = namespace.rstrip("/")
    status_topic = f"{ns}/{TASK_STATUS}"
    try:
        types = bag_topics(path)
        spans: dict[int, list[Any]] = {}
        statuses = {status_topic: types[status_topic]} if status_topic in types else {}
        for record in read_bag(path, statuses):
            try:
                status = json.loads(record.msg.data)
                episode = int(status["episode"])
            except (ValueError, KeyError, TypeError):
                continue
            span = spans.setdefault(episode, [record.log_time_ns, record.log_time_ns, status])
            span[1], span[2] = record.log_time_ns, status
        if not spans:
            raise BringupError(f"the bag {str(path)!r} has no task_status")
        series = [EpisodeSeries(k, s, e, st) for k, (s, e, st) in sorted(spans.items())]
        wanted = {f"{ns}/{EE_POSE}", *(f"{ns}/{t}" for t, _ in TWISTS)}
        wanted |= {f"{ns}/{t}" for t in OBJECT_POSE_TOPICS}
        chosen = {t: m for t, m in types.items() if t in wanted}
        for record in read_bag(path, chosen):
            episode = next(
                (s for s in series if s.start_ns <= record.log_time_ns <= s.end_ns), None
            )
            if episode is None:
                continue
            name = record.topic[len(ns) + 1 :]
            t = (record.log_time_ns - episode.start_ns) / NS_PER_S
            if name == EE_POSE:
                p = record.msg.pose.position
                episode.ee.append((float(p.x), float(p.y), float(p.z)))
            elif name in OBJECT_POSE_TOPICS:
                if episode.object_xy is None:
                    pose = getattr(record.msg, "pose", record.msg)
                    p = getattr(pose, "position", None) or pose.pose.position
                    episode.object_xy = (float(p.x), float(p.y))
            else:
                v = record.msg.twist.linear
                episode.twists.setdefault(name, []).append((t, float(v.x), float(v.y), float(v.z)))
    except BringupError:
        raise
    except Exception as err:  # a bag library error: name the bag
        raise BringupError(f"cannot read the bag {str(path)!r}: {err}") from err
    return series


def plot_episodes(
    bag: str | os.PathLike[str],
    folder: Path,
    namespace: str = NAMESPACE,
    layout: SceneLayout | None = None,
) -> list[Path]:
    """Write ``folder/episode_<n>.png`` for every episode of ``bag``; the paths written."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    layout = layout or SceneLayout()
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    for series in episode_series(bag, namespace):
        fig = plt.figure(figsize=(11, 5.5), dpi=90)
        grid = fig.add_gridspec(3, 2, width_ratios=(1.0, 1.4))
        top = fig.add_subplot(grid[:, 0])
        ee = np.asarray(series.ee, dtype=np.float64).reshape(-1, 3)
        if len(ee):
            top.plot(ee[:, 0], ee[:, 1], "-", color="tab:blue", label="end effector")
            top.plot(*ee[0, :2], "o", color="tab:blue")
        obj = series.object_xy or tuple(layout.holder_position)
        top.plot(*obj, "s", color="tab:orange", markersize=9, label="object (start)")
        bx, by = layout.bin_position
        half = 0.3 * layout.bin_scale
        top.add_patch(
            plt.Rectangle((bx - half, by - half), 2 * half, 2 * half, fill=False, color="tab:green")
        )
        top.plot(bx, by, "+", color="tab:green", label="bin")
        top.set_xlabel("x (m, panda_link0)")
        top.set_ylabel("y (m)")
        top.set_aspect("equal", adjustable="datalim")
        top.legend(loc="best", fontsize=8)
        top.set_title("top view")
        for axis, label in enumerate(("v_x", "v_y", "v_z")):
            ax = fig.add_subplot(grid[axis, 1])
            for topic, name in TWISTS:
                samples = np.asarray(series.twists.get(topic, []), dtype=np.float64).reshape(-1, 4)
                if len(samples):
                    ax.plot(samples[:, 0], samples[:, 1 + axis], linewidth=1.0, label=name)
            ax.set_ylabel(f"{label} (m/s)")
            if axis == 0:
                ax.legend(loc="upper right", fontsize=7, ncol=3)
            if axis == 2:
                ax.set_xlabel("time since the episode's start (s)")
        elapsed = float(series.status.get("elapsed", 0.0))
        fig.suptitle(f"episode {series.episode}: {series.outcome} after {elapsed:.1f} s")
        fig.tight_layout()
        path = folder / f"episode_{series.episode}.png"
        fig.savefig(path)
        plt.close(fig)
        paths.append(path)
    return paths
