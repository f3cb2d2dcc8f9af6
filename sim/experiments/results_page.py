"""A study's results as one documentation page (``vsl report DIR --doc FILE``): what was run, on
which code and libraries, then the results and capability tables of :mod:`sim.experiments.report`.

The page is made from the study folder alone, so a results page in the docs is regenerated, not
written by hand: the command that ran the study, the vsl version and commit and the dependency
versions that made it (from ``study.json``), and every table.
"""

from __future__ import annotations

import shlex
from collections import Counter

from sim.experiments.report import _in_order, capabilities_markdown, capability_matrix, results_markdown


def study_command(study: dict) -> str:
    """The ``vsl compare`` command that runs this study again."""
    args = ["vsl", "compare", *(study.get("task_sources") or {}).values()]
    args += ["--seeds", str(study.get("seeds", 1)), "--variants", ",".join(study.get("variants") or ["standard"]),
             "--modes", ",".join(study.get("modes") or ["symbolic", "direct"])]
    if study.get("planners"):
        args += ["--planner", ",".join(study["planners"])]
    return shlex.join(args)


def _versions_lines(study: dict) -> list[str]:
    v = study.get("versions")
    if not v:
        return ["The study folder does not say which version of vsl made it (written before versions were kept)."]
    deps = ", ".join(f"{k} {val}" for k, val in (v.get("dependencies") or {}).items() if val)
    lines = [f"Made by vsl {v.get('vsl')}" + (f" at commit `{v['commit'][:12]}`" if v.get("commit") else "")
             + f", Python {v.get('python')} on {v.get('platform')}; {deps}."]
    if study.get("earlier_versions"):
        lines.append(f"The study was resumed: {len(study['earlier_versions'])} earlier run(s) of it were on other code "
                     "or libraries (`study.json` lists them).")
    return lines


def results_page(study: dict, folder: str) -> str:
    """The page: how it was made, then the results and capability tables."""
    episodes = study["episodes"]
    tasks = list(study.get("tasks") or _in_order(e["task"] for e in episodes))
    counts = Counter(e["task"] for e in episodes)
    matrix = capability_matrix(episodes, study.get("tasks"), tasks)
    wins = sum(bool(e.get("success")) for e in episodes)
    head = ["# Results", "",
            f"Written by `vsl report {folder} --doc` from the study folder's {len(episodes)} episodes "
            f"({wins} succeeded), not by hand. To run the study again:", "", "```bash", study_command(study), "```", "",
            *_versions_lines(study), ""]
    body = results_markdown(study).split("\n", 1)[1]  # its own title is the page's
    caps = capabilities_markdown(matrix, dict(counts)).replace("# Capabilities", "## Capabilities", 1)
    return "\n".join(head) + body.rstrip() + "\n\n" + caps


__all__ = ["results_page", "study_command"]
