"""Photo-like frames of a printed marker sheet, through a known lens.

:func:`sheet_card_demonstration` writes a ``vsl-demonstration/1`` folder like
:func:`photos.card_demonstration` (distinct cards laid one an operation into slots along a dark
baseline, a tilted pinhole camera, changing light, blur, noise, optionally a lens with OpenCV's
``k1, k2, p1, p2``), but with no clicked points: a marker sheet that ``vsl markers`` drew lies
taped down beside the cards at a random place and turn, and ``demo.json`` names its
``markers.json``. The table frame vsl learns in is the sheet's; the truth comes back in it.
A coaster may lie on one of the sheet's markers throughout, a hand may cover some in one frame,
and the camera may be held in a hand (moved a little before every shot).

(:mod:`board_photos` photographs the ChArUco board that ``vsl markers --board charuco`` draws,
for ``vsl calibrate``.)

The camera is :class:`photos.Camera`: a pinhole ``K [R | -R C]`` whose raw image is distorted
by the lens. A raw pixel shows what the pinhole image shows at its undistorted position,
found by iterating OpenCV's model to 1e-12.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from functools import lru_cache
from pathlib import Path

import cv2
import numpy as np
from photos import CARD, CARD_PX_PER_M, STYLES, Camera, CardPose, random_camera, random_shot

from vsl.camera.sheet import SheetDesign, draw_sheet, sheet_json

WORLD = (-0.7, -0.55, 0.7, 0.55)  # the drawn table, beyond every view (m)
TEXTURE_PX_PER_M = 1000.0
SHEET_DPI = 50.8  # the sheet is drawn at 2 px per mm, about what the camera resolves
PAPER = np.array([246.0, 246.0, 240.0])
INK = np.array([28.0, 28.0, 30.0])
SKIN = (196, 150, 120)
SLOT_PITCH = 0.085
SHEET = SheetDesign()  # what vsl markers prints by default: A4, ten 40 mm markers


def slot(k: int) -> CardPose:
    return CardPose(-0.27 + k * SLOT_PITCH, -0.13, 0.0)


def scattered(rng: np.random.Generator, n: int, avoid: list[CardPose] = ()) -> list[CardPose]:
    """``n`` card poses at random left of the sheet, apart from each other and from ``avoid``."""
    poses: list[CardPose] = []
    for _ in range(20000):
        if len(poses) == n:
            return poses
        p = CardPose(rng.uniform(-0.27, -0.01), rng.uniform(0.0, 0.20), rng.uniform(-math.pi, math.pi))
        if all(math.hypot(p.x - q.x, p.y - q.y) > 0.1 for q in [*poses, *avoid]):
            poses.append(p)
    raise RuntimeError("no room for the cards")


@dataclass(frozen=True)
class SheetPose:
    """Where the sheet is taped down: its centre in the world (m) and its turn (radians)."""

    x: float
    y: float
    yaw: float

    def to_world(self) -> np.ndarray:
        """3x3: sheet (table frame of vsl) metres -> world metres."""
        c, s = math.cos(self.yaw), math.sin(self.yaw)
        return np.array([[c, -s, self.x], [s, c, self.y], [0, 0, 1.0]])

    def pose_in_sheet(self, p: CardPose) -> CardPose:
        x, y, _ = np.linalg.inv(self.to_world()) @ [p.x, p.y, 1.0]
        return CardPose(float(x), float(y), p.yaw - self.yaw)


def random_sheet_pose(rng: np.random.Generator) -> SheetPose:
    """Right of the cards, its long side across the table, turned by up to 20 degrees either way
    (and either end up)."""
    turn = math.radians(rng.uniform(-20, 20)) + (math.pi / 2 if rng.random() < 0.5 else -math.pi / 2)
    return SheetPose(rng.uniform(0.20, 0.23), rng.uniform(-0.05, 0.05), turn)


# ============================================================================ drawing

def _table_texture(rng: np.random.Generator) -> np.ndarray:
    """A wooden-looking table with a dark L-shaped baseline below the slots."""
    x0, y0, x1, y1 = WORLD
    w, h = int((x1 - x0) * TEXTURE_PX_PER_M), int((y1 - y0) * TEXTURE_PX_PER_M)
    base = np.array([205, 186, 160], np.float32) + rng.uniform(-10, 10, 3)
    grain = cv2.resize(rng.normal(0, 1, (h // 40, w // 8)).astype(np.float32), (w, h), interpolation=cv2.INTER_CUBIC)
    fine = cv2.GaussianBlur(rng.normal(0, 1, (h, w)).astype(np.float32), (0, 0), 1.2)
    img = np.clip(base[None, None, :] + (5.0 * grain + 2.5 * fine)[:, :, None], 0, 255).astype(np.uint8)

    def px(x, y):
        return int(round((x - x0) * TEXTURE_PX_PER_M)), int(round((y1 - y) * TEXTURE_PX_PER_M))

    cv2.rectangle(img, px(-0.33, -0.178), px(0.06, -0.19), (38, 38, 42), -1)
    cv2.rectangle(img, px(-0.33, -0.06), px(-0.318, -0.19), (38, 38, 42), -1)
    return img


@lru_cache(maxsize=2)
def sheet_picture(design: SheetDesign) -> np.ndarray:
    """The printed sheet, RGB: what ``vsl markers`` draws, in ink on slightly warm paper."""
    grey = draw_sheet(design, SHEET_DPI).astype(np.float32)[:, :, None] / 255.0
    return (PAPER * grey + INK * (1 - grey)).astype(np.uint8)


def _picture_to_plane(width_m: float, height_m: float, shape: tuple[int, int]) -> np.ndarray:
    """3x3: pixels of a centred picture of ``shape`` (rows, cols), +y up, to its plane's metres.
    Pixel centres are at integers, so the picture's edges are at -0.5 and n - 0.5."""
    rows, cols = shape
    sx, sy = width_m / cols, height_m / rows
    return np.array([[sx, 0, sx * 0.5 - width_m / 2], [0, -sy, height_m / 2 - sy * 0.5], [0, 0, 1.0]])


def _card_to_world(pose: CardPose) -> np.ndarray:
    c, s = math.cos(pose.yaw), math.sin(pose.yaw)
    rows, cols = int(CARD[1] * CARD_PX_PER_M), int(CARD[0] * CARD_PX_PER_M)
    return np.array([[c, -s, pose.x], [s, c, pose.y], [0, 0, 1.0]]) @ _picture_to_plane(CARD[0], CARD[1], (rows, cols))


def undistorted_grid(K: np.ndarray, distortion: np.ndarray, width: int, height: int, fine: int = 1,
                     step: int = 4, pixels: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """For each pixel of a raw image ``fine`` times finer than ``width`` x ``height``, its undistorted
    position: in pixels of ``K`` (or, ``pixels=False``, normalised). OpenCV's model is iterated to
    1e-12 on a grid every ``step`` fine pixels, reaching one step past the border, and
    interpolated between (the map is smooth: a few thousandths of a pixel off)."""
    W, H = width * fine, height * fine
    cols, rows = np.arange(-step, W + 2 * step, step), np.arange(-step, H + 2 * step, step)
    gx, gy = np.meshgrid(cols, rows)
    raw = np.column_stack([(gx.ravel() + 0.5) / fine - 0.5, (gy.ravel() + 0.5) / fine - 0.5]).reshape(-1, 1, 2)
    criteria = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-12)
    und = cv2.undistortPoints(raw, K, np.asarray(distortion, float), R=None, P=K if pixels else None,
                              criteria=criteria).reshape(len(rows), len(cols), 2)

    def between(n: int) -> tuple[np.ndarray, np.ndarray]:  # each fine pixel's node below it and how far on
        at = np.arange(n) / step + 1.0
        below = np.floor(at).astype(int)
        return below, (at - below)

    jx, tx = between(W)
    jy, ty = between(H)
    out = []
    for k in range(2):  # bilinear, separably, in float64 (cv2.remap rounds its positions to 1/32 of a node)
        along = und[:, jx, k] * (1 - tx) + und[:, jx + 1, k] * tx
        out.append((along[jy] * (1 - ty)[:, None] + along[jy + 1] * ty[:, None]).astype(np.float32))
    return out[0], out[1]


@lru_cache(maxsize=4)
def _raw_to_pinhole(key: tuple) -> tuple[np.ndarray, np.ndarray]:
    """For each raw pixel of a lens, where the pinhole image shows it."""
    fx, fy, cx, cy, w, h, dist = key
    return undistorted_grid(np.array([[fx, 0, cx], [0, fy, cy], [0, 0, 1.0]]), np.array(dist), w, h)


def through_lens(img: np.ndarray, camera: Camera, border=(120, 110, 100)) -> np.ndarray:
    """The raw image the lens gives of the pinhole image ``img``."""
    if camera.distortion is None:
        return img
    K = camera.K
    key = (K[0, 0], K[1, 1], K[0, 2], K[1, 2], camera.size[0], camera.size[1], tuple(map(float, camera.distortion)))
    mx, my = _raw_to_pinhole(key)
    return cv2.remap(img, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_CONSTANT, borderValue=border)


@dataclass(frozen=True)
class Layer:
    """A flat picture lying on the table at ``height``: its pixels to world metres."""

    picture: np.ndarray
    to_world: np.ndarray
    height: float = 0.0
    shadow: bool = False


def photograph(camera: Camera, table: np.ndarray, layers: list[Layer], rng: np.random.Generator) -> np.ndarray:
    """What the camera sees: the table, then each layer, then light, blur, noise, the lens."""
    w, h = camera.size
    x0, _, _, y1 = WORLD
    tex_to_world = np.array([[1 / TEXTURE_PX_PER_M, 0, x0], [0, -1 / TEXTURE_PX_PER_M, y1], [0, 0, 1.0]])
    img = cv2.warpPerspective(table, camera.plane_homography(0.0) @ tex_to_world, (w, h), flags=cv2.INTER_LINEAR,
                              borderValue=(120, 110, 100))
    for layer in layers:
        H = camera.plane_homography(layer.height) @ layer.to_world
        warped = cv2.warpPerspective(layer.picture, H, (w, h), flags=cv2.INTER_LINEAR)
        mask = cv2.warpPerspective(np.full(layer.picture.shape[:2], 255, np.uint8), H, (w, h), flags=cv2.INTER_LINEAR)
        if layer.shadow:
            shadow = cv2.GaussianBlur(cv2.warpAffine(mask, np.float32([[1, 0, 3], [0, 1, 4]]), (w, h)), (0, 0), 3)
            img = (img * (1 - 0.25 * shadow[:, :, None] / 255.0)).astype(np.uint8)
        a = mask[:, :, None].astype(np.float32) / 255.0
        img = (img * (1 - a) + warped * a).astype(np.uint8)
    shot = random_shot(rng)
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float32)
    light = shot.gain * (1 + shot.gradient[0] * (xx / w - 0.5) + shot.gradient[1] * (yy / h - 0.5))
    out = cv2.GaussianBlur(img.astype(np.float32) * light[:, :, None], (0, 0), shot.blur)
    out = np.clip(out + rng.normal(0, shot.noise, out.shape), 0, 255).astype(np.uint8)
    return through_lens(out, camera)


def moved(camera: Camera, rng: np.random.Generator, shift: float = 0.015, turn_deg: float = 0.8) -> Camera:
    """The camera held in a hand: moved by about ``shift`` and turned by about ``turn_deg``."""
    axis = rng.normal(0, 1, 3)
    rot, _ = cv2.Rodrigues(axis / np.linalg.norm(axis) * math.radians(rng.normal(0, turn_deg)))
    return Camera(camera.K, rot @ camera.R, camera.C + rng.normal(0, shift, 3), camera.size, camera.distortion)


# ============================================================================ the demonstration

def _hand(design: SheetDesign, sheet: SheetPose, ids: list[int]) -> list[Layer]:
    """Skin-coloured patches over the sheet's markers ``ids`` (and their white margin)."""
    out = []
    for m in design.layout().markers:
        if m.id in ids:
            side = 1.5 * m.size
            to_world = sheet.to_world() @ np.array([[1, 0, m.x], [0, 1, m.y], [0, 0, 1.0]]) @ \
                _picture_to_plane(side, side, (20, 20))
            out.append(Layer(np.full((20, 20, 3), SKIN, np.uint8), to_world, 0.03))
    return out


def _cup(design: SheetDesign, sheet: SheetPose, marker_id: int) -> Layer:
    """A round brown coaster, 5 cm across, on one of the sheet's markers (a little towards the
    sheet's middle, all of it on the sheet), there in every frame."""
    picture = np.zeros((50, 50, 3), np.uint8)
    cv2.circle(picture, (25, 25), 24, (120, 70, 40), -1, cv2.LINE_AA)
    m = design.layout().marker(marker_id)
    inward = -0.01 * np.array([m.x, m.y]) / math.hypot(m.x, m.y)
    to_world = sheet.to_world() @ np.array([[1, 0, m.x + inward[0]], [0, 1, m.y + inward[1]], [0, 0, 1.0]]) @ \
        _picture_to_plane(0.05, 0.05, (50, 50))
    return Layer(picture, to_world, 0.0)


@dataclass
class SheetCardSet:
    """A generated demonstration, the truth in the sheet's frame, and how to photograph more."""

    folder: Path
    camera: Camera
    sheet: SheetPose
    design: SheetDesign
    letters: list[str]
    truth: list[dict]  # per operation: card index, its pose before and after (sheet frame)
    faces: list[np.ndarray]
    table: np.ndarray
    statics: list[Layer] = field(default_factory=list)
    cup_id: int | None = None  # the marker a coaster stands on throughout
    places: list[CardPose] | None = None  # where the tutor put each card (world frame; None: the slots)
    card_thickness: float = 0.0015  # how high each card's top lies (its sides are not drawn)

    def layers(self, poses: list[CardPose]) -> list[Layer]:
        sheet = Layer(sheet_picture(self.design), self.sheet.to_world() @ _picture_to_plane(
            *(v / 1000 for v in self.design.size_mm), draw_sheet_shape(self.design)))
        cards = [Layer(f, _card_to_world(p), self.card_thickness, True) for f, p in zip(self.faces, poses)]
        return [sheet, *self.statics, *cards]

    def in_view(self, camera: Camera) -> list[int]:
        """The sheet's markers the camera sees whole (a few pixels inside its raw image), the cup's not."""
        w, h = camera.size
        seen = []
        for m in self.design.layout().markers:
            corners = camera.project((np.c_[m.table_corners(), np.ones(4)] @ self.sheet.to_world().T)[:, :2])
            if m.id != self.cup_id and (corners > 6).all() and (corners < [w - 7, h - 7]).all():
                seen.append(m.id)
        return seen

    def photo(self, poses: list[CardPose], rng: np.random.Generator, camera: Camera | None = None,
              markers_left: int | None = None) -> np.ndarray:
        """A photograph of the cards at ``poses`` (world frame); with ``markers_left``, a hand covers
        all of the sheet's markers but that many of those in view."""
        camera = camera or self.camera
        layers = self.layers(poses)
        if markers_left is not None:
            seen = self.in_view(camera)
            keep = set(rng.choice(seen, min(markers_left, len(seen)), replace=False).tolist())
            layers += _hand(self.design, self.sheet, [m.id for m in self.design.layout().markers if m.id not in keep])
        return photograph(camera, self.table, layers, rng)

    def world_photo(self, placed: int, rng: np.random.Generator, camera: Camera | None = None,
                    markers_left: int | None = None) -> tuple[np.ndarray, list[CardPose]]:
        """A new photograph (by ``camera``, else the demonstration's): the first ``placed`` cards
        where the tutor put them, the others about the table off every place; the poses in the
        sheet's frame."""
        places = self.places or [slot(k) for k in range(len(self.letters))]
        done = places[:placed]
        poses = done + scattered(rng, len(self.letters) - placed, places)
        image = self.photo(poses, rng, camera, markers_left)
        return image, [self.sheet.pose_in_sheet(p) for p in poses]

    def homography(self, camera: Camera | None = None) -> np.ndarray:
        """The true table (sheet frame, m) -> undistorted image homography of ``camera``."""
        return (camera or self.camera).plane_homography(0.0) @ self.sheet.to_world()


@lru_cache(maxsize=2)
def draw_sheet_shape(design: SheetDesign) -> tuple[int, int]:
    return draw_sheet(design, SHEET_DPI).shape[:2]


def laid_anywhere(rng: np.random.Generator, n: int, avoid: list[CardPose] = ()) -> list[CardPose]:
    """``n`` places in a row between the scattered cards and the baseline, each a little off the row
    and at any turn, farther apart than a card's diagonal, from each other and from ``avoid``."""
    out: list[CardPose] = []
    for k in range(n):
        for _ in range(2000):
            p = CardPose(-0.27 + k * 0.1 + rng.uniform(-0.004, 0.004), rng.uniform(-0.125, -0.095),
                         rng.uniform(-math.pi, math.pi))
            if all(math.hypot(p.x - q.x, p.y - q.y) > 0.095 for q in [*avoid, *out]):
                break
        else:
            raise RuntimeError("no room for the cards")
        out.append(p)
    return out


def sheet_card_demonstration(folder: Path, seed: int, n_cards: int = 4, size: tuple[int, int] = (1280, 960),
                             distortion: np.ndarray | None = None, handheld: bool = False, cup: bool = True,
                             hand: dict[str, int] | None = None, intrinsics: bool | None = None,
                             design: SheetDesign = SHEET, style: str = "framed",
                             anywhere: bool = False, card_thickness: float = 0.0015) -> SheetCardSet:
    """Write a demonstration folder; see the module docstring. ``hand`` maps a frame ("op02_post")
    to how many of the sheet's markers in view a hand leaves uncovered in it; ``intrinsics``
    (default: with a lens) puts the camera's intrinsics (and the lens's distortion) in ``demo.json``.
    ``style`` is the cards' print (:data:`photos.STYLES`); ``anywhere`` puts them down at places of
    their own (:func:`laid_anywhere`) instead of the slots; ``card_thickness`` (m) is how high the
    cards' tops lie (paper is 0.0003)."""
    rng = np.random.default_rng([seed, 78])
    camera = random_camera(rng, size, distortion)
    sheet = random_sheet_pose(rng)
    letters = list(rng.choice(list("ABCDEFGHJKLMNPRSTUVWXYZ"), n_cards, replace=False))
    faces = [STYLES[style](letter, rng) for letter in letters]
    ids = [m.id for m in design.layout().markers]
    cup_id = int(rng.choice(ids)) if cup else None
    statics = [_cup(design, sheet, cup_id)] if cup_id is not None else []
    card_set = SheetCardSet(Path(folder), camera, sheet, design, letters, [], faces, _table_texture(rng), statics,
                            cup_id, card_thickness=card_thickness)
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    poses = scattered(rng, n_cards)
    card_set.places = laid_anywhere(rng, n_cards, poses) if anywhere else None
    ops = []
    for k in range(n_cards):
        pre = list(poses)
        poses[k] = card_set.places[k] if card_set.places else slot(k)
        for name, state in ((f"op{k + 1:02d}_pre", pre), (f"op{k + 1:02d}_post", poses)):
            shot_camera = moved(camera, rng) if handheld else camera
            image = card_set.photo(state, rng, shot_camera, (hand or {}).get(name))
            cv2.imwrite(str(folder / f"{name}.png"), cv2.cvtColor(image, cv2.COLOR_RGB2BGR))
        ops.append({"pre": f"op{k + 1:02d}_pre.png", "post": f"op{k + 1:02d}_post.png"})
        card_set.truth.append({"card": k, "pre": sheet.pose_in_sheet(pre[k]), "post": sheet.pose_in_sheet(poses[k])})
    (folder / "markers.json").write_text(json.dumps(sheet_json(design, SHEET_DPI), indent=1))
    calibration: dict = {"markers": "markers.json"}
    if intrinsics if intrinsics is not None else distortion is not None:
        K = camera.K
        calibration["intrinsics"] = {"fx": K[0, 0], "fy": K[1, 1], "cx": K[0, 2], "cy": K[1, 2], "width": size[0],
                                     "height": size[1]}
        if distortion is not None:
            calibration["intrinsics"]["distortion"] = [float(d) for d in distortion]
    manifest = {"format": "vsl-demonstration/1", "calibration": calibration, "operations": ops,
                "source": {"generator": "tests/marker_photos.py", "seed": seed, "cards": letters}}
    (folder / "demo.json").write_text(json.dumps(manifest, indent=1))
    return card_set
