"""Bad input, as a user gives it to the installed ``vsl``: one line on stderr, ``vsl: error: ...``,
the documented exit status, no traceback, and nothing of the user's lost or half-written."""

import json
import os
import shutil
import stat
import subprocess
import sys
from pathlib import Path

import pytest

VSL = shutil.which("vsl", path=str(Path(sys.executable).parent)) or shutil.which("vsl")
TASKS = Path(__file__).resolve().parents[1] / "sim" / "tasks"


def vsl(*args, cwd=None, stdin=None):
    return subprocess.run([VSL, *map(str, args)], capture_output=True, text=True, cwd=cwd, timeout=600,
                          stdin=subprocess.DEVNULL)


def refused(r, status=1, says=""):
    lines = r.stderr.strip().splitlines()
    assert r.returncode == status, (r.returncode, r.stderr[-2000:])
    assert len(lines) == 1 and lines[0].startswith("vsl: error: "), r.stderr[-2000:]
    assert "Traceback" not in r.stderr
    assert says in lines[0], lines[0]
    return lines[0]


@pytest.fixture(scope="module")
def demo(tmp_path_factory):
    folder = tmp_path_factory.mktemp("bad") / "demo"
    r = vsl("demo", "alphabet-ordering", "--out", folder, "--seed", 0)
    assert r.returncode == 0, r.stderr
    return folder


def test_the_version_and_usage_errors():
    r = vsl("--version")
    assert r.returncode == 0 and r.stdout.startswith("vsl ") and r.stdout.split()[1][0].isdigit()
    refused(vsl("run", "tower-of-hanoi", "--seed", "-1"), 2, "--seed")
    refused(vsl("demo", "tower-of-hanoi", "--out", "x", "--seed", "two"), 2, "--seed")
    refused(vsl("plan", "d.pddl", "p.pddl", "--timeout", "nan"), 2, "--timeout")
    refused(vsl("plan", "d.pddl", "p.pddl", "--timeout", "0"), 2, "--timeout")
    refused(vsl("bench", "arm", "--trials", "0"), 2, "--trials")
    refused(vsl("bench", "perception", "--seeds", "0"), 2, "--seeds")
    refused(vsl("compare", "tower-of-hanoi", "--seeds", "0"), 2, "--seeds")
    refused(vsl("compare", "tower-of-hanoi", "--workers", "-3"), 2, "--workers")
    refused(vsl("frobnicate"), 2)


def test_outputs_that_cannot_be_written_are_refused_before_any_work(tmp_path, demo):
    folder = tmp_path / "a-folder"
    folder.mkdir()
    afile = tmp_path / "a-file"
    afile.write_text("mine")
    refused(vsl("run", "tower-of-hanoi", "--json", folder), 1, "is a folder")
    refused(vsl("compare", "tower-of-hanoi", "--seeds", 1, "--json", folder), 1, "is a folder")
    refused(vsl("learn", demo, "--json", folder), 1, "is a folder")
    refused(vsl("bench", "arm", "--json", folder), 1, "is a folder")
    refused(vsl("run", "tower-of-hanoi", "--out", afile), 1, "not a folder")
    refused(vsl("pddl", demo, "--world", demo / "op01_pre.png", "--out", afile), 1, "not a folder")
    refused(vsl("demo", "tower-of-hanoi", "--out", afile), 1, "not a folder")
    assert afile.read_text() == "mine"
    if os.geteuid() != 0:  # root may write anywhere
        locked = tmp_path / "locked"
        locked.mkdir(mode=0o500)
        refused(vsl("compare", "tower-of-hanoi", "--seeds", 1, "--out", locked / "study"), 1, "permission denied")


def test_pddl_never_leaves_a_new_domain_beside_an_old_problem(tmp_path, demo):
    out = tmp_path / "pddl"
    out.mkdir()
    (out / "domain.pddl").write_text("old domain")
    (out / "problem.pddl").mkdir()
    refused(vsl("pddl", demo, "--world", demo / "op01_pre.png", "--world-depth", demo / "op01_pre_depth.png",
                "--out", out), 1, "problem.pddl is a folder")
    assert (out / "domain.pddl").read_text() == "old domain"


def test_task_files_with_bad_text_or_numbers(tmp_path):
    base = (TASKS / "alphabet-ordering.toml").read_text()
    cases = {
        "latin1.toml": ('name = "caf\xe9"\n'.encode("latin-1"), "not UTF-8"),
        "nan.toml": ((base + "\n[scoring]\nxy_tol = nan\n").encode(), "expected a finite number"),
        "inf.toml": (base.replace("pose = [-0.24, -0.05, 0]", "pose = [-0.24, inf, 0]").encode(), "pose"),
        "huge.toml": (base.replace("pose = [-0.24, -0.05, 0]", "pose = [-0.24, 1" + "0" * 400 + ", 0]").encode(),
                      "pose"),
        "hidden.toml": ((base.replace("[reproduction]", "[reproduction]\nhidden = [[1]]")).encode(), "hidden"),
        "sample.toml": (base.replace('{ sample = ["A", "B", "C", "D"], region = [-0.19',
                                     '{ sample = [["A"], "B", "C", "D"], region = [-0.19').encode(), "sample"),
    }
    for name, (data, says) in cases.items():
        (tmp_path / name).write_bytes(data)
        refused(vsl("run", tmp_path / name), 1, says)


def test_two_task_files_of_one_name_are_not_merged_into_one_row(tmp_path):
    for copy in ("one.toml", "two.toml"):
        shutil.copy(TASKS / "alphabet-ordering.toml", tmp_path / copy)
    refused(vsl("compare", tmp_path / "one.toml", tmp_path / "two.toml", "--seeds", 1), 1, "both named")


def test_a_problem_for_another_domain_is_refused(tmp_path):
    (tmp_path / "d.pddl").write_text("(define (domain one) (:predicates (p)) "
                                     "(:action a :parameters () :precondition (p) :effect (not (p))))")
    (tmp_path / "p.pddl").write_text("(define (problem x) (:domain two) (:init (p)) (:goal (not (p))))")
    refused(vsl("plan", tmp_path / "d.pddl", tmp_path / "p.pddl"), 1, "for domain 'two'")


def test_a_new_demonstration_keeps_what_else_is_in_the_folder(tmp_path):
    folder = tmp_path / "demo"
    assert vsl("demo", "tower-of-hanoi", "--out", folder, "--seed", 1).returncode == 0
    assert vsl("learn", folder).returncode == 0
    (folder / "notes.txt").write_text("my notes")
    r = vsl("demo", "alphabet-ordering", "--out", ".", "--seed", 0, cwd=folder)  # from inside it
    assert r.returncode == 0, r.stderr
    assert (folder / "notes.txt").read_text() == "my notes" and (folder / "summary.json").is_file()
    manifest = json.loads((folder / "demo.json").read_text())
    assert len(manifest["operations"]) == 4
    assert not (folder / "op05_pre.png").exists()  # the longer demonstration's own images are gone
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")] and \
        not [p for p in folder.iterdir() if p.name.startswith(".")]


def test_written_files_get_the_permissions_of_an_ordinary_write(tmp_path, demo):
    out = tmp_path / "learned.json"
    r = vsl("learn", demo, "--json", out, "--save", tmp_path / "saved")
    assert r.returncode == 0, r.stderr
    umask = os.umask(0)
    os.umask(umask)
    assert stat.S_IMODE(out.stat().st_mode) == 0o666 & ~umask
    assert stat.S_IMODE((tmp_path / "saved").stat().st_mode) == 0o777 & ~umask


def test_json_to_standard_output(demo):
    r = vsl("learn", demo, "--json", "-")
    assert r.returncode == 0, r.stderr
    data = json.loads(r.stdout)  # standard output holds the JSON alone; the other lines went to stderr
    assert data["format"] == "vsl-learned/1" and len(data["operations"]) == 4
    assert "learned 4 operations" in r.stderr and not Path("-").exists()
    tasks = json.loads(vsl("tasks", "--json", "-").stdout)
    assert {"tower-of-hanoi", "domino"} <= {t["name"] for t in tasks}


def test_images_that_are_not_camera_frames(tmp_path, demo):
    import struct
    import zlib

    def chunk(kind, data):
        return struct.pack(">I", len(data)) + kind + data + struct.pack(">I", zlib.crc32(kind + data))

    huge = tmp_path / "huge.png"  # a header claiming 60000x60000 pixels: refused before decoding
    huge.write_bytes(b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", 60000, 60000, 8, 2, 0, 0, 0)))
    refused(vsl("pddl", demo, "--world", huge, "--out", tmp_path / "o"), 1, "60000x60000")
    refused(vsl("pddl", demo, "--world", tmp_path, "--out", tmp_path / "o"), 1, "is a folder")


def test_a_demonstration_whose_images_do_not_fit_its_calibration(tmp_path, demo):
    import cv2

    copy = tmp_path / "demo"
    shutil.copytree(demo, copy)
    small = cv2.resize(cv2.imread(str(copy / "op02_pre.png")), (640, 480))
    for name in ("op02_pre.png", "op02_post.png"):
        cv2.imwrite(str(copy / name), small)
    for name in ("op02_pre_depth.png", "op02_post_depth.png"):
        (copy / name).unlink()
    manifest = json.loads((copy / "demo.json").read_text())
    for key in ("pre_depth", "post_depth"):
        manifest["operations"][1].pop(key, None)
    (copy / "demo.json").write_text(json.dumps(manifest))
    refused(vsl("learn", copy), 1, "640x480")
    deep = tmp_path / "deep"
    deep.mkdir()
    (deep / "demo.json").write_text("[" * 100000 + "]" * 100000)
    refused(vsl("learn", deep), 1, "demo.json")


def test_a_swapped_calibration_pair_is_refused():
    import numpy as np

    from vsl.camera.calibration import Calibration
    from vsl.errors import CalibrationError

    table = np.array([[x, y] for x in (-0.3, -0.1, 0.1, 0.3) for y in (-0.2, -0.07, 0.07, 0.2)])
    image = 600 + 1500 * table * np.array([1, -1])
    Calibration(image, table)  # consistent pairs are accepted
    swapped = image.copy()
    swapped[[5, 6]] = swapped[[6, 5]]  # two fiducials' pairs mixed up: the 14 others outvote them
    with pytest.raises(CalibrationError, match=r"point pair [56] .* mm off"):
        Calibration(swapped, table)
    with pytest.raises(CalibrationError, match="millimetres"):
        Calibration(image, table * 1000)


def test_a_link_out_of_the_demonstration_folder_is_refused(tmp_path, demo):
    copy = tmp_path / "demo"
    shutil.copytree(demo, copy)
    outside = tmp_path / "elsewhere.png"
    shutil.copy(copy / "op01_pre.png", outside)
    (copy / "op01_pre.png").unlink()
    (copy / "op01_pre.png").symlink_to(outside)
    refused(vsl("learn", copy), 1, "outside the demonstration folder")


def test_a_layout_that_cannot_be_made_leaves_nothing_in_the_temporary_folder(tmp_path):
    base = (TASKS / "alphabet-ordering.toml").read_text()
    cramped = base.replace('region = [-0.19, 0.05, 0.28, 0.22]', 'region = [0.0, 0.1, 0.05, 0.15]')
    assert cramped != base
    (tmp_path / "cramped.toml").write_text(cramped)
    scratch = tmp_path / "tmp"
    scratch.mkdir()
    r = subprocess.run([VSL, "run", str(tmp_path / "cramped.toml")], capture_output=True, text=True, timeout=600,
                       env={**os.environ, "TMPDIR": str(scratch)}, stdin=subprocess.DEVNULL)
    refused(r, 1)
    assert not list(scratch.iterdir()), list(scratch.iterdir())


def test_swapped_pre_and_post_images_are_warned_of(tmp_path, demo):
    copy = tmp_path / "demo"
    shutil.copytree(demo, copy)
    manifest = json.loads((copy / "demo.json").read_text())
    op = manifest["operations"][1]
    op["pre"], op["post"] = op["post"], op["pre"]
    op["pre_depth"], op["post_depth"] = op["post_depth"], op["pre_depth"]
    (copy / "demo.json").write_text(json.dumps(manifest))
    r = vsl("learn", copy)
    warnings = [line for line in r.stderr.splitlines() if line.startswith("vsl: warning: ")]
    assert r.returncode == 0 and warnings and all("swapped" in w for w in warnings), r.stderr
    assert "operation 2's pre-action image" in warnings[0]
    clean = vsl("learn", demo, "--json", tmp_path / "clean.json")
    assert "warning" not in clean.stderr


def test_a_mirrored_calibration_names_the_demonstration(tmp_path, demo):
    copy = tmp_path / "demo"
    shutil.copytree(demo, copy)
    manifest = json.loads((copy / "demo.json").read_text())
    manifest["calibration"]["table_points"] = [[y, x] for x, y in manifest["calibration"]["table_points"]]
    (copy / "demo.json").write_text(json.dumps(manifest))
    line = refused(vsl("learn", copy), 1, "below the table")
    assert str(copy / "demo.json") in line


def test_depth_without_intrinsics_names_the_demonstration(tmp_path, demo):
    copy = tmp_path / "demo"
    shutil.copytree(demo, copy)
    manifest = json.loads((copy / "demo.json").read_text())
    del manifest["calibration"]["intrinsics"]
    (copy / "demo.json").write_text(json.dumps(manifest))
    line = refused(vsl("learn", copy), 1, "depth needs the camera's intrinsics")
    assert str(copy / "demo.json") in line


def test_a_demonstration_folder_is_read_image_by_image(demo):
    import tracemalloc

    from vsl.learning.demonstration import load_demonstration

    tracemalloc.start()
    loaded = load_demonstration(demo)
    held = tracemalloc.get_traced_memory()[0]
    tracemalloc.stop()
    # four operations of 1280x960 colour and depth would be 90 MB decoded; loading checks their
    # headers only, and each image is read when it is used
    assert held < 5e6, held
    assert loaded.operations[0].pre.rgb.shape == (960, 1280, 3)
