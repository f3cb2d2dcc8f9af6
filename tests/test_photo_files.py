"""Photos as cameras write them: a phone's JPEG is turned by the orientation its EXIF gives."""

from __future__ import annotations

import struct

import cv2
import numpy as np

from vsl.io import image_size, read_rgb


def _turned_jpeg(path, image: np.ndarray, orientation: int = 6) -> None:
    """``image`` as a JPEG whose EXIF says to show it turned (6: a quarter turn clockwise)."""
    ok, jpg = cv2.imencode(".jpg", image)
    assert ok
    tiff = (b"MM" + struct.pack(">HI", 42, 8) + struct.pack(">H", 1) +
            struct.pack(">HHIHH", 0x0112, 3, 1, orientation, 0) + struct.pack(">I", 0))
    app1 = b"\xff\xe1" + struct.pack(">H", 2 + 6 + len(tiff)) + b"Exif\x00\x00" + tiff
    path.write_bytes(jpg.tobytes()[:2] + app1 + jpg.tobytes()[2:])


def test_a_turned_phone_photo_has_the_size_it_is_read_at(tmp_path):
    image = np.zeros((40, 60, 3), np.uint8)
    image[:, :30] = 255  # white on the left
    _turned_jpeg(tmp_path / "photo.jpg", image)
    rgb = read_rgb(tmp_path / "photo.jpg")
    assert rgb.shape == (60, 40, 3)  # shown turned: white now on top
    assert rgb[:25].mean() > 200 and rgb[35:].mean() < 50
    assert image_size(tmp_path / "photo.jpg") == (40, 60)
