"""Every kind of hostile input and fault of issue 26, each given to the installed ``vsl`` as a user
gives it: one ``vsl: error:`` line, the documented exit status, no traceback, and the user's files
unchanged byte for byte (or, for good input once refused, accepted).

The studies' faults (a lock, SIGKILL and SIGTERM, a broken journal line, a full disk under
``vsl compare --out``) are in ``tests/test_study_faults.py``.
"""

import json
import os
import shutil
import time
import zipfile
from pathlib import Path

import numpy as np
import pytest

from faults import accepted, base_task, file_size_limit, leftovers, on_small_disk, refused, snapshot, task_file, vsl

FF = os.fsdecode(b"demo-\xff")  # a folder name whose bytes are not UTF-8


@pytest.fixture
def demo(user_demo):
    return user_demo


@pytest.fixture
def learned(user_learned):
    return user_learned


def copy(src: Path, dst: Path) -> Path:
    shutil.copytree(src, dst)
    return dst


# ============================================================================ the crash

def test_a_folder_name_that_is_not_utf8_is_learned_not_a_crash(tmp_path, demo):
    folder = copy(demo, tmp_path / FF)
    before = snapshot(folder)
    r = vsl("learn", folder)  # was: killed by SIGSEGV inside cv2.imread
    out = accepted(r)
    assert "learned 4 operations" in out and b"demo-\xff/summary.json" in r.stdout  # named by its own bytes
    data = json.loads((folder / "summary.json").read_text())
    assert len(data["operations"]) == 4 and os.fsencode(data["demonstration"]).endswith(b"demo-\xff")
    assert {k: v for k, v in snapshot(folder).items() if k in before} == before
    assert len(list((folder / "overlays").glob("op0*.png"))) == 4


def test_the_library_reads_images_of_such_a_folder(tmp_path, demo):
    from vsl.io import image_size, read_rgb

    folder = copy(demo, tmp_path / FF)
    assert read_rgb(folder / "op01_pre.png").shape == (960, 1280, 3)
    assert image_size(folder / "op01_pre.png") == (1280, 960)


# ============================================================================ data loss

@pytest.mark.parametrize("args, says", [
    (("learn", "{demo}", "--json", "{demo}/demo.json"), "which this command reads"),
    (("learn", "{demo}", "--json", "{demo}/op02_post.png"), "which this command reads"),
    (("learn", "{demo}", "--save", "{demo}"), "would lose DEMO"),
    (("learn", "{demo}", "--save", "{demo}/.."), "would lose DEMO"),
    (("pddl", "{demo}", "--world", "{demo}/op01_pre.png", "--json", "{demo}/demo.json"), "which this command reads"),
    (("pddl", "{demo}", "--world", "{demo}/op01_pre.png", "--out", "{tmp}/p", "--json", "{tmp}/p/domain.pddl"),
     "writes that file too"),
], ids=["json-over-manifest", "json-over-image", "save-over-demo", "save-over-parent", "pddl-json-over-manifest",
        "json-inside-out"])
def test_an_output_that_names_an_input_is_refused_before_any_work(tmp_path, demo, args, says):
    folder = copy(demo, tmp_path / "demo")
    before = snapshot(tmp_path)
    t0 = time.monotonic()
    refused(vsl(*(a.format(demo=folder, tmp=tmp_path) for a in args)), 1, says)
    assert time.monotonic() - t0 < 60
    assert snapshot(tmp_path) == before


def test_a_pddl_file_that_does_not_parse_is_one_line(tmp_path):
    (tmp_path / "d.pddl").write_text("(define (domain d) (:predicates (p)) (:action a :parameters () "
                                     ":precondition (p) :effect (not (p))))")
    (tmp_path / "p.pddl").write_text("define (problem x) (:domain d) (:init (p)) (:goal (not (p))))")  # "(" dropped
    refused(vsl("plan", tmp_path / "d.pddl", tmp_path / "p.pddl"), 1, "p.pddl:1: ")  # the file and the line


def test_plan_and_report_outputs_over_their_inputs(tmp_path):
    (tmp_path / "d.pddl").write_text("(define (domain d) (:predicates (p)) (:action a :parameters () "
                                     ":precondition (p) :effect (not (p))))")
    (tmp_path / "p.pddl").write_text("(define (problem x) (:domain d) (:init (p)) (:goal (not (p))))")
    before = snapshot(tmp_path)
    refused(vsl("plan", tmp_path / "d.pddl", tmp_path / "p.pddl", "--out", tmp_path / "d.pddl"), 1, "d.pddl")
    refused(vsl("plan", tmp_path / "d.pddl", tmp_path / "p.pddl", "--json", tmp_path / "p.pddl"), 1, "p.pddl")
    os.link(tmp_path / "p.pddl", tmp_path / "hard-link.pddl")  # another name of the same file
    refused(vsl("plan", tmp_path / "d.pddl", tmp_path / "p.pddl", "--json", tmp_path / "hard-link.pddl"), 1)
    study = tmp_path / "study"
    study.mkdir()
    (study / "study.json").write_text(json.dumps({"format": "vsl-study/1"}))
    (study / "episodes.jsonl").write_text("")
    before = snapshot(tmp_path)
    refused(vsl("report", study, "--json", study / "episodes.jsonl"), 1, "which this command reads")
    assert snapshot(tmp_path) == before


# ============================================================================ one line, not a traceback

def test_a_name_longer_than_the_file_system_allows(tmp_path, demo):
    refused(vsl("learn", demo, "--json", tmp_path / ("a" * 300 + ".json")), 1, "longer than the file system allows")
    refused(vsl("learn", tmp_path / ("d" * 300)), 1, "longer than the file system allows")
    refused(vsl("run", str(tmp_path / ("t" * 300)) + ".toml"), 1, "longer than the file system allows")


def test_a_file_where_the_overlay_folder_goes(tmp_path, demo):
    (tmp_path / "out_overlays").write_text("mine")
    before = snapshot(tmp_path)
    refused(vsl("learn", demo, "--json", tmp_path / "out.json"), 1, "out_overlays: exists and is not a folder")
    assert snapshot(tmp_path) == before


@pytest.mark.slow
def test_a_file_size_limit_is_one_line_and_leaves_nothing_half_written(tmp_path, demo):
    out = tmp_path / "out"
    out.mkdir()
    (out / "mine.txt").write_text("mine")
    before = snapshot(out)
    r = vsl("learn", demo, "--save", out / "learned", "--json", out / "summary.json",
            preexec_fn=file_size_limit(20_000))  # images of 30-240 kB each cannot be written whole
    refused(r, 1, "a file-size limit")
    assert not leftovers(out) and not (out / "learned").exists()
    assert {k: v for k, v in snapshot(out).items() if k in before} == before
    written = set(snapshot(out)) - set(before)
    for name in written:  # what was written before the limit was reached is whole
        assert name.endswith(".png") and Path(name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


@pytest.mark.slow
def test_bad_numbers_and_groups_in_a_task_file(tmp_path):
    base, hanoi = base_task(), base_task("tower-of-hanoi")
    cases = {
        "negative-seed": (base.replace("seed = 7", "seed = -1", 1), "look.seed"),
        "yaw-high-to-low": (base.replace("yaw = [-60, 60]", "yaw = [60, -60]", 1), "low to high"),
        "negative-gap": (base.replace("gap = 0.03", "gap = -0.03", 1), "gap"),
        "bow-tie": (base.replace("[[0, 0], [0.36, 0], [0.36, 0.018], [0.018, 0.018], [0.018, 0.20], [0, 0.20]]",
                                 "[[0, 0], [0.3, 0.2], [0.3, 0], [0, 0.2]]", 1), "no bow tie"),
        "empty-name": (base.replace('name = "alphabet-ordering"', 'name = ""', 1), "name"),
        "mixed-group": ('interchangeable = [["small", "base1"]]\n' + hanoi, "mixes the landmark"),
        "body-twice": ('interchangeable = [["small", "small"]]\n' + hanoi, "named twice"),
        "off-the-table": (base.replace("region = [-0.12, 0.06, 0.27, 0.22]", "region = [-0.12, 0.06, 2.7, 0.22]", 1),
                          "off the table"),
    }
    for name, (text_, says) in cases.items():
        assert text_ != base and text_ != hanoi, name
        path = task_file(tmp_path, f"{name}.toml", text_)
        before = snapshot(tmp_path)
        refused(vsl("demo", path, "--out", tmp_path / f"{name}-demo"), 1, says)
        assert snapshot(tmp_path) == before and not (tmp_path / f"{name}-demo").exists()


def test_device_files_deep_nesting_and_huge_polygons(tmp_path):
    refused(vsl("run", "/dev/zero"), 1, "a character device, not a task file")
    refused(vsl("plan", "/dev/zero", "/dev/null"), 1, "a character device")
    huge = tmp_path / "huge.toml"
    with open(huge, "wb") as f:  # 2 GB that take no disk
        f.truncate(2 << 30)
    refused(vsl("run", huge), 1, "more than a task file may be (1 MB)")
    deep = task_file(tmp_path, "deep.toml", "a = " + "[" * 5000 + "]" * 5000 + "\n")
    refused(vsl("run", deep), 1, "nested 5000 levels deep")
    dotted = task_file(tmp_path, "dotted.toml", "a" + ".b" * 5000 + " = 1\n")
    refused(vsl("run", dotted), 1, "nested more than 64 levels")
    circle = ", ".join(f"[{0.05 * np.cos(t):.5f}, {0.05 * np.sin(t):.5f}]"
                       for t in np.linspace(0, 2 * np.pi, 10_000, endpoint=False))
    base = base_task()
    poly = task_file(tmp_path, "poly.toml", base.replace(
        "[[0, 0], [0.36, 0], [0.36, 0.018], [0.018, 0.018], [0.018, 0.20], [0, 0.20]]", f"[{circle}]", 1))
    t0 = time.monotonic()
    refused(vsl("demo", poly, "--out", tmp_path / "o"), 1, "at most 256 corners, got 10000")
    assert time.monotonic() - t0 < 60
    from sim.taskfile import load_task
    from vsl.errors import TaskFileError

    t0 = time.perf_counter()
    with pytest.raises(TaskFileError, match="at most 256 corners"):
        load_task(str(poly))
    assert time.perf_counter() - t0 < 1.0


def test_a_polygon_at_the_bound_is_taken_in_under_a_second():
    from sim.meshes import triangulate
    from sim.taskfile import parse_task

    t = np.linspace(0, 2 * np.pi, 256, endpoint=False)
    r = np.where(np.arange(256) % 2 == 0, 0.05, 0.03)  # a star: 128 reflex corners
    star = ", ".join(f"[{x:.5f}, {y:.5f}]" for x, y in zip(r * np.cos(t), r * np.sin(t)))
    text_ = base_task().replace("[[0, 0], [0.36, 0], [0.36, 0.018], [0.018, 0.018], [0.018, 0.20], [0, 0.20]]",
                                f"[{star}]", 1)
    t0 = time.perf_counter()
    spec = parse_task(text_, "star.toml")
    triangles = triangulate(spec.landmarks[0].shape.polygon)
    assert time.perf_counter() - t0 < 1.0 and len(triangles) == 254


def test_an_option_the_mode_ignores_is_a_usage_error(tmp_path):
    problem = task_file(tmp_path, "p.pddl", "(define (problem x) (:domain d) (:init) (:goal (and)))")
    refused(vsl("run", "tower-of-hanoi", "--mode", "direct", "--problem", problem), 2, "--problem is for --mode symbolic")
    refused(vsl("run", "tower-of-hanoi", "--mode", "direct", "--planner", "bfs"), 2, "--planner is for --mode symbolic")
    refused(vsl("run", "tower-of-hanoi", "--classify"), 2, "--classify is for --mode direct")
    refused(vsl("bench", "arm", "--timeout", "3"), 2, "--timeout is for vsl bench planning or vsl bench strips")
    refused(vsl("compare", "roof-placement", "--address", "auto"), 2, "--address is for --backend ray")


# ============================================================================ what was learned, cut

@pytest.mark.parametrize("cut, says", [
    (lambda m: m.pop("operations"), "missing 'operations'"),
    (lambda m: m.__setitem__("operations", []), "operations: expected a non-empty list"),
    (lambda m: m.pop("views"), "missing 'views'"),
    (lambda m: m["operations"][0].__setitem__("thickness_from", ["depth"]), "operations[0].thickness_from: expected one of"),
    (lambda m: m["operations"][0].__setitem__("thickness_from", "a hunch"), "got 'a hunch'"),
], ids=["no-operations", "empty-operations", "no-views", "evidence-of-another-type", "evidence-unknown"])
def test_a_learned_folder_missing_what_it_must_hold(tmp_path, demo, learned, cut, says):
    folder = copy(learned, tmp_path / "learned")
    manifest = json.loads((folder / "learned.json").read_text())
    cut(manifest)
    (folder / "learned.json").write_text(json.dumps(manifest))
    before = snapshot(tmp_path)
    refused(vsl("pddl", folder, "--world", demo / "op01_pre.png", "--out", tmp_path / "pddl"), 1, says)
    assert snapshot(tmp_path) == before


def test_arrays_cut_in_half_or_poisoned(tmp_path, demo, learned):
    half = copy(learned, tmp_path / "half")
    data = (half / "arrays.npz").read_bytes()
    (half / "arrays.npz").write_bytes(data[: len(data) // 2])
    refused(vsl("pddl", half, "--world", demo / "op01_pre.png", "--out", tmp_path / "p1"), 1, "arrays.npz: cannot be read")
    poisoned = copy(learned, tmp_path / "poisoned")
    marker = tmp_path / "pickle-ran"
    payload = f"cos\nsystem\n(S'touch {marker}'\ntR.".encode()  # a pickle that runs a command when loaded
    header = "{'descr': '|O', 'fortran_order': False, 'shape': (1,), }"
    npy = b"\x93NUMPY\x01\x00" + len(header.ljust(118) + "\n").to_bytes(2, "little") + \
        (header.ljust(118) + "\n").encode() + payload
    with zipfile.ZipFile(poisoned / "arrays.npz", "a") as z:
        z.writestr("poison.npy", npy)
    refused(vsl("pddl", poisoned, "--world", demo / "op01_pre.png", "--out", tmp_path / "p2"), 1, "arrays.npz")
    assert not marker.exists()


# ============================================================================ good input once refused

@pytest.mark.slow
def test_a_byte_order_mark_is_taken(tmp_path, demo):
    folder = copy(demo, tmp_path / "demo")
    (folder / "demo.json").write_bytes(b"\xef\xbb\xbf" + (folder / "demo.json").read_bytes())
    accepted(vsl("learn", folder, "--json", tmp_path / "learned.json"))
    assert len(json.loads((tmp_path / "learned.json").read_text())["operations"]) == 4
    task = tmp_path / "bom.toml"
    task.write_bytes(b"\xef\xbb\xbf" + base_task("roof-placement").encode())
    accepted(vsl("demo", task, "--out", tmp_path / "bom-demo"))
    assert (tmp_path / "bom-demo" / "demo.json").is_file()


# ============================================================================ a full disk

@pytest.mark.slow
@pytest.mark.parametrize("verb", ["demo", "learn --save", "learn --json"])
def test_a_full_disk_is_one_line_and_leaves_nothing_half_written(tmp_path, demo, verb):
    mount = tmp_path / "disk"
    args = {"demo": ["demo", "alphabet-ordering", "--out", mount / "demo"],
            "learn --save": ["learn", demo, "--save", mount / "learned", "--json", tmp_path / "summary.json"],
            "learn --json": ["learn", demo, "--json", mount / "summary.json"]}[verb]
    r = on_small_disk(mount, args, {"mine.txt": Path(__file__)}, size="300k")
    assert r["rc"] == 1, r["stderr"][-1500:]
    lines = r["stderr"].strip().splitlines()
    assert "Traceback" not in r["stderr"] and lines[-1].startswith("vsl: error: ")
    assert sum(line.startswith("vsl: error: ") for line in lines) == 1
    assert "no space left on the disk" in lines[-1], lines[-1]
    assert r["files"]["mine.txt"] == snapshot(Path(__file__))[os.fsdecode(Path(__file__))]
    half = [name for name in r["files"] if name.startswith(".") or "/." in name]
    assert not half, half  # no temporary file or folder left
    assert not any(name.startswith(("demo/", "learned/")) for name in r["files"])  # folders are whole or absent


@pytest.mark.slow
def test_a_temporary_folder_named_with_byte_0xff_is_not_a_crash(tmp_path):
    scratch = tmp_path / FF
    scratch.mkdir()
    r = vsl("demo", "roof-placement", "--out", tmp_path / "demo",
            env={**os.environ, "TMPDIR": os.fsdecode(scratch)})  # was: SIGSEGV, the meshes' names in native code
    accepted(r)
    assert (tmp_path / "demo" / "demo.json").is_file() and not list(scratch.iterdir())
