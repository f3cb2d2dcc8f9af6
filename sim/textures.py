"""Procedural textures drawn with OpenCV at run time (no downloaded assets).

A :class:`Look` says what a surface looks like; :func:`render_look` draws it as an RGB
image. Looks are deterministic: the same look gives the same pixels.
Patterns:

- ``solid``: one colour (lines, table).
- ``blobs``: random ellipses and polylines seeded by ``seed`` on ``color`` (rich SIFT features).
- ``stripes``: diagonal stripes with random dots.
- ``checker``: a checkerboard with a seeded scatter of marks.
- ``letter``: a large glyph (``text``) on ``color`` with a frame.
- ``label``: a word (``text``) with a seeded doodle, as printed labels and bins.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

PATTERNS = ("solid", "blobs", "stripes", "checker", "letter", "label", "domino")


@dataclass(frozen=True)
class Look:
    pattern: str = "solid"
    color: tuple[int, int, int] = (200, 200, 200)
    seed: int = 0
    text: str = ""
    side_color: tuple[int, int, int] | None = None

    @property
    def edge_color(self) -> tuple[int, int, int]:
        if self.side_color is not None:
            return self.side_color
        return tuple(int(c * 0.6) for c in self.color)  # type: ignore[return-value]


def _contrast(color: tuple[int, int, int]) -> tuple[int, int, int]:
    lum = 0.299 * color[0] + 0.587 * color[1] + 0.114 * color[2]
    return (20, 20, 20) if lum > 110 else (245, 245, 245)


def _random_color(rng: np.random.Generator) -> tuple[int, int, int]:
    return tuple(int(v) for v in rng.integers(0, 256, 3))  # type: ignore[return-value]


def _doodle(img: np.ndarray, rng: np.random.Generator, n: int, margin: int, scale: float) -> None:
    h, w = img.shape[:2]
    for _ in range(n):
        kind = rng.integers(0, 3)
        c = _random_color(rng)
        x, y = int(rng.integers(margin, w - margin)), int(rng.integers(margin, h - margin))
        if kind == 0:
            axes = (int(rng.integers(3, 1 + max(4, int(w * 0.12 * scale)))),
                    int(rng.integers(3, 1 + max(4, int(h * 0.12 * scale)))))
            cv2.ellipse(img, (x, y), axes, float(rng.uniform(0, 180)), 0, 360, c, -1, cv2.LINE_AA)
        elif kind == 1:
            pts = np.stack([rng.integers(margin, w - margin, 4), rng.integers(margin, h - margin, 4)], 1)
            cv2.polylines(img, [pts.astype(np.int32)], False, c, max(2, int(w * 0.012)), cv2.LINE_AA)
        else:
            s = int(max(4, w * 0.1 * scale))
            cv2.rectangle(img, (x - s // 2, y - s // 2), (x + s // 2, y + s // 2), c, -1)


def _marks(img: np.ndarray, rng: np.random.Generator, n: int) -> None:
    """Filled shapes a few millimetres across in strongly contrasting tones (blob-like features)."""
    h, w = img.shape[:2]
    s = min(w, h)
    for _ in range(n):
        tone = int(rng.choice([25, 70, 235]))
        c = tuple(int(v) for v in np.clip(np.array([tone] * 3) + rng.integers(-20, 21, 3), 0, 255))
        x, y = int(rng.uniform(0.08, 0.92) * w), int(rng.uniform(0.08, 0.92) * h)
        r = int(rng.uniform(0.035, 0.08) * s)
        kind = rng.integers(0, 3)
        if kind == 0:
            cv2.circle(img, (x, y), r, c, -1, cv2.LINE_AA)
        elif kind == 1:
            cv2.rectangle(img, (x - r, y - r // 2), (x + r, y + r // 2), c, -1)
        else:
            pts = np.array([[x, y - r], [x + r, y + r], [x - r, y + r]], np.int32)
            cv2.fillPoly(img, [pts], c, cv2.LINE_AA)


#: The colour of each half of a domino tile by its number, so that matching halves look alike.
DOMINO_COLOURS = ((235, 235, 225), (230, 90, 70), (80, 160, 230), (240, 200, 60), (110, 200, 110),
                  (190, 110, 210), (240, 150, 60))
_PIPS = {0: (), 1: ((0.5, 0.5),), 2: ((0.25, 0.25), (0.75, 0.75)), 3: ((0.25, 0.25), (0.5, 0.5), (0.75, 0.75)),
         4: ((0.25, 0.25), (0.75, 0.25), (0.25, 0.75), (0.75, 0.75)),
         5: ((0.25, 0.25), (0.75, 0.25), (0.5, 0.5), (0.25, 0.75), (0.75, 0.75)),
         6: ((0.25, 0.2), (0.75, 0.2), (0.25, 0.5), (0.75, 0.5), (0.25, 0.8), (0.75, 0.8))}


def _domino(img: np.ndarray, look: Look, rng: np.random.Generator, m: int) -> None:
    """A tile "a:b": two halves along its length, each in its number's colour with its pips."""
    try:
        a, b = (int(v) for v in (look.text or "0:0").split(":"))
    except ValueError:
        raise ValueError(f"a domino look needs text 'a:b' with numbers 0-6, got {look.text!r}") from None
    h, w = img.shape[:2]
    for k, n in enumerate((a, b)):
        if not 0 <= n <= 6:
            raise ValueError(f"domino numbers are 0-6, got {n}")
        x0, x1 = k * w // 2, (k + 1) * w // 2
        half = img[:, x0:x1]
        half[:] = DOMINO_COLOURS[n]
        _doodle(half, np.random.default_rng([look.seed, k, n]), 8, m, 0.5)
        r = max(3, int(min(h, x1 - x0) * 0.09))
        for px, py in _PIPS[n]:
            cv2.circle(half, (int(px * (x1 - x0)), int(py * h)), r, (25, 25, 25), -1, cv2.LINE_AA)
    cv2.line(img, (w // 2, 0), (w // 2, h - 1), (30, 30, 30), max(2, m // 2))


def render_look(look: Look, width: int, height: int) -> np.ndarray:
    """Draw ``look`` as an RGB uint8 image of ``height`` x ``width`` pixels."""
    if look.pattern not in PATTERNS:
        raise ValueError(f"unknown pattern {look.pattern!r}; expected one of {', '.join(PATTERNS)}")
    rng = np.random.default_rng(look.seed)
    img = np.empty((height, width, 3), np.uint8)
    img[:] = look.color
    ink = _contrast(look.color)
    m = max(2, int(min(width, height) * 0.06))
    if look.pattern == "solid":
        return img
    if look.pattern == "blobs":
        _doodle(img, rng, 22, m, 1.0)
    elif look.pattern == "stripes":
        step = max(6, width // 8)
        for k in range(-height, width + height, step):
            cv2.line(img, (k, 0), (k + height, height), ink, max(2, step // 3), cv2.LINE_AA)
        _doodle(img, rng, 10, m, 0.6)
    elif look.pattern == "checker":
        n = 4
        for i in range(n):
            for j in range(n):
                if (i + j) % 2:
                    cv2.rectangle(img, (i * width // n, j * height // n),
                                  ((i + 1) * width // n, (j + 1) * height // n), ink, -1)
        _doodle(img, rng, 12, m, 0.6)
    elif look.pattern == "domino":
        _domino(img, look, rng, m)
    elif look.pattern in ("letter", "label"):
        text = look.text or "?"
        if look.pattern == "label":
            _doodle(img, rng, 10, m, 0.5)
        else:
            # bold marks of its own around the glyph give each cube features of its own
            rng = np.random.default_rng([look.seed, *text.encode()])
            _marks(img, rng, 14)
        font = cv2.FONT_HERSHEY_DUPLEX
        thick = max(2, int(min(width, height) / (12 if look.pattern == "letter" else 25)))
        (tw, th), _ = cv2.getTextSize(text, font, 1.0, thick)
        target = 0.62 if look.pattern == "letter" else 0.45
        scale = min(width * 0.8 / tw, height * target / th)
        thick = max(2, int(thick * scale / 2.5))
        (tw, th), base = cv2.getTextSize(text, font, scale, thick)
        org = ((width - tw) // 2, (height + th) // 2)
        cv2.putText(img, text, org, font, scale, ink, thick, cv2.LINE_AA)
        if look.pattern == "letter":
            return img  # no frame: every mark on a lettered cube is its own
    cv2.rectangle(img, (0, 0), (width - 1, height - 1), look.edge_color, max(2, m // 2))
    return img
