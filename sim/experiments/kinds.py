"""What kind of failure an episode's was, and a study's successes per family of tasks.

:func:`failure_kind` names a failed episode's failure from its record alone (what the robot
said, what the arm reported, what ground truth found), in words a reader can count:

- ``broke``: the episode raised an error none of the kinds below names (its error is kept);
- ``not found``: the robot could not find a thing it needed (``no match in the world``,
  ``... which the robot cannot see``);
- ``unsolvable``: the planner found the goal unreachable from what the robot perceived;
- ``grasp missed``: the fingers closed on nothing or slipped;
- ``out of reach``: the arm could not reach a pose it was sent to;
- ``believed done, off``: a step the robot believed done that ground truth found off
  (``... off in position``, ``... turned`` or ``... at the wrong height`` says how);
- ``ended off in position``, ``ended turned``, ``ended at the wrong height``, ``ended not
  made``: no step was believed done wrongly, but the end is not the goal (how its first
  failing relation is off);
- ``gave up``: the robot stopped without a reason above.

A *family* is a task's name without the trailing numbers that generated tasks carry
(``towers-1-012`` is of family ``towers``; a built-in task is its own family).
"""

from __future__ import annotations

import re
from collections import Counter

from sim.experiments.summary import wilson

_SAID = (("no match in the world", "not found"), ("cannot see", "not found"), ("not in view", "not found"),
         ("unsolvable", "unsolvable"), ("never reachable", "unsolvable"), ("fingers closed", "grasp missed"),
         ("no grasp", "grasp missed"), ("slipped", "grasp missed"), ("IK did not reach", "out of reach"),
         ("out of reach", "out of reach"))


def family_of(task: str) -> str:
    """A task's family: its name without trailing ``-NUMBER`` parts."""
    return re.sub(r"(-\d+)+$", "", task) or task


def _how(why: str) -> str:
    if "mm off" in why:
        return "off in position"
    if "turned" in why:
        return "turned"
    if "in height" in why or "tilted" in why:
        return "at the wrong height"
    return "not made"


def failure_kind(episode: dict) -> str:
    """The kind of an episode's failure (see the module docstring); "" for a success."""
    if episode.get("success"):
        return ""
    steps = episode.get("operations") or []
    said = [o.get("reason") or "" for o in steps] + [(episode.get("reproduction") or {}).get("message") or "",
                                                     episode.get("error") or ""]
    for text in said:
        for words, kind in _SAID:
            if words in text:
                return kind
    if episode.get("error"):
        return "broke"
    for o in steps:
        if o.get("believed") and not o.get("succeeded", False):
            truth = o.get("truth") or {}
            why = "mm off" if (truth.get("position_error_mm") or 0) > 15 else \
                "turned" if (truth.get("yaw_error_deg") or 0) > 8 else "in height"
            return f"believed done, {_how(why)}"
    failing = [r.get("why", "") for r in (episode.get("score") or {}).get("relations", []) if not r.get("holds")]
    if failing:
        return f"ended {_how(failing[0])}"
    return "gave up"


def family_rows(episodes: list[dict]) -> list[dict]:
    """One row per family, mode and variant: episodes, successes, rate with its interval, and
    the failures counted by kind."""
    groups: dict[tuple[str, str, str], list[dict]] = {}
    for e in episodes:
        groups.setdefault((family_of(e["task"]), e["mode"], e["variant"]), []).append(e)
    rows = []
    for (family, mode, variant), es in groups.items():
        wins = sum(bool(e["success"]) for e in es)
        kinds = Counter(failure_kind(e) for e in es if not e["success"])
        rows.append({"family": family, "mode": mode, "variant": variant, "episodes": len(es), "successes": wins,
                     "success_rate": wins / len(es), "ci95": list(wilson(wins, len(es))),
                     "failures": dict(kinds.most_common()),
                     "failed": sorted(f"{e['task']} seed {e['seed']}" for e in es if not e["success"])})
    return rows


def family_table(episodes: list[dict]) -> str:
    """The family rows in Markdown, with totals per mode and variant; empty when every family is one task."""
    if len({family_of(e["task"]) for e in episodes}) == len({e["task"] for e in episodes}):
        return ""
    rows = family_rows(episodes)
    totals: dict[tuple[str, str], list[dict]] = {}
    for e in episodes:
        totals.setdefault((e["mode"], e["variant"]), []).append(e)
    lines = ["| family | mode | variant | success | 95 % interval | failures by kind |", "|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["variant"], r["mode"], r["family"])):
        kinds = ", ".join(f"{k} {n}" for k, n in r["failures"].items()) or "−"
        lines.append(f"| {r['family']} | {r['mode']} | {r['variant']} | {r['successes']}/{r['episodes']} "
                     f"({100 * r['success_rate']:.1f} %) | {100 * r['ci95'][0]:.0f}-{100 * r['ci95'][1]:.0f} % | "
                     f"{kinds} |")
    for (mode, variant), es in sorted(totals.items(), key=lambda kv: (kv[0][1], kv[0][0])):
        wins = sum(bool(e["success"]) for e in es)
        kinds = Counter(failure_kind(e) for e in es if not e["success"])
        lo, hi = wilson(wins, len(es))
        lines.append(f"| **all** | {mode} | {variant} | {wins}/{len(es)} ({100 * wins / len(es):.1f} %) | "
                     f"{100 * lo:.0f}-{100 * hi:.0f} % | {', '.join(f'{k} {n}' for k, n in kinds.most_common()) or '−'} |")
    return "\n".join(lines)


__all__ = ["failure_kind", "family_of", "family_rows", "family_table"]
