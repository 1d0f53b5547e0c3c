"""The hand tracker's jitter on a steady hand, as measured: the data model and its loader.

The measurement itself (real photographs through the real hand tracker) is
``we_evaluation.tracker_noise`` (``make tracker-noise``), which writes the committed result
``sim_operator/data/tracker_noise.json`` (:data:`DATA_PATH`); the operator's ``tracker_noise``
profile (:class:`sim_operator.jitter.TrackerJitter`) reads it with :func:`load_tracker_noise`.
Per axis of u_H = [vx, vy, vz (m/s), wx, wy, wz (rad/s), gripper (m/s)] in the robot base frame.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Mapping
from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Any

from sim_operator.errors import SimOperatorError

__all__ = [
    "AXES",
    "DATA_PATH",
    "SCHEMA",
    "UNITS",
    "ConditionJitter",
    "JitterStats",
    "TrackerNoise",
    "load_tracker_noise",
    "tracker_noise_from_document",
]

AXES: tuple[str, ...] = ("vx", "vy", "vz", "wx", "wy", "wz", "gripper")
"""The axes of u_H, in order: m/s, m/s, m/s, rad/s, rad/s, rad/s, m/s (robot base frame)."""

UNITS: Mapping[str, str] = dict(zip(AXES, ("m/s",) * 3 + ("rad/s",) * 3 + ("m/s",), strict=True))

DATA_PATH = Path(__file__).with_name("data") / "tracker_noise.json"
"""The committed measurement, in the source tree (the default output of the measurement)."""

SCHEMA = 1
STATS: tuple[str, ...] = ("std", "rms", "step_std", "step_rms", "zero_share")
"""The statistics of :class:`JitterStats`, in the document's order."""


@dataclass(frozen=True)
class JitterStats:
    """Per-axis statistics of one signal over the steady steps, each a tuple in `AXES` order.

    std, rms: of u (m/s or rad/s). step_std, step_rms: of the per-step change du (m/s or rad/s
    per step of 1 / rate_hz). zero_share: share of steady steps where the component is exactly 0.
    """

    std: tuple[float, ...]
    rms: tuple[float, ...]
    step_std: tuple[float, ...]
    step_rms: tuple[float, ...]
    zero_share: tuple[float, ...]

    def lag1_correlation(self) -> tuple[float, ...]:
        """Per axis, rho_1 = 1 - step_std^2 / (2 std^2): the correlation of u_k with u_{k-1}
        (NaN where std is 0). Negative for the raw twist: it differentiates position noise."""
        return tuple(
            1.0 - d * d / (2.0 * s * s) if s > 0.0 else math.nan
            for s, d in zip(self.std, self.step_std, strict=True)
        )


@dataclass(frozen=True)
class ConditionJitter:
    """One condition pooled over the photographs.

    image_noise_dn: sigma of the sensor noise (DN, 0: identical frames). photos, steady_steps:
    how many photographs and steady steps the numbers pool. raw: before the dead band (the
    jitter an operator model needs). published: u_H as published. dead_band_share: per axis,
    the share of steady steps the dead band zeroed (published zero, raw not).
    """

    image_noise_dn: float
    photos: int
    steady_steps: int
    raw: JitterStats
    published: JitterStats
    dead_band_share: tuple[float, ...]


@dataclass(frozen=True)
class TrackerNoise:
    """The tracker's jitter on a steady hand (see the module docstring for the method).

    sensor_noise: frames with sensor noise (the tracker's noise as an operator would see it).
    identical_frames: the noise off (MediaPipe's own share). rate_hz: frame rate of the steps.
    provenance: photographs, noise model, tracker parameters, versions, date, command.
    """

    sensor_noise: ConditionJitter
    identical_frames: ConditionJitter
    rate_hz: float
    provenance: Mapping[str, Any]


def load_tracker_noise(path: str | os.PathLike[str] | None = None) -> TrackerNoise:
    """The measurement in `path` (default: the committed ``sim_operator/data/tracker_noise.json``).

    SimOperatorError names a missing file, bad JSON or a missing, non-finite or negative value.
    """
    source: Any = (
        Path(path)
        if path is not None
        else resources.files("sim_operator").joinpath("data", "tracker_noise.json")
    )
    try:
        document = json.loads(source.read_text(encoding="utf-8"))
    except (OSError, ValueError) as err:
        raise SimOperatorError(
            f"cannot read the tracker noise file {str(source)!r}: {err}"
        ) from err
    return tracker_noise_from_document(document)


def tracker_noise_from_document(document: Mapping[str, Any]) -> TrackerNoise:
    """The `TrackerNoise` of a document as :func:`measure` returns and :func:`main` writes."""
    if not isinstance(document, Mapping) or document.get("schema") != SCHEMA:
        found = document.get("schema") if isinstance(document, Mapping) else type(document).__name__
        raise SimOperatorError(f"tracker noise document must have schema {SCHEMA}, got {found!r}")
    conditions = _field(document, "conditions", "")
    return TrackerNoise(
        sensor_noise=_condition(_field(conditions, "sensor_noise", "conditions"), "sensor_noise"),
        identical_frames=_condition(
            _field(conditions, "identical_frames", "conditions"), "identical_frames"
        ),
        rate_hz=_number(_field(document, "rate_hz", ""), "rate_hz"),
        provenance=dict(_field(document, "provenance", "")),
    )


def _field(mapping: Any, key: str, where: str) -> Any:
    if not isinstance(mapping, Mapping) or key not in mapping:
        raise SimOperatorError(
            f"tracker noise document: {where + '.' if where else ''}{key} missing"
        )
    return mapping[key]


def _number(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise SimOperatorError(f"tracker noise document: {where} = {value!r} is not a number")
    if not math.isfinite(value) or value < 0.0:
        raise SimOperatorError(f"tracker noise document: {where} = {value!r} must be finite, >= 0")
    return float(value)


def _per_axis(mapping: Any, stat: str, where: str) -> tuple[float, ...]:
    return tuple(
        _number(_field(_field(mapping, axis, where), stat, f"{where}.{axis}"), f"{where}.{axis}")
        for axis in AXES
    )


def _stats(mapping: Any, where: str) -> JitterStats:
    return JitterStats(**{stat: _per_axis(mapping, stat, where) for stat in STATS})


def _condition(mapping: Any, name: str) -> ConditionJitter:
    where = f"conditions.{name}"
    return ConditionJitter(
        image_noise_dn=_number(_field(mapping, "image_noise_dn", where), f"{where}.image_noise_dn"),
        photos=int(_number(_field(mapping, "photos", where), f"{where}.photos")),
        steady_steps=int(_number(_field(mapping, "steady_steps", where), f"{where}.steady_steps")),
        raw=_stats(_field(mapping, "raw", where), f"{where}.raw"),
        published=_stats(_field(mapping, "published", where), f"{where}.published"),
        dead_band_share=tuple(
            _number(_field(_field(mapping, "dead_band_share", where), a, where), f"{where}.{a}")
            for a in AXES
        ),
    )
