"""`vsl report DIR --doc FILE`: a results page made from a study folder alone, saying how the study
was run and on which versions, with every table."""

import json
import subprocess
import sys


def vsl(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "vsl", *map(str, args)], capture_output=True, text=True, cwd=cwd)


def test_a_results_page_is_made_from_the_study_folder(tmp_path):
    study = tmp_path / "study"
    r = vsl("compare", "alphabet-ordering", "--seeds", 1, "--modes", "direct", "--workers", 1, "--out", study,
            "--no-pictures")
    assert r.returncode == 0, r.stderr
    manifest = json.loads((study / "study.json").read_text())
    assert manifest["versions"]["vsl"] and "opencv-python-headless" in manifest["versions"]["dependencies"]
    episode = json.loads((study / "episodes.jsonl").read_text().splitlines()[0])
    assert episode["versions"] == manifest["versions"]
    page = tmp_path / "results.md"
    r = vsl("report", study, "--doc", page)
    assert r.returncode == 0, r.stderr
    text = page.read_text()
    assert text.startswith("# Results\n")
    assert "vsl compare alphabet-ordering --seeds 1 --variants standard --modes direct" in text
    assert f"Made by vsl {manifest['versions']['vsl']}" in text
    assert "| alphabet-ordering | direct | standard |" in text and "## Capabilities" in text
    assert f"from the study folder's 1 episodes ({int(episode['success'])} succeeded)" in text
