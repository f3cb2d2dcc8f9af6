"""What the commands print for people: the summary of an episode, step by step."""

from __future__ import annotations


def run_summary(result: dict, title: str, notes: tuple[str, ...] = ()) -> str:
    """The lines ``vsl run`` prints for an episode dict (:meth:`sim.experiments.episode.Episode.to_dict`):
    the plans, a line per step, ``notes``, and last the verdict (:func:`verdict_line`)."""
    out: list[str] = []
    rep = result["reproduction"]
    for p in rep.get("plans", []):
        out.append(f"  plan ({p['planner']}, {p['length']} steps, {p['seconds']:.2f} s): " + " ".join(p["actions"]))
    for st in result["operations"]:
        truth = st.get("truth") or {}
        err = truth.get("position_error_mm")
        belief = "" if st["believed"] == st["succeeded"] else \
            ("  [the robot believed it done]" if st["believed"] else "  [the robot doubted it]")
        why = st.get("truth_reason") or st["reason"]
        out.append(f"  step {st['step']}: {'ok  ' if st['succeeded'] else 'FAIL'} {st['label']}: "
                   f"moved {truth.get('moved', '-')} onto {truth.get('support', '-')}"
                   + (f", {err:.1f} mm off" if err is not None and st["succeeded"] else "")
                   + (f" ({why})" if why else "") + ("  [after replanning]" if st["replanned_after"] else "") + belief)
    for t in result.get("tutor", []):
        out.append(f"  the tutor, after the robot's turn {t['after']}: moved {t['object']} onto {t['support']}")
    ops = result["operations"]
    extra = [f"{sum(o['succeeded'] for o in ops)}/{len(ops)} robot steps succeeded"]
    if "replans" in rep:
        extra.append(f"{rep['replans']} replans; planning {rep['planning_s']:.2f} s")
    if rep.get("waits"):
        extra.append(f"{rep['waits']} waits")
    if rep.get("tutor_operations"):
        extra.append(f"the robot saw the tutor do operation(s) {', '.join(map(str, rep['tutor_operations']))}")
    t = result["timings"]
    extra.append(f"learning {t['learning_s']:.2f} s, reproduction {t['reproduction_s']:.1f} s")
    if rep.get("pddl"):
        out.append(f"  PDDL: {' '.join(rep['pddl'])}")
    out.extend(_edited_goal(result))
    out.extend(notes)
    out.append(f"{title}: {'; '.join(extra)}")
    out.append(verdict_line(result))
    return "\n".join(out)


def _edited_goal(result: dict) -> list[str]:
    checks = result.get("edited_goal")
    if checks is None:
        return []
    told = [c for c in checks if c["holds"] is not None]
    lines = [f"  the edited goal on ground truth: {sum(bool(c['holds']) for c in told)} of {len(told)} facts that "
             f"map onto the task's bodies hold" + (f"; {len(checks) - len(told)} judged by the robot's belief "
                                                   "alone" if len(told) < len(checks) else "")]
    for c in checks:
        mark = {True: "holds", False: "FAILS", None: "belief"}[c["holds"]]
        lines.append(f"    {mark:<6} ({' '.join(c['fact'])})" + (f": {c['why']}" if c["why"] else ""))
    return lines


def verdict_line(result: dict) -> str:
    """``SUCCESS``, or ``FAILURE: <the first relation that does not hold>: <why>`` (and why the robot stopped)."""
    rep = result["reproduction"]
    stopped, message = "", rep.get("message") or ""
    if message:
        said = [st["step"] for st in result["operations"] if st["reason"] == message]
        stopped = f"; the robot stopped at step {said[-1]}" if said else f"; the robot stopped: {message}"
    if result["success"]:
        return "SUCCESS" + (" (judged on ground truth)" if result.get("edited_goal") is None else
                            " (the edited goal, on ground truth where it maps onto the task's bodies)")
    if result.get("edited_goal") is not None:
        failed = [c for c in result["edited_goal"] if c["holds"] is False]
        if failed:
            c = failed[0]
            return f"FAILURE: ({' '.join(c['fact'])}): {c['why']}{stopped}"
        return f"FAILURE: the robot did not reach the edited goal{stopped or ' (it did not believe it done)'}"
    failed = [r for r in result["score"]["relations"] if not r["holds"]]
    if not failed:
        return f"FAILURE: {stopped[2:] or 'the end state is not the goal'}"
    r = failed[0]
    more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
    return f"FAILURE: {r['relation']} {r['object']} {r['reference']}: {r['why']}{more}{stopped}"


__all__ = ["run_summary", "verdict_line"]
