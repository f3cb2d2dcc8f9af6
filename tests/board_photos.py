"""Photographs of the ChArUco board ``vsl markers --board charuco`` draws, at many poses, through
a known lens, for ``vsl calibrate``: each raw pixel (of a grid twice as fine, averaged down) shows
the page where its undistorted ray meets it (:func:`marker_photos.undistorted_grid`)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np
from marker_photos import undistorted_grid

from vsl.camera.board import CharucoSpec, draw_board


@dataclass(frozen=True)
class BoardPhotos:
    paths: list[Path]
    K: np.ndarray
    distortion: np.ndarray
    size: tuple[int, int]


def _board_pose(rng: np.random.Generator, k: int, n: int, size: tuple[int, int], K: np.ndarray,
                page_m: tuple[float, float]) -> tuple[np.ndarray, np.ndarray]:
    """A pose of the page (its centre's camera position t, rotation R): 0.45-0.7 m away, tilted
    20-45 degrees a different way each time, its centre spread over the image."""
    w, h = size
    angle = 2 * math.pi * k / n + rng.uniform(-0.3, 0.3)
    reach = 0.15 + 0.2 * (k % 3) / 2
    u, v = w / 2 + reach * w * math.cos(angle), h / 2 + reach * h * math.sin(angle)
    z = rng.uniform(0.45, 0.7)
    t = z * np.linalg.solve(K, [u, v, 1.0])
    tilt = math.radians(rng.uniform(20, 45))
    axis = np.array([math.cos(angle + math.pi / 2), math.sin(angle + math.pi / 2), 0.0])
    tilt_r, _ = cv2.Rodrigues(axis * tilt)
    spin, _ = cv2.Rodrigues(np.array([0, 0, rng.uniform(-0.5, 0.5)]))
    return t, tilt_r @ spin


BARREL = np.array([-0.22, 0.07, 0.001, -0.001])
BOARD = CharucoSpec()  # 7x5, 30 mm squares, 22 mm markers


def board_photos(folder: Path, seed: int, n: int = 12, size: tuple[int, int] = (1280, 960),
                 distortion: np.ndarray = BARREL, spec: CharucoSpec = BOARD, dpi: float = 127.0) -> BoardPhotos:
    """``n`` photographs of the page ``vsl markers --board charuco`` draws for ``spec``, through a
    camera of known intrinsics and ``distortion``, written as ``board01.png``...; supersampled
    twice in each direction, then light, blur and noise."""
    rng = np.random.default_rng([seed, 79])
    w, h = size
    f = rng.uniform(0.95, 1.15) * w
    K = np.array([[f, 0, w / 2 - 0.5 + rng.uniform(-12, 12)], [0, f * rng.uniform(0.995, 1.005),
                                                               h / 2 - 0.5 + rng.uniform(-12, 12)], [0, 0, 1.0]])
    page = draw_board(spec, "a4", dpi)
    page_m = (page.shape[1] * 0.0254 / dpi, page.shape[0] * 0.0254 / dpi)
    # each raw pixel of the twice-finer grid, undistorted to its normalised ray (x, y, 1)
    rx, ry = undistorted_grid(K, distortion, w, h, fine=2, pixels=False)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    paths = []
    # page pixels (col, row; centres at integers) -> page plane metres, centred, x right, y down
    s = 0.0254 / dpi
    to_plane = np.array([[s, 0, s * 0.5 - page_m[0] / 2], [0, s, s * 0.5 - page_m[1] / 2], [0, 0, 1.0]])
    for k in range(n):
        t, R = _board_pose(rng, k, n, size, K, page_m)
        plane_to_ray = np.column_stack([R[:, 0], R[:, 1], t])  # (X, Y, 1) on the page -> ray
        m = np.linalg.inv(plane_to_ray @ to_plane).astype(np.float32)
        q = [m[i, 0] * rx + m[i, 1] * ry + m[i, 2] for i in range(3)]
        mx, my = q[0] / q[2], q[1] / q[2]
        seen = cv2.remap(page, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=90)
        seen = cv2.resize(seen, (w, h), interpolation=cv2.INTER_AREA).astype(np.float32)
        seen = seen * rng.uniform(0.75, 1.0) + rng.uniform(0, 20)
        seen = cv2.GaussianBlur(seen, (0, 0), rng.uniform(0.5, 0.9))
        seen = np.clip(seen + rng.normal(0, 2.0, seen.shape), 0, 255).astype(np.uint8)
        path = folder / f"board{k + 1:02d}.png"
        cv2.imwrite(str(path), seen)
        paths.append(path)
    return BoardPhotos(paths, K, np.asarray(distortion, float), size)
