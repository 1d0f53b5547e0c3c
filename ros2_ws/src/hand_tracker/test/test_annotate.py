"""The annotated debug image draws the skeleton where the landmarks are, on a copy."""

import numpy as np
from hand_tracker.annotate import HAND_CONNECTIONS, annotate
from hand_tracker.tracker import HandObservation


def test_skeleton_is_drawn_at_the_landmarks_on_a_copy(make_landmarks, blank_frame):
    hand = make_landmarks()
    obs = HandObservation(stamp_s=0.0, detected=True, engaged=True, anchored=False, landmarks=hand)
    out = annotate(blank_frame, obs)
    assert not blank_frame.any()
    u, v = np.rint(hand.points[8, :2] * [640, 480]).astype(int)  # index fingertip
    assert out[v, u].any()
    assert not out[470:, :50].any()  # far from the hand and the text


def test_no_hand_only_writes_the_status(blank_frame):
    obs = HandObservation(stamp_s=0.0, detected=False, engaged=False, anchored=False)
    out = annotate(blank_frame, obs)
    assert out[:30].any()
    assert not out[40:].any()


def test_skeleton_covers_every_landmark():
    assert {i for pair in HAND_CONNECTIONS for i in pair} == set(range(21))
