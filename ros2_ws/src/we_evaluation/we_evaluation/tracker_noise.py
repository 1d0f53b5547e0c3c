"""How much the hand tracker jitters on a steady hand: measured on real frames, real tracker.

A steady hand is one photograph of an open palm held still. A camera never delivers the same
pixels twice, so the photograph becomes a stream of ``frames`` frames at ``rate_hz`` (30 Hz),
each with fresh sensor noise, and goes through the tracker exactly as the ``hand_tracker`` node
runs it: ``settings_from_parameters({})`` (every node parameter at its default), MediaPipe Hands
in tracking mode, one ``HandTrackerSession.on_frame`` per frame. The same is done with the noise
off (the identical frame every time), which shows what MediaPipe alone does: its tracking feeds
each frame's landmarks back as the next frame's region of interest, so even identical frames do
not give identical landmarks.

**Frames.** Each photograph is framed as a 640x480 webcam frame in which the palm appears at the
working distance ``working_distance_m`` (0.5 m, a hand in front of a laptop webcam) under the
tracker's own pinhole model: palm size s = f * palm_size_m / Z0 pixels with
f = 640 / (2 tan(horizontal_fov_deg / 2)), i.e. 89 px at the defaults. The photograph is scaled
about the palm centre (found once by MediaPipe in static-image mode) by s / s_photo, the palm
centred in the frame, cubic interpolation, borders reflected. Without this, each photograph's
jitter in metres would scale with whatever depth its palm size implies (0.6 m to 2.5 m in
``hands/four``). The hand's texture is the photograph's (scaled up 2x to 5x): fine detail a
real close-up would show is missing, and how that changes MediaPipe's jitter is not measured.

**Sensor noise.** Additive Gaussian temporal noise, independent per pixel, channel and frame:
x' = clip(round(x + n), 0, 255), n ~ N(0, sigma^2), sigma = ``noise_dn`` (2 DN of 8 bits). Why
2 DN: a consumer webcam sensor (1 to 3 um pixels, full well a few thousand electrons) under
indoor light runs at raised analogue gain, where shot noise at mid grey is of order 3 to 6 DN
before the camera's own denoising and 1 to 3 DN after it (signal-to-noise ratio of 33 to 42 dB
at mid grey); 2 DN is the middle of that range. These are estimates for the class of camera,
not a measurement of one. The result depends on it: with 1 DN and 4 DN (``--noise-dn``, 150
frames a run) the raw std is about 0.7 and 1.6 times that at 2 DN. Not modelled: the signal
dependence of shot noise, the spatial correlation of demosaicking and denoising, (M)JPEG
compression, and motion of the image: a sub-pixel shift of the hand would be the operator's
tremor, which the operator model has as its own term, and belongs to the hand, not the tracker.

**Statistics.** Per axis of u_H = [vx, vy, vz (m/s), wx, wy, wz (rad/s), gripper (m/s)] in the
robot base frame: the published command (after the dead band) and the raw one (the same tracker,
same landmarks, dead bands set to zero: what the dead band hides). A step is steady when the
clutch is engaged, the step is not the anchor and more than ``settle_steps`` steps have passed
since the anchor (0.5 s: on a still hand MediaPipe's landmarks converge for about ten frames
after the clutch engages, a transient of the hand appearing, not jitter of a hand held still).
Over the steady steps: std (about each photograph's own mean, pooled over photographs), RMS,
the same two of the per-step change du_k = u_k - u_{k-1} (between consecutive steady steps),
the share of steps where a component is exactly zero and the share where the dead band made it
zero (published zero, raw not). The raw twist differentiates a smoothed but still noisy pose,
so consecutive steps are anti-correlated (`JitterStats.lag1_correlation` < 0): the step change
is larger than the std, unlike in a first-order low-pass (Ornstein-Uhlenbeck) noise.

Regenerate the committed result (about 5 minutes on 2 cores)::

    python -m we_evaluation.tracker_noise          # writes sim_operator/data/tracker_noise.json

and read it with :func:`sim_operator.tracker_noise.load_tracker_noise` (the data model lives
there, with the operator model that uses it; its names are re-exported here).
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import hashlib
import json
import math
import os
import platform
import shlex
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
from hand_tracker.detector import HandLandmarks, MediaPipeHandDetector
from hand_tracker.errors import HandTrackerError
from hand_tracker.palm import focal_length_px
from hand_tracker.parameters import HandTrackerSettings, settings_from_parameters
from hand_tracker.session import HandTrackerSession
from hand_tracker.tracker import HandTracker
from sim_operator.tracker_noise import (
    AXES,
    DATA_PATH,
    SCHEMA,
    STATS,
    UNITS,
    ConditionJitter,
    JitterStats,
    TrackerNoise,
    load_tracker_noise,
    tracker_noise_from_document,
)

from we_evaluation.errors import EvaluationError

__all__ = [
    "AXES",
    "CONDITIONS",
    "DATA_PATH",
    "ConditionJitter",
    "JitterStats",
    "TrackerNoise",
    "default_photos_folder",
    "load_tracker_noise",
    "main",
    "measure",
    "tracker_noise_from_document",
]

CONDITIONS: tuple[str, ...] = ("sensor_noise", "identical_frames")
"""The two runs of every photograph: with the sensor noise, and the identical frame each time."""

FRAME_SIZE = (640, 480)
_PHOTO_SUFFIXES = (".jpg", ".jpeg", ".png", ".bmp")

FloatArray = npt.NDArray[np.float64]
Frame = npt.NDArray[np.uint8]


# --- frames --------------------------------------------------------------------------------


def default_photos_folder() -> Path | None:
    """``hands/four`` of the shared data (``$WE_SHARED_DIR``, else ``../shared`` beside the
    repository root); None when it is not there."""
    shared = os.environ.get("WE_SHARED_DIR")
    root = Path(shared) if shared else Path(__file__).resolve().parents[4].parent / "shared"
    folder = root / "data" / "hands" / "four"
    return folder if folder.is_dir() else None


def _frame_photo(
    image: Frame, hand: HandLandmarks, settings: HandTrackerSettings, working_distance_m: float
) -> tuple[Frame, float, float]:
    """The 640x480 frame of `image` with the palm centred at the working distance; the scale
    factor applied and the palm size (px) in the photograph."""
    import cv2

    height, width = image.shape[:2]
    pose = settings.palm.estimate(hand.points, (width, height))
    f = focal_length_px(FRAME_SIZE[0], settings.palm.horizontal_fov_deg)
    scale = f * settings.palm.palm_size_m / working_distance_m / pose.palm_size_px
    cx, cy = pose.centre_px
    warp = np.array(
        [[scale, 0.0, FRAME_SIZE[0] / 2 - scale * cx], [0.0, scale, FRAME_SIZE[1] / 2 - scale * cy]]
    )
    frame = cv2.warpAffine(
        image, warp, FRAME_SIZE, flags=cv2.INTER_CUBIC, borderMode=cv2.BORDER_REFLECT_101
    )
    return frame, float(scale), float(pose.palm_size_px)


def _noisy_frames(
    frame: Frame, count: int, noise_dn: float, rng: np.random.Generator
) -> Iterator[Frame]:
    """`count` frames: `frame` plus fresh Gaussian sensor noise (sigma `noise_dn` DN) each."""
    base = frame.astype(np.float32)
    for _ in range(count):
        if noise_dn == 0.0:
            yield frame
            continue
        noise = rng.standard_normal(frame.shape, dtype=np.float32) * np.float32(noise_dn)
        yield np.clip(np.rint(base + noise), 0, 255).astype(np.uint8)


# --- one run -------------------------------------------------------------------------------


class _RecordingDetector:
    """MediaPipe as the node builds it, keeping the last landmarks for the raw twin tracker."""

    def __init__(self, settings: HandTrackerSettings) -> None:
        self._detector = MediaPipeHandDetector(static_image_mode=False, config=settings.detector)
        self.last: HandLandmarks | None = None

    def detect(self, frame_rgb: Frame) -> HandLandmarks | None:
        self.last = self._detector.detect(frame_rgb)
        return self.last

    def close(self) -> None:
        self._detector.close()


@dataclass(frozen=True)
class _Run:
    """One photograph, one condition: per frame (N rows) the commands and the step kinds."""

    published: FloatArray  # (N, 7)
    raw: FloatArray  # (N, 7)
    detected: npt.NDArray[np.bool_]
    anchored: npt.NDArray[np.bool_]
    steady: npt.NDArray[np.bool_]
    depth_m: FloatArray  # smoothed palm depth, NaN when not detected
    palm_px: FloatArray  # per-frame palm size (px), NaN when not detected
    aperture_saturated: npt.NDArray[np.bool_]


def _run(
    frames: Iterator[Frame], settings: HandTrackerSettings, rate_hz: float, settle_steps: int
) -> _Run:
    """Feed `frames` through the node's session and through a twin tracker without dead band."""
    detector = _RecordingDetector(settings)
    session = HandTrackerSession(settings.tracker(detector), settings.session)
    no_dead_band = dataclasses.replace(
        settings.mapping, dead_band_linear=0.0, dead_band_angular=0.0, dead_band_gripper=0.0
    )
    twin = HandTracker(detector, settings.palm, no_dead_band, settings.smoothing, settings.clutch)
    rows: list[tuple[Any, ...]] = []
    since_anchor = -1
    try:
        for k, frame in enumerate(frames):
            stamp_ns = round((k + 1) * 1e9 / rate_hz)
            out = session.on_frame(frame, stamp_ns)
            if out.observation is None:
                raise EvaluationError(f"the tracker refused frame {k}: {out.refusal}")
            obs = out.observation
            size = (frame.shape[1], frame.shape[0])
            raw = twin.process_landmarks(detector.last, size, int(stamp_ns) * 1e-9)
            if obs.detected and not np.array_equal(raw.position, obs.position):
                raise EvaluationError(f"frame {k}: the raw twin tracker diverged from the node's")
            since_anchor = 0 if obs.anchored else since_anchor + 1 if out.tracked else -1
            pose = settings.palm.estimate(obs.landmarks.points, size) if obs.detected else None
            rows.append(
                (
                    [*out.twist, out.gripper_velocity],
                    [*raw.twist, raw.gripper_velocity],
                    obs.detected,
                    obs.anchored,
                    out.tracked and since_anchor > settle_steps,
                    obs.position[2],
                    math.nan if pose is None else pose.palm_size_px,
                    pose is not None and pose.aperture in (0.0, 1.0),
                )
            )
    except HandTrackerError as err:
        raise EvaluationError(f"the hand tracker failed: {err}") from err
    finally:
        detector.close()
    columns = list(zip(*rows, strict=True))
    return _Run(
        published=np.array(columns[0], dtype=np.float64),
        raw=np.array(columns[1], dtype=np.float64),
        detected=np.array(columns[2], dtype=bool),
        anchored=np.array(columns[3], dtype=bool),
        steady=np.array(columns[4], dtype=bool),
        depth_m=np.array(columns[5], dtype=np.float64),
        palm_px=np.array(columns[6], dtype=np.float64),
        aperture_saturated=np.array(columns[7], dtype=bool),
    )


# --- statistics ----------------------------------------------------------------------------


def _steady_values(u: FloatArray, steady: npt.NDArray[np.bool_]) -> tuple[FloatArray, FloatArray]:
    """u at the steady steps, and du_k = u_k - u_{k-1} where steps k - 1 and k are both steady."""
    both = steady[1:] & steady[:-1]
    return u[steady], (u[1:] - u[:-1])[both]


def _step_pairs(steady: npt.NDArray[np.bool_]) -> int:
    """How many per-step changes the steady steps give (pairs of consecutive steady steps)."""
    return int((steady[1:] & steady[:-1]).sum())


def _pooled(groups: Sequence[FloatArray]) -> tuple[FloatArray, FloatArray]:
    """Per axis: std about each group's own mean, pooled (ddof 1 per group), and RMS."""
    squares = sum(((g - g.mean(axis=0)) ** 2).sum(axis=0) for g in groups if len(g))
    dof = sum(max(len(g) - 1, 0) for g in groups)
    values = np.concatenate(groups)
    return np.sqrt(squares / dof), np.sqrt((values**2).mean(axis=0))


def _signal_stats(runs: Sequence[_Run], signal: str) -> dict[str, dict[str, float]]:
    values, steps = zip(*(_steady_values(getattr(r, signal), r.steady) for r in runs), strict=True)
    std, rms = _pooled(values)
    step_std, step_rms = _pooled(steps)
    zero = (np.concatenate(values) == 0.0).mean(axis=0)
    columns = (std, rms, step_std, step_rms, zero)
    return {
        axis: {stat: _round(col[i]) for stat, col in zip(STATS, columns, strict=True)}
        for i, axis in enumerate(AXES)
    }


def _condition_stats(runs: Sequence[_Run], noise_dn: float) -> dict[str, Any]:
    steady = sum(int(r.steady.sum()) for r in runs)
    dead_band = sum(
        ((r.published[r.steady] == 0.0) & (r.raw[r.steady] != 0.0)).sum(axis=0) for r in runs
    ) / max(steady, 1)
    return {
        "image_noise_dn": noise_dn,
        "photos": len(runs),
        "steady_steps": steady,
        "raw": _signal_stats(runs, "raw"),
        "published": _signal_stats(runs, "published"),
        "dead_band_share": {axis: _round(dead_band[i]) for i, axis in enumerate(AXES)},
    }


def _run_summary(run: _Run, noise_dn: float, settle_steps: int) -> dict[str, Any]:
    """One photograph's condition: counts, geometry, its own statistics, the settling peak."""
    after_anchor = np.cumsum(run.anchored) > 0
    settling = after_anchor & ~run.steady & run.detected
    summary: dict[str, Any] = {
        "frames": len(run.steady),
        "detected_frames": int(run.detected.sum()),
        "anchors": int(run.anchored.sum()),
        "steady_steps": int(run.steady.sum()),
        "palm_px_mean": _round(np.nanmean(run.palm_px[run.steady])),
        "depth_m_mean": _round(np.nanmean(run.depth_m[run.steady])),
        "aperture_saturated_share": _round(run.aperture_saturated[run.steady].mean()),
        f"settling_peak_published (first {settle_steps} steps after an anchor)": {
            axis: _round(np.abs(run.published[settling, i]).max(initial=0.0))
            for i, axis in enumerate(AXES)
        },
    }
    summary.update(_condition_stats([run], noise_dn))
    del summary["photos"], summary["image_noise_dn"]
    return summary


def _round(x: float) -> float:
    return float(f"{float(x):.6g}")


# --- the measurement -----------------------------------------------------------------------


def _photos(folder: Path) -> list[Path]:
    if not folder.is_dir():
        raise EvaluationError(f"photographs folder {str(folder)!r} does not exist")
    paths = sorted(p for p in folder.iterdir() if p.suffix.lower() in _PHOTO_SUFFIXES)
    if not paths:
        raise EvaluationError(f"photographs folder {str(folder)!r} holds no images")
    return paths


def measure(
    photos: str | os.PathLike[str],
    *,
    frames: int = 300,
    noise_dn: float = 2.0,
    working_distance_m: float = 0.5,
    settle_steps: int = 15,
    rate_hz: float = 30.0,
    seed: int = 0,
    max_photos: int | None = None,
    progress: Callable[[str], None] | None = None,
) -> dict[str, Any]:
    """Measure the tracker's jitter on the photographs in the folder `photos`; the JSON document.

    Every image of the folder (name order, at most `max_photos` kept) in which MediaPipe finds a
    hand in static-image mode is framed (module docstring) and run twice, `frames` frames at
    `rate_hz` each: with sensor noise of sigma `noise_dn` (DN) and identical frames. Steps within
    `settle_steps` of the anchor do not count. `seed` seeds the noise of every photograph.
    :func:`tracker_noise_from_document` reads the result. EvaluationError on a bad setting, a
    missing folder or no usable photograph.
    """
    import cv2

    if not (isinstance(frames, int) and frames >= 2):
        raise EvaluationError(f"frames must be an integer >= 2, got {frames!r}")
    for name, value in (("noise_dn", noise_dn), ("working_distance_m", working_distance_m)):
        if not (isinstance(value, int | float) and math.isfinite(value) and value >= 0.0):
            raise EvaluationError(f"{name} must be a finite number >= 0, got {value!r}")
    if working_distance_m <= 0.0:
        raise EvaluationError(f"working_distance_m must be > 0, got {working_distance_m!r}")
    if not (isinstance(rate_hz, int | float) and math.isfinite(rate_hz) and rate_hz > 0.0):
        raise EvaluationError(f"rate_hz must be a finite number > 0, got {rate_hz!r}")
    if not (isinstance(settle_steps, int) and settle_steps >= 0):
        raise EvaluationError(f"settle_steps must be an integer >= 0, got {settle_steps!r}")
    if max_photos is not None and not (isinstance(max_photos, int) and max_photos >= 1):
        raise EvaluationError(f"max_photos must be an integer >= 1 or None, got {max_photos!r}")
    say = progress or (lambda _message: None)
    settings = settings_from_parameters({})
    levels = dict(zip(CONDITIONS, (float(noise_dn), 0.0), strict=True))
    runs: dict[str, list[_Run]] = {name: [] for name in CONDITIONS}
    records: list[dict[str, Any]] = []
    paths = _photos(Path(photos))
    with MediaPipeHandDetector(static_image_mode=True, config=settings.detector) as finder:
        for index, path in enumerate(paths):
            if max_photos is not None and len(runs[CONDITIONS[0]]) >= max_photos:
                break
            record: dict[str, Any] = {
                "file": path.name,
                "sha256": hashlib.sha256(path.read_bytes()).hexdigest(),
            }
            records.append(record)
            image = cv2.imread(str(path), cv2.IMREAD_COLOR)
            hand = None if image is None else finder.detect(np.ascontiguousarray(image[:, :, ::-1]))
            if hand is None:
                record["kept"] = False
                record["reason"] = "unreadable" if image is None else "no hand detected"
                say(f"{path.name}: {record['reason']}, skipped")
                continue
            frame, scale, palm_px = _frame_photo(image, hand, settings, working_distance_m)
            record.update(photo_size=list(image.shape[1::-1]), photo_palm_px=_round(palm_px))
            record["scale"] = _round(scale)
            photo_runs = {}
            for name, level in levels.items():
                rng = np.random.default_rng([seed, index])
                frame_iter = _noisy_frames(frame, frames, level, rng)
                photo_runs[name] = _run(frame_iter, settings, rate_hz, settle_steps)
            short = [n for n, r in photo_runs.items() if _step_pairs(r.steady) < 2]
            if short:
                record["kept"] = False
                record["reason"] = f"fewer than 2 steady step pairs in {', '.join(short)}"
                say(f"{path.name}: {record['reason']}, skipped")
                continue
            record["kept"] = True
            record["runs"] = {
                name: _run_summary(run, levels[name], settle_steps)
                for name, run in photo_runs.items()
            }
            for name, run in photo_runs.items():
                runs[name].append(run)
            say(f"{path.name}: kept, scale {scale:.2f}")
    if not runs[CONDITIONS[0]]:
        raise EvaluationError(f"no photograph in {str(photos)!r} gave a steady tracked hand")
    return {
        "schema": SCHEMA,
        "description": (
            "Jitter of the hand tracker's u_H on a steady hand: one photograph per run, held "
            "still, with and without sensor noise, through the hand_tracker node's session at "
            "its default parameters (we_evaluation.tracker_noise)."
        ),
        "axes": list(AXES),
        "units": dict(UNITS),
        "rate_hz": float(rate_hz),
        "conditions": {name: _condition_stats(runs[name], levels[name]) for name in CONDITIONS},
        "photos": records,
        "provenance": _provenance(
            photos, records, settings, frames, levels, working_distance_m, settle_steps, seed
        ),
    }


def _provenance(
    photos: str | os.PathLike[str],
    records: Sequence[Mapping[str, Any]],
    settings: HandTrackerSettings,
    frames: int,
    levels: Mapping[str, float],
    working_distance_m: float,
    settle_steps: int,
    seed: int,
) -> dict[str, Any]:
    import cv2

    tracker = ("detector", "palm", "smoothing", "mapping", "clutch")
    return {
        "date": datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "photos_folder": _shared_relative(Path(photos)),
        "photos_tried": len(records),
        "photos_kept": sum(bool(r.get("kept")) for r in records),
        "frames_per_run": frames,
        "seed": seed,
        "frame": (
            f"{FRAME_SIZE[0]}x{FRAME_SIZE[1]} BGR, the photograph scaled about its palm centre "
            f"(MediaPipe static-image mode) so the palm appears at {working_distance_m} m under "
            "the tracker's pinhole model, palm centred, cubic interpolation, reflected borders"
        ),
        "working_distance_m": working_distance_m,
        "noise_model": (
            "x' = clip(round(x + n), 0, 255), n ~ N(0, sigma^2) independent per pixel, channel "
            "and frame; sigma per condition in image_noise_dn (DN of 8 bits); no shift, no "
            "compression"
        ),
        "steady": (
            f"clutch engaged, not the anchor step, more than {settle_steps} steps after the anchor"
        ),
        "settle_steps": settle_steps,
        "raw": "the same tracker on the same landmarks with dead_band_* = 0 (limits kept)",
        "tracker": "hand_tracker settings_from_parameters({}) (node defaults), HandTrackerSession",
        "tracker_parameters": {
            part: dataclasses.asdict(getattr(settings, part)) for part in tracker
        },
        "versions": {
            "mediapipe": _version("mediapipe"),
            "opencv": cv2.__version__,
            "numpy": np.__version__,
            "python": platform.python_version(),
        },
        "machine": f"{platform.system()} {platform.machine()}",
    }


def _shared_relative(folder: Path) -> str:
    """`folder` relative to the shared data directory when it lies in it, else as given."""
    default = default_photos_folder()
    if default is not None:
        shared = default.parents[2]
        try:
            return f"<shared>/{folder.resolve().relative_to(shared.resolve())}"
        except ValueError:
            pass
    return str(folder)


def _version(distribution: str) -> str:
    try:
        return metadata.version(distribution)
    except metadata.PackageNotFoundError:
        return "unknown"


# --- command line --------------------------------------------------------------------------


def _json_text(value: Any, depth: int = 0) -> str:
    """Indented JSON with every object or list of plain values on one line (short diffs)."""
    children = (
        value.values() if isinstance(value, dict) else value if isinstance(value, list) else ()
    )
    if not any(isinstance(child, dict | list) for child in children):
        return json.dumps(value)
    pad, inner = " " * depth, " " * (depth + 1)
    if isinstance(value, list):
        items = [inner + _json_text(child, depth + 1) for child in value]
        return "[\n" + ",\n".join(items) + f"\n{pad}]"
    items = [f"{inner}{json.dumps(k)}: {_json_text(v, depth + 1)}" for k, v in value.items()]
    return "{\n" + ",\n".join(items) + f"\n{pad}}}"


def _summary_lines(noise: TrackerNoise) -> list[str]:
    lines = [
        f"{'axis':8} {'unit':6} {'raw std':>10} {'raw step':>10} {'pub std':>10} "
        f"{'pub step':>10} {'dead band':>9} {'off: raw std':>13}"
    ]
    for i, axis in enumerate(AXES):
        on, off = noise.sensor_noise, noise.identical_frames
        lines.append(
            f"{axis:8} {UNITS[axis]:6} {on.raw.std[i]:10.2e} {on.raw.step_std[i]:10.2e} "
            f"{on.published.std[i]:10.2e} {on.published.step_std[i]:10.2e} "
            f"{on.dead_band_share[i]:9.2f} {off.raw.std[i]:13.2e}"
        )
    return lines


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="we_tracker_noise",
        description="Measure the hand tracker's jitter on a steady hand (real photographs, real "
        "tracker) and write it as JSON.",
    )
    parser.add_argument(
        "--photos",
        type=Path,
        default=None,
        help="folder of open-palm photos " "(default: hands/four of $WE_SHARED_DIR or ../shared)",
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=DATA_PATH,
        help="output JSON file " "(default: the committed sim_operator/data/tracker_noise.json)",
    )
    parser.add_argument("--frames", type=int, default=300, help="frames per run (default 300)")
    parser.add_argument("--noise-dn", type=float, default=2.0, help="sensor noise sigma (DN)")
    parser.add_argument("--working-distance", type=float, default=0.5, help="palm depth (m)")
    parser.add_argument(
        "--settle-steps",
        type=int,
        default=15,
        help="steps after the anchor " "that do not count as steady",
    )
    parser.add_argument("--max-photos", type=int, default=None, help="keep at most this many")
    parser.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    return parser  # fmt: skip


def main(argv: Sequence[str] | None = None) -> int:
    """Console entry point: measure, write the JSON, print the summary; 1 on an error."""
    args = _parser().parse_args(argv)
    photos = args.photos if args.photos is not None else default_photos_folder()
    if photos is None:
        print("we_tracker_noise: error: no shared hands/four folder; give --photos or set "
              "WE_SHARED_DIR", file=sys.stderr)  # fmt: skip
        return 1
    try:
        document = measure(
            photos,
            frames=args.frames,
            noise_dn=args.noise_dn,
            working_distance_m=args.working_distance,
            settle_steps=args.settle_steps,
            seed=args.seed,
            max_photos=args.max_photos,
            progress=lambda message: print(message, file=sys.stderr, flush=True),
        )
    except EvaluationError as err:
        print(f"we_tracker_noise: error: {err}", file=sys.stderr)
        return 1
    given = list(sys.argv[1:] if argv is None else argv)
    document["provenance"]["command"] = shlex.join(
        ["python", "-m", "we_evaluation.tracker_noise", *given]
    )
    try:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        args.out.write_text(_json_text(document) + "\n", encoding="utf-8")
    except OSError as err:
        print(f"we_tracker_noise: error: cannot write {str(args.out)!r}: {err}", file=sys.stderr)
        return 1
    print("\n".join(_summary_lines(tracker_noise_from_document(document))))
    print(f"written to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
