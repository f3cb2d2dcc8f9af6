"""What the commands print for people: the summary of an episode, step by step."""

from __future__ import annotations


def run_summary(result: dict, title: str) -> str:
    """The lines ``vsl run`` prints for an episode dict (:meth:`sim.experiments.episode.Episode.to_dict`)."""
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
    out.append(f"{title}: {'SUCCESS' if result['success'] else 'FAILURE'} "
               f"({'; '.join(extra)})" + (f"; {rep['message']}" if rep["message"] else ""))
    if rep.get("pddl"):
        out.append(f"  PDDL: {' '.join(rep['pddl'])}")
    return "\n".join(out)


__all__ = ["run_summary"]
