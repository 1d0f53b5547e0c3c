"""Fixtures of the live tests: the generated hand video and the pipeline's four nodes running.

The processes are started through ``we_bringup.runner`` (``prepare`` + ``ProcessGroup``), the
code ``we_pipeline`` and ``make pipeline`` run, in this test run's isolated DDS domain (tests/
conftest.py imports ``we_common.testing``, which isolates ``os.environ``; the runner keeps an
inherited domain). Only the processes a fixture started are ever signalled, by their process id.
Helpers (the probe node, ...) are in ``live_support.py``.
"""

from __future__ import annotations

from collections.abc import Iterator

import pytest
from we_bringup.runner import ProcessGroup, RunOptions, prepare
from we_bringup.video import HandVideo, make_hand_video

from .live_support import NO_HAND, LivePipeline, Probe, pipeline_messages


@pytest.fixture(scope="session")
def hand_video(tmp_path_factory) -> HandVideo:
    """The generated hand video (from the photographs, or synthetic frames without them)."""
    return make_hand_video(tmp_path_factory.mktemp("hand_video") / "hand.avi", check=False)


@pytest.fixture(scope="module")
def live_pipeline(request, hand_video, tmp_path_factory) -> Iterator[LivePipeline]:
    """The four nodes started by the runner, flowing; stopped (SIGINT, escalating) at the end.

    A test module may set ``PIPELINE_PARAMETERS`` ({node: {name: value}}), applied after the
    nodes' YAML files as ``we_pipeline --param`` would."""
    if not hand_video.has_hand:
        pytest.skip(NO_HAND)
    out = tmp_path_factory.mktemp("pipeline")
    parameters = getattr(request.module, "PIPELINE_PARAMETERS", {})
    prepared = prepare(
        RunOptions(
            out=out,
            operator="hand",
            video=str(hand_video.path),
            loop=True,
            record=False,
            isolate=True,
            parameters=parameters,
        )
    )
    probe = Probe(pipeline_messages())
    group = ProcessGroup(prepared.commands, env=prepared.env, log_dir=prepared.log_dir)
    try:
        group.start()
        pipeline = LivePipeline(group, probe, out)
        pipeline.wait_flowing()
        yield pipeline
    finally:
        try:
            group.close()
        finally:
            probe.close()
