"""The demonstration folder: what the tutor records, how it round-trips, how bad folders are reported."""

import json
import shutil

import numpy as np
import pytest

from vsl.learning.demonstration import FORMAT, load_demonstration, save_demonstration
from vsl.errors import VslError


def test_recorded_hanoi_has_seven_operations_and_fourteen_images(hanoi_demo):
    manifest = json.loads((hanoi_demo / "demo.json").read_text())
    assert manifest["format"] == FORMAT
    assert len(manifest["operations"]) == 7
    rgb = sorted(p.name for p in hanoi_demo.glob("op*_p*.png") if "depth" not in p.name)
    assert len(rgb) == 14
    assert manifest["operations"][0] == {"pre": "op01_pre.png", "post": "op01_post.png",
                                         "pre_depth": "op01_pre_depth.png", "post_depth": "op01_post_depth.png"}
    cal = manifest["calibration"]
    assert len(cal["image_points"]) == len(cal["table_points"]) >= 8
    assert cal["intrinsics"]["width"] == 1280


def test_each_operation_changes_the_image_and_consecutive_ones_chain(hanoi_demo):
    demo = load_demonstration(hanoi_demo)
    for i, op in enumerate(demo.operations):
        diff = np.abs(op.pre.rgb.astype(int) - op.post.rgb.astype(int)).sum(2)
        assert (diff > 60).sum() > 500, f"operation {i + 1} changed nothing visible"
        if i:
            assert np.array_equal(demo.operations[i - 1].post.rgb, op.pre.rgb)


def test_save_load_round_trip(hanoi_demo, tmp_path):
    demo = load_demonstration(hanoi_demo)
    out = save_demonstration(tmp_path / "copy", demo)
    again = load_demonstration(out)
    assert again.calibration.to_dict() == demo.calibration.to_dict()
    assert len(again) == len(demo)
    for a, b in zip(demo.operations, again.operations):
        assert np.array_equal(a.pre.rgb, b.pre.rgb) and np.array_equal(a.post.rgb, b.post.rgb)
        np.testing.assert_allclose(np.nan_to_num(a.pre.depth), np.nan_to_num(b.pre.depth), atol=1e-6)
    assert json.loads((out / "demo.json").read_text()) == json.loads((hanoi_demo / "demo.json").read_text())


def test_photographs_without_depth_or_intrinsics_load(tmp_path, hanoi_demo):
    folder = tmp_path / "photos"
    folder.mkdir()
    for name in ("op01_pre.png", "op01_post.png"):
        shutil.copy(hanoi_demo / name, folder / name)
    clicked = {"image_points": [[100, 100], [1100, 110], [1120, 900], [90, 880]],
               "table_points": [[-0.3, 0.2], [0.3, 0.2], [0.3, -0.2], [-0.3, -0.2]]}
    (folder / "demo.json").write_text(json.dumps({"format": FORMAT, "calibration": clicked,
                                                  "operations": [{"pre": "op01_pre.png", "post": "op01_post.png"}]}))
    demo = load_demonstration(folder)
    assert demo.operations[0].pre.depth is None
    assert demo.calibration.intrinsics is None


def _broken(tmp_path, hanoi_demo, edit):
    folder = tmp_path / "bad"
    shutil.copytree(hanoi_demo, folder)
    edit(folder)
    return folder


@pytest.mark.parametrize("edit,expect", [
    (lambda f: (f / "op03_post.png").unlink(), "op03_post.png: no such image file"),
    (lambda f: (f / "op02_pre.png").write_bytes(b"\x89PNG garbage"), "op02_pre.png: not a readable image"),
    (lambda f: (f / "demo.json").write_text((f / "demo.json").read_text().replace(FORMAT, "vsl-demonstration/9")),
     "format is 'vsl-demonstration/9'"),
    (lambda f: (f / "demo.json").write_text("{not json"), "demo.json: not valid JSON"),
    (lambda f: (f / "demo.json").unlink(), "demo.json: missing"),
])
def test_bad_folders_name_the_culprit(tmp_path, hanoi_demo, edit, expect):
    folder = _broken(tmp_path, hanoi_demo, edit)
    with pytest.raises(VslError) as e:
        load_demonstration(folder)
    assert expect in str(e.value)


def test_degenerate_calibration_in_demo_json_is_reported(tmp_path, hanoi_demo):
    def collinear(f):
        m = json.loads((f / "demo.json").read_text())
        m["calibration"] = {"image_points": [[0, 0], [10, 10], [20, 20], [30, 30]],
                            "table_points": [[0, 0], [0.1, 0.1], [0.2, 0.2], [0.3, 0.3]]}
        (f / "demo.json").write_text(json.dumps(m))
    with pytest.raises(VslError, match="collinear"):
        load_demonstration(_broken(tmp_path, hanoi_demo, collinear))


def test_save_refuses_to_overwrite_a_foreign_folder(tmp_path, hanoi_demo):
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "thesis.tex").write_text("precious")
    with pytest.raises(VslError, match="not overwriting"):
        save_demonstration(foreign, load_demonstration(hanoi_demo))
    assert (foreign / "thesis.tex").read_text() == "precious"
