"""Reading a recording and cutting it into operations by stillness (vsl/camera/recording.py, cutting.py), on frame sequences
drawn here: a table, coloured blocks, and a hand and arm that reach in from the image's edge."""

from __future__ import annotations

import numpy as np
import pytest
import cv2

from vsl.camera.cutting import Cutter, CutParams, compare, glance
from vsl.camera.recording import Frame, RecordingError, open_recording, read_frames

W, H, FPS = 480, 360, 10.0
YY, XX = (np.mgrid[0:H, 0:W].astype(np.float32) / np.array([H, W], np.float32)[:, None, None]) - 0.5


class Film:
    """A scripted recording: ``hold`` and ``move`` append frames of the table with its blocks and,
    where given, the hand; each frame with its own sensor noise and, with ``flicker``, its own
    exposure and a gradient of light."""

    def __init__(self, seed: int = 0, noise: float = 3.0, flicker: float = 0.0):
        self.rng = np.random.default_rng(seed)
        grain = cv2.GaussianBlur(self.rng.normal(0, 14, (H, W)).astype(np.float32), (0, 0), 2.0)
        self.table = np.clip(np.array([196, 184, 160], np.float32) + grain[:, :, None], 0, 255)
        self.blocks = {"red": [120, 90, (200, 40, 40)], "blue": [330, 240, (40, 60, 190)],
                       "green": [300, 100, (40, 150, 60)]}
        self.looks = {name: self._look(colour) for name, (_, _, colour) in self.blocks.items()}
        self.noise, self.flicker = noise, flicker
        self.frames: list[Frame] = []
        self.marks: list[tuple[int, int]] = []  # per operation: the last frame before it, the first after

    def _look(self, colour) -> np.ndarray:
        """A block's top, 44 x 32 pixels: its colour with a pattern of its own."""
        pattern = cv2.GaussianBlur(self.rng.normal(0, 1, (32, 44)).astype(np.float32), (0, 0), 1.5)
        top = np.array(colour, np.float32) * (1 + 0.6 * np.clip(pattern / pattern.std(), -1.5, 1.5))[:, :, None]
        return np.clip(top, 10, 215)  # well exposed: a brighter frame does not saturate

    def _paste(self, img: np.ndarray, look: np.ndarray, x: float, y: float) -> None:
        h, w = look.shape[:2]
        x0, y0 = int(round(x)) - w // 2, int(round(y)) - h // 2
        img[y0:y0 + h, x0:x0 + w] = look

    def draw(self, hand: tuple[float, float] | None, carried: str | None = None) -> np.ndarray:
        img = self.table.copy()
        for name, (x, y, _) in self.blocks.items():
            if name != carried:
                self._paste(img, self.looks[name], x, y)
        if hand is not None:
            x, y = hand
            if carried is not None:  # held up, a little nearer the camera
                self._paste(img, cv2.resize(self.looks[carried], (48, 35)), x, y)
            # the sleeve from beyond the right edge to the wrist, then the palm and fingers
            cv2.line(img, (W + 40, int(y) + 60), (int(x) + 30, int(y) + 8), (70, 80, 120), 34)
            cv2.ellipse(img, (int(x) + 12, int(y)), (26, 18), 0, 0, 360, (224, 172, 150), -1)
            for k in range(4):
                cv2.line(img, (int(x), int(y) - 12 + 8 * k), (int(x) - 22, int(y) - 14 + 9 * k), (224, 172, 150), 6)
        return img

    def _add(self, img: np.ndarray) -> None:
        if self.flicker:
            gain = 1 + self.rng.uniform(-self.flicker, self.flicker)
            gx, gy = self.rng.uniform(-self.flicker / 2, self.flicker / 2, 2)
            img = img * (gain * (1 + gx * XX + gy * YY))[:, :, None]
        img = img + self.noise * self.rng.standard_normal(img.shape, dtype=np.float32)
        k = len(self.frames)
        self.frames.append(Frame(k, k / FPS, np.clip(img, 0, 255).astype(np.uint8)))

    def hold(self, n: int, hand=None, carried=None) -> "Film":
        for _ in range(n):
            self._add(self.draw(hand, carried))
        return self

    def move(self, a, b, n: int, carried=None) -> "Film":
        """The hand from ``a`` to ``b`` (None: beyond the right edge) in ``n`` frames."""
        out = (W + 10.0, (a or b or (0, H / 2))[1])
        a, b = a or out, b or out
        for t in np.linspace(0, 1, n + 1)[1:]:
            p = (a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]))
            if carried is not None:
                self.blocks[carried][:2] = list(p)
            self._add(self.draw(p, carried))
        return self

    def operation(self, name: str, to: tuple[float, float], pause: int = 5) -> "Film":
        """The hand reaches for block ``name``, pauses at the grasp, carries it to ``to``, pauses
        at the release and leaves."""
        at = tuple(self.blocks[name][:2])
        before = len(self.frames) - 1
        self.move(None, at, 6).hold(pause, at, name)
        self.move(at, to, 6, carried=name).hold(pause, to, None)
        self.move(to, None, 6)
        self.marks.append((before, len(self.frames)))
        return self

    def cut(self, params: CutParams | None = None):
        cutter = Cutter(params or CutParams(), "film")
        cuts = list(cutter.run(self.frames))
        return cuts, cutter


def test_still_frames_are_one_scene_and_no_operation():
    cuts, cutter = Film().hold(20).cut()
    assert cuts == [] and [s.kind for s in cutter.spells] == ["scene"] and cutter.warnings == []


def test_a_hand_that_comes_and_goes_without_moving_anything_is_no_operation():
    film = Film(1).hold(8)
    at = tuple(film.blocks["blue"][:2])
    film.move(None, at, 6).hold(6, at).move(at, None, 6).hold(8)  # reaches over the blue block, pauses, leaves
    cuts, cutter = film.cut()
    assert cuts == []
    assert [s.kind for s in cutter.spells] == ["scene", "tutor", "nothing", "scene"]
    nothing = cutter.spells[2]
    assert nothing.start == pytest.approx(7 / FPS) and nothing.end == pytest.approx(26 / FPS)


def test_an_operation_with_pauses_of_the_hand_in_view_is_one_operation_from_the_frames_around_it():
    film = Film(2).hold(8).operation("red", (200, 260), pause=6).hold(8)
    cuts, cutter = film.cut()
    assert len(cuts) == 1, cutter.spells
    cut = cuts[0]
    # pre: the last still frame before the hand came; post: the first still frame after it left
    assert (cut.pre.index, cut.post.index) == film.marks[0] == (7, 8 + 6 + 6 + 6 + 6 + 6)
    assert cut.regions == 2
    assert [s.kind for s in cutter.spells] == ["scene", "tutor", "tutor", "operation", "scene"]
    # the frames chosen show the table without the hand: the red block where it was, then where it went
    assert film.frames[cut.pre.index] is cut.pre
    before = cut.pre.rgb[90 - 10:90 + 10, 120 - 15:120 + 15].reshape(-1, 3).mean(0)
    after = cut.post.rgb[260 - 10:260 + 10, 200 - 15:200 + 15].reshape(-1, 3).mean(0)
    assert before[0] > 150 > before[2] and after[0] > 150 > after[2]


def test_operations_one_after_another_each_from_the_scene_the_last_one_left():
    film = Film(3).hold(6).operation("red", (200, 260)).hold(5).operation("blue", (420, 60)).hold(5)
    film.operation("red", (80, 300)).hold(6)
    cuts, _ = film.cut()
    assert len(cuts) == 3
    assert all(a.post.index <= b.pre.index for a, b in zip(cuts, cuts[1:]))
    assert [(c.pre.index, c.post.index) for c in cuts] == film.marks


@pytest.mark.parametrize("flicker", [0.06, 0.12])
def test_exposure_flicker_and_noise_are_not_motion(flicker):
    film = Film(4, noise=4.0, flicker=flicker).hold(30)
    cuts, cutter = film.cut()
    assert cuts == [] and [s.kind for s in cutter.spells] == ["scene"]
    # and through flicker an operation is still one operation
    film.operation("green", (100, 280)).hold(8)
    cuts, cutter = film.cut()
    assert [(c.pre.index, c.post.index) for c in cuts] == film.marks == [(29, 58)]


def test_flicker_without_exposure_matching_would_be_motion():
    """The test above can fail: the same frames without the gain fit differ by more than the noise."""
    film = Film(4, noise=4.0, flicker=0.12).hold(12)
    g = [glance(f.rgb) for f in film.frames]
    raw = [float(np.abs(a - b).max(axis=2).mean()) for a, b in zip(g, g[1:])]
    assert max(raw) > 10  # grey levels of mean difference between two frames of one still table
    assert not any(compare(a, b).changed for a, b in zip(g, g[1:]))


def test_two_objects_moved_in_one_motion_is_a_one_line_error_naming_the_frame_times():
    film = Film(5).hold(8)
    red, blue = tuple(film.blocks["red"][:2]), tuple(film.blocks["blue"][:2])
    film.move(None, red, 5).move(red, (200, 280), 5, carried="red")
    film.move((200, 280), blue, 5).move(blue, (440, 40), 5, carried="blue").move((440, 40), None, 5).hold(8)
    with pytest.raises(RecordingError) as e:
        film.cut()
    message = str(e.value)
    assert "\n" not in message
    assert message == ("film: two objects moved in one motion between 0.7 s and 3.3 s (frames 7-33); "
                       "demonstrate one object per motion")


def test_a_recording_that_ends_in_a_motion_warns_and_leaves_it_out():
    film = Film(6).hold(6).operation("red", (200, 260)).hold(6)
    film.move(None, tuple(film.blocks["blue"][:2]), 6)
    cuts, cutter = film.cut()
    assert len(cuts) == 1
    assert len(cutter.warnings) == 1 and "ends in a motion that began at 3.9 s" in cutter.warnings[0]


def test_a_recording_never_still_is_refused():
    film = Film(7)
    film.move((10, 10), (400, 300), 12)
    with pytest.raises(RecordingError, match="never still"):
        film.cut()


def test_a_folder_of_numbered_frames_and_a_video_file_are_read_as_streams(tmp_path):
    film = Film(8).hold(4).operation("blue", (100, 100)).hold(6)
    folder = tmp_path / "frames"
    folder.mkdir()
    for f in film.frames:  # numbered without padding: read in the order of the numbers
        cv2.imwrite(str(folder / f"frame{f.index}.png"), cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR))
    (folder / "notes.txt").write_text("not a frame")
    rec = open_recording(folder, fps=5.0)
    assert rec.frames == len(film.frames) and rec.fps == 5.0
    frames = read_frames(rec)
    first = next(frames)
    assert first.index == 0 and np.array_equal(first.rgb, film.frames[0].rgb)
    cuts = list(Cutter(where=str(folder)).run([first, *frames]))
    assert [(c.pre.index, c.post.index) for c in cuts] == film.marks == [(3, 32)]
    assert cuts[0].post.time == pytest.approx(32 / 5.0)
    video = tmp_path / "tutor.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), FPS, (W, H))
    for f in film.frames:
        writer.write(cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR))
    writer.release()
    rec = open_recording(video)
    assert rec.fps == FPS and rec.frames == len(film.frames)
    cuts = list(Cutter().run(read_frames(rec)))
    assert [(c.pre.index, c.post.index) for c in cuts] == film.marks


def test_what_is_not_a_recording_is_one_line(tmp_path):
    (tmp_path / "empty").mkdir()
    (tmp_path / "junk.mp4").write_bytes(b"not a video at all")
    for path, says in ((tmp_path / "missing.mp4", "recording is missing"),
                       (tmp_path / "empty", "no numbered images"),
                       (tmp_path / "junk.mp4", "not a video OpenCV can read")):
        with pytest.raises(RecordingError, match=says):
            open_recording(path)
    with pytest.raises(RecordingError, match="fps must be a positive number"):
        open_recording(tmp_path / "empty", fps=0)
