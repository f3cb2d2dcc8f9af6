"""The table's colour is the median colour of the valid pixels, exactly as numpy's median says."""

from __future__ import annotations

import numpy as np

from vsl.learning.landmarks import median_colour


def test_the_median_colour_equals_numpys_median_over_the_mask():
    rng = np.random.default_rng(3)
    for trial in range(60):
        h, w = rng.integers(1, 40, 2)
        if trial % 3 == 0:  # a near-uniform table, as it is seen
            image = np.clip(rng.normal(150, 2, (h, w, 3)), 0, 255).astype(np.uint8)
        else:
            image = rng.integers(0, 256, (h, w, 3)).astype(np.uint8)
        mask = rng.random((h, w)) < rng.uniform(0.05, 1.0)
        if not mask.any():
            mask[0, 0] = True
        expected = np.median(image[mask].reshape(-1, 3), axis=0).astype(np.float32)
        got = median_colour(image, mask)
        assert got.dtype == np.float32 and np.array_equal(got, expected), (trial, got, expected)


def test_an_even_count_takes_the_mean_of_the_two_middle_values():
    image = np.array([[[10, 0, 255], [13, 1, 0]], [[200, 2, 7], [90, 3, 9]]], np.uint8)
    mask = np.array([[True, True], [False, True]])
    assert median_colour(image, mask).tolist() == [13.0, 1.0, 9.0]
    mask[1, 0] = True  # four: (13 + 90) / 2, (1 + 2) / 2, (7 + 9) / 2
    assert median_colour(image, mask).tolist() == [51.5, 1.5, 8.0]


def test_no_valid_pixel_has_no_colour():
    assert np.isnan(median_colour(np.zeros((2, 2, 3), np.uint8), np.zeros((2, 2), bool))).all()
