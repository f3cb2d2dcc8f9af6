"""What makes an episode cheaper must not change it: OpenCV runs on one thread in the simulator's
process, and a view's SIFT features are the same on one thread as on several."""

from __future__ import annotations

import cv2
import numpy as np

import sim  # noqa: F401  (its import sets OpenCV's threads)


def test_the_simulators_process_runs_opencv_on_one_thread():
    assert cv2.getNumThreads() == 1


def test_sift_is_the_same_on_one_thread_as_on_two():
    rng = np.random.default_rng(0)
    gray = cv2.GaussianBlur((rng.random((480, 640)) * 255).astype(np.uint8), (0, 0), 2.0)
    sift = cv2.SIFT_create(contrastThreshold=0.03, edgeThreshold=10.0)
    out = []
    try:
        for threads in (2, 1):
            cv2.setNumThreads(threads)
            kps, desc = sift.detectAndCompute(gray, None)
            out.append((np.array([(*k.pt, k.size, k.angle, k.response) for k in kps]), desc))
    finally:
        cv2.setNumThreads(1)
    assert len(out[0][0]) > 50
    assert np.array_equal(out[0][0], out[1][0])
    assert np.array_equal(out[0][1], out[1][1])
