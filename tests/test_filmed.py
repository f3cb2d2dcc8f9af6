"""A filmed demonstration: demo.json names a recording, vsl learn cuts it into operations, writes
the frames it chose and their times, and learns them as it learns stills (vsl/learning/filmed.py)."""

from __future__ import annotations

import functools
import json

import cv2
import numpy as np
import pytest

from test_recording import FPS, H, W, Film
from vsl.cli.main import main
from vsl.errors import DemonstrationError
from vsl.learning.demonstration import load_demonstration
from vsl.learning.filmed import needs_cut, prepare_demonstration

# the film looks straight down at the table, a millimetre a pixel; table y runs up the image
CALIBRATION = {"image_points": [[0, 0], [W - 1, 0], [W - 1, H - 1], [0, H - 1], [W / 2, H / 3]],
               "table_points": [[0, (H - 1) / 1000], [(W - 1) / 1000, (H - 1) / 1000], [(W - 1) / 1000, 0], [0, 0],
                                [W / 2000, (H - 1 - H / 3) / 1000]]}


def table_xy(px: tuple[float, float]) -> np.ndarray:
    return np.array([px[0] / 1000, (H - 1 - px[1]) / 1000])


def filmed(folder, film: Film, video: str = "frames/") -> None:
    folder.mkdir()
    if video.endswith("/"):
        (folder / video).mkdir()
        for f in film.frames:
            cv2.imwrite(str(folder / video / f"{f.index:05d}.png"), cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR))
    else:
        writer = cv2.VideoWriter(str(folder / video), cv2.VideoWriter_fourcc(*"mp4v"), FPS, (W, H))
        for f in film.frames:
            writer.write(cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR))
        writer.release()
    manifest = {"format": "vsl-demonstration/1", "calibration": CALIBRATION, "video": video}
    if video.endswith("/"):
        manifest["fps"] = FPS
    (folder / "demo.json").write_text(json.dumps(manifest))


@functools.lru_cache(maxsize=1)  # (drawn once for the tests that read it)
def two_moves() -> tuple[Film, list[tuple]]:
    film = Film(11).hold(6)
    moves = [("red", tuple(film.blocks["red"][:2]), (210, 270)), ("blue", tuple(film.blocks["blue"][:2]), (400, 80))]
    for name, _, to in moves:
        film.operation(name, to).hold(5)
    # and a hand that comes and goes over the green block without moving it
    green = tuple(film.blocks["green"][:2])
    film.move(None, green, 5).hold(4, green).move(green, None, 5).hold(6)
    return film, moves


@pytest.mark.parametrize("video", ["frames/", "tutor.mp4"])
def test_vsl_learn_cuts_a_film_into_an_ordinary_demonstration_and_learns_it(tmp_path, capsys, video):
    film, moves = two_moves()
    folder = tmp_path / "demo"
    filmed(folder, film, video)
    with pytest.raises(DemonstrationError, match="no operations yet; vsl learn .* cuts it"):
        load_demonstration(folder)
    assert needs_cut(folder)
    assert main(["learn", str(folder)]) == 0
    out = capsys.readouterr().out
    assert "into 2 operations" in out and "no operation: the hand came and went, nothing changed" in out
    manifest = json.loads((folder / "demo.json").read_text())
    assert manifest["video"] == video and manifest["calibration"] == CALIBRATION
    ops = manifest["operations"]
    assert [(op["pre_frame"], op["post_frame"]) for op in ops] == film.marks
    assert ops[0]["pre"] == "op01_pre.png" and ops[1]["post"] == "op02_post.png"
    assert ops[0]["post_time"] == pytest.approx(film.marks[0][1] / FPS)
    assert all((folder / op[k]).is_file() for op in ops for k in ("pre", "post"))
    # an ordinary demonstration folder now: it loads, and learning again does not cut again
    assert len(load_demonstration(folder)) == 2 and not needs_cut(folder)
    learned = json.loads((folder / "summary.json").read_text())
    for op, (_, start, end) in zip(learned["operations"], moves):
        for seen, px in ((op["pick"], start), (op["place"], end)):
            assert np.hypot(*(np.array([seen["x"], seen["y"]]) - table_xy(px))) < 0.003, (seen, px)
    assert main(["learn", str(folder)]) == 0
    assert "cut " not in capsys.readouterr().out


def test_a_recording_replaced_is_cut_again_and_stale_frames_go(tmp_path):
    film, _ = two_moves()
    folder = tmp_path / "demo"
    filmed(folder, film)
    demo, report = prepare_demonstration(folder)
    assert report is not None and len(demo) == 2
    # a shorter film in its place: one operation
    short = Film(12).hold(6).operation("green", (100, 300)).hold(6)
    for f in (folder / "frames").iterdir():
        f.unlink()
    for f in short.frames:
        cv2.imwrite(str(folder / "frames" / f"{f.index:05d}.png"), cv2.cvtColor(f.rgb, cv2.COLOR_RGB2BGR))
    assert needs_cut(folder)
    demo, report = prepare_demonstration(folder)
    assert len(demo) == 1 and report.frames == len(short.frames)
    assert not (folder / "op02_pre.png").exists()


def test_two_objects_in_one_motion_is_one_line_from_vsl_learn(tmp_path, capsys):
    film = Film(5).hold(8)
    red, blue = tuple(film.blocks["red"][:2]), tuple(film.blocks["blue"][:2])
    film.move(None, red, 5).move(red, (200, 280), 5, carried="red")
    film.move((200, 280), blue, 5).move(blue, (440, 40), 5, carried="blue").move((440, 40), None, 5).hold(8)
    folder = tmp_path / "demo"
    filmed(folder, film)
    assert main(["learn", str(folder)]) == 1
    err = capsys.readouterr().err.strip()
    assert err == (f"vsl: error: {folder / 'frames'}: two objects moved in one motion between 0.7 s and 3.3 s "
                   "(frames 7-33); demonstrate one object per motion")
    assert "operations" not in json.loads((folder / "demo.json").read_text())  # nothing half written
    assert sorted(p.name for p in folder.iterdir()) == ["demo.json", "frames"]


def test_a_film_in_which_nothing_moved_and_bad_names_are_refused(tmp_path, capsys):
    folder = tmp_path / "demo"
    filmed(folder, Film(13).hold(20))
    assert main(["learn", str(folder)]) == 1
    assert "no operation found: the table was the same at every still moment" in capsys.readouterr().err
    manifest = json.loads((folder / "demo.json").read_text())
    for bad, says in (("../elsewhere.mp4", "video: expected a file or folder name inside the folder"),
                      ("missing.mp4", "recording is missing")):
        (folder / "demo.json").write_text(json.dumps({**manifest, "video": bad}))
        assert main(["learn", str(folder)]) == 1
        assert says in capsys.readouterr().err
