"""The steady-hand jitter measurement: a short real run, its settings, and the committed result
against the tracker's current parameters (the loader's tests are sim_operator's)."""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
from hand_tracker.parameters import settings_from_parameters
from sim_operator.jitter import TrackerJitter
from we_common.testing import shared_data_dir
from we_common.twist_shaping import TwistShaping
from we_evaluation.errors import EvaluationError
from we_evaluation.tracker_noise import (
    AXES,
    CONDITIONS,
    TrackerNoise,
    load_tracker_noise,
    main,
    measure,
    tracker_noise_from_document,
)

SHORT_FRAMES = 40


def _shared_four() -> Path:
    root = shared_data_dir(Path(__file__)) or Path("shared-data-absent")
    return root / "data" / "hands" / "four"


def _signals(noise: TrackerNoise):
    for name in CONDITIONS:
        condition = getattr(noise, name)
        yield f"{name}.raw", condition.raw
        yield f"{name}.published", condition.published


@pytest.fixture(scope="module")
def short_run(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """`main` on the first photograph with a hand, SHORT_FRAMES frames a run; the JSON path."""
    folder = _shared_four()
    if not folder.is_dir():
        pytest.skip(f"shared hand photographs not found at {folder} (set WE_SHARED_DIR)")
    pytest.importorskip("mediapipe", reason="mediapipe==0.10.21 is not installed")
    out = tmp_path_factory.mktemp("tracker_noise") / "tracker_noise.json"
    args = ["--photos", str(folder), "--frames", str(SHORT_FRAMES), "--max-photos", "1"]
    assert main([*args, "--out", str(out)]) == 0
    return out


def test_the_jitter_was_measured_on_the_trackers_current_mapping() -> None:
    recorded = load_tracker_noise().provenance["tracker_parameters"]["mapping"]
    assert recorded == dataclasses.asdict(settings_from_parameters({}).mapping)


def test_the_operator_publishes_through_the_tracker_nodes_default_shaping() -> None:
    # sim_operator's TrackerJitter shapes with TwistShaping() (it cannot import hand_tracker)
    assert settings_from_parameters({}).mapping.shaping == TwistShaping()
    assert TrackerJitter(load_tracker_noise(), np.random.default_rng(0)).shaping == TwistShaping()


@pytest.mark.parametrize(
    ("keyword", "value", "match"),
    [
        ("frames", 1, "frames must be an integer >= 2"),
        ("noise_dn", -1.0, "noise_dn must be a finite number >= 0"),
        ("working_distance_m", 0.0, "working_distance_m must be > 0"),
        ("settle_steps", -1, "settle_steps must be an integer >= 0"),
        ("max_photos", 0, "max_photos must be an integer >= 1"),
    ],
)
def test_measure_refuses_a_bad_setting(tmp_path: Path, keyword: str, value, match: str) -> None:
    with pytest.raises(EvaluationError, match=match):
        measure(tmp_path, **{keyword: value})


def test_measure_refuses_a_folder_without_images(tmp_path: Path) -> None:
    with pytest.raises(EvaluationError, match="holds no images"):
        measure(tmp_path)


@pytest.mark.slow
def test_short_run_is_finite_on_all_seven_axes(short_run: Path) -> None:
    noise = load_tracker_noise(short_run)
    for where, stats in _signals(noise):
        assert all(math.isfinite(v) and v >= 0.0 for v in stats.std + stats.step_std), where


@pytest.mark.slow
def test_identical_frames_jitter_no_more_than_noisy_frames(short_run: Path) -> None:
    noise = load_tracker_noise(short_run)
    on, off = noise.sensor_noise.raw, noise.identical_frames.raw
    for axis, quiet, noisy in zip(AXES, off.std, on.std, strict=True):
        assert quiet <= noisy, axis
    for axis, quiet, noisy in zip(AXES, off.step_std, on.step_std, strict=True):
        assert quiet <= noisy, axis


@pytest.mark.slow
def test_short_run_counts_the_steps_after_warm_up_and_settling(short_run: Path) -> None:
    document = json.loads(short_run.read_text(encoding="utf-8"))
    engage = settings_from_parameters({}).clutch.engage_frames
    settle = document["provenance"]["settle_steps"]
    for name in CONDITIONS:
        assert document["conditions"][name]["steady_steps"] == SHORT_FRAMES - engage - settle


@pytest.mark.slow
def test_short_run_frames_the_palm_at_the_working_distance(short_run: Path) -> None:
    document = json.loads(short_run.read_text(encoding="utf-8"))
    (photo,) = (p for p in document["photos"] if p["kept"])
    depth = photo["runs"]["sensor_noise"]["depth_m_mean"]
    assert depth == pytest.approx(document["provenance"]["working_distance_m"], rel=0.1)


@pytest.mark.slow
def test_published_zeros_are_the_raw_zeros_plus_the_dead_band_share(short_run: Path) -> None:
    noise = tracker_noise_from_document(json.loads(short_run.read_text(encoding="utf-8")))
    for name in CONDITIONS:
        condition = getattr(noise, name)
        for axis, pub, raw, band in zip(
            AXES,
            condition.published.zero_share,
            condition.raw.zero_share,
            condition.dead_band_share,
            strict=True,
        ):
            assert pub == pytest.approx(raw + band, abs=1e-5), f"{name}.{axis}"
