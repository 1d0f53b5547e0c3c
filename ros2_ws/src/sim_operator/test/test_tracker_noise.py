"""The hand tracker's measured jitter: the committed result and its loader (the measurement
itself is we_evaluation.tracker_noise's, tested there)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest
from sim_operator.errors import SimOperatorError
from sim_operator.tracker_noise import (
    AXES,
    DATA_PATH,
    JitterStats,
    TrackerNoise,
    load_tracker_noise,
)

CONDITIONS = ("sensor_noise", "identical_frames")


def _signals(noise: TrackerNoise):
    for name in CONDITIONS:
        condition = getattr(noise, name)
        yield f"{name}.raw", condition.raw
        yield f"{name}.published", condition.published


def test_committed_measurement_is_finite_and_non_negative_on_all_seven_axes() -> None:
    noise = load_tracker_noise()
    for where, stats in _signals(noise):
        for stat in ("std", "rms", "step_std", "step_rms", "zero_share"):
            values = getattr(stats, stat)
            assert len(values) == len(AXES), f"{where}.{stat}"
            assert all(math.isfinite(v) and v >= 0.0 for v in values), f"{where}.{stat}: {values}"


def test_committed_measurement_pools_several_photographs_with_sensor_noise() -> None:
    noise = load_tracker_noise()
    assert noise.sensor_noise.photos >= 3
    assert noise.sensor_noise.image_noise_dn > 0.0
    assert noise.identical_frames.image_noise_dn == 0.0
    assert noise.rate_hz == 30.0
    assert noise.provenance["photos_kept"] == noise.sensor_noise.photos


def test_committed_measurement_has_raw_jitter_on_every_axis() -> None:
    raw = load_tracker_noise().sensor_noise.raw
    assert all(std > 0.0 for std in raw.std)


def test_committed_measurement_records_its_command_and_versions() -> None:
    provenance = load_tracker_noise().provenance
    assert provenance["command"].startswith("python -m we_evaluation.tracker_noise")
    assert provenance["versions"]["mediapipe"] == "0.10.21"


def test_committed_file_is_the_one_in_the_package_data() -> None:
    assert load_tracker_noise(DATA_PATH) == load_tracker_noise()


@pytest.mark.parametrize(
    ("edit", "match"),
    [
        (lambda d: d["conditions"]["sensor_noise"]["raw"].pop("wz"), r"sensor_noise\.raw\.wz"),
        (
            lambda d: d["conditions"]["identical_frames"]["published"]["vx"].update(std=-1.0),
            r"identical_frames\.published\.vx = -1\.0",
        ),
        (lambda d: d["conditions"]["sensor_noise"]["raw"]["gripper"].update(rms=math.nan), "nan"),
        (lambda d: d.update(schema=99), "schema 1, got 99"),
        (lambda d: d.pop("provenance"), "provenance missing"),
    ],
    ids=["missing axis", "negative std", "nan rms", "other schema", "no provenance"],
)
def test_loader_names_the_bad_value(tmp_path: Path, edit, match: str) -> None:
    document = json.loads(DATA_PATH.read_text(encoding="utf-8"))
    edit(document)
    path = tmp_path / "bad.json"
    path.write_text(json.dumps(document), encoding="utf-8")
    with pytest.raises(SimOperatorError, match=match):
        load_tracker_noise(path)


def test_lag1_correlation_follows_from_the_std_and_the_step_std() -> None:
    ones = (1.0,) * len(AXES)
    stats = JitterStats(
        std=(1.0, 1.0, 2.0, 1.0, 1.0, 1.0, 0.0),
        rms=ones,
        step_std=(0.0, 2.0**0.5, 2.0, 2.0, 1.0, 1.0, 1.0),
        step_rms=ones,
        zero_share=ones,
    )
    rho = stats.lag1_correlation()
    assert rho[:6] == pytest.approx((1.0, 0.0, 0.5, -1.0, 0.5, 0.5))
    assert math.isnan(rho[6])


def test_loader_names_a_missing_file(tmp_path: Path) -> None:
    with pytest.raises(SimOperatorError, match="cannot read the tracker noise file"):
        load_tracker_noise(tmp_path / "absent.json")
