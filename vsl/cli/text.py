"""What the commands print for people: the summary of an episode, step by step, and its verdict."""

from __future__ import annotations

from typing import Mapping

from sim.experiments.records import EpisodeRecord


def _record(result: EpisodeRecord | Mapping) -> EpisodeRecord:
    return result if isinstance(result, EpisodeRecord) else EpisodeRecord.from_dict(result)


def run_summary(result: EpisodeRecord | Mapping, title: str, notes: tuple[str, ...] = ()) -> str:
    """The lines ``vsl run`` prints for an episode (:meth:`sim.experiments.episode.Episode.to_dict`):
    the plans, a line per step, ``notes``, and last the verdict (:func:`verdict_line`)."""
    e = _record(result)
    out: list[str] = []
    for p in e.plans:
        out.append(f"  plan ({p.planner}, {p.length} steps, {p.seconds:.2f} s): " + " ".join(p.actions))
    for st in e.steps:
        belief = "" if st.believed == st.succeeded else \
            ("  [the robot believed it done]" if st.believed else "  [the robot doubted it]")
        err = st.position_error_mm
        out.append(f"  step {st.index}: {'ok  ' if st.succeeded else 'FAIL'} {st.label}: "
                   f"moved {st.moved or '-'} onto {st.support or '-'}"
                   + (f", {err:.1f} mm off" if err is not None and st.succeeded else "")
                   + (f" ({st.why})" if st.why else "") + ("  [after replanning]" if st.replanned_after else "")
                   + belief)
    for t in e.tutor:
        out.append(f"  the tutor, after the robot's turn {t.after}: moved {t.object} onto {t.support}")
    extra = [f"{e.steps_succeeded}/{len(e.steps)} robot steps succeeded"]
    if e.replans is not None:
        extra.append(f"{e.replans} replans; planning {e.planning_s:.2f} s")
    if e.waits:
        extra.append(f"{e.waits} waits")
    if e.tutor_operations:
        extra.append(f"the robot saw the tutor do operation(s) {', '.join(map(str, e.tutor_operations))}")
    extra.append(f"learning {e.learning_s:.2f} s, reproduction {e.reproduction_s:.1f} s")
    if e.pddl:
        out.append(f"  PDDL: {' '.join(e.pddl)}")
    out.extend(_edited_goal(e))
    out.extend(notes)
    out.append(f"{title}: {'; '.join(extra)}")
    out.append(verdict_line(e))
    return "\n".join(out)


def _edited_goal(e: EpisodeRecord) -> list[str]:
    if e.edited_goal is None:
        return []
    told = [c for c in e.edited_goal if c.holds is not None]
    lines = [f"  the edited goal on ground truth: {sum(bool(c.holds) for c in told)} of {len(told)} facts that "
             f"map onto the task's bodies hold" + (f"; {len(e.edited_goal) - len(told)} judged by the robot's "
                                                   "belief alone" if len(told) < len(e.edited_goal) else "")]
    for c in e.edited_goal:
        mark = {True: "holds", False: "FAILS", None: "belief"}[c.holds]
        lines.append(f"    {mark:<6} ({' '.join(c.fact)})" + (f": {c.why}" if c.why else ""))
    return lines


def verdict_line(result: EpisodeRecord | Mapping) -> str:
    """``SUCCESS``, or ``FAILURE: <the first relation that does not hold>: <why>`` (and why the robot stopped)."""
    e = _record(result)
    stopped = ""
    if e.message:
        said = [st.index for st in e.steps if st.reason == e.message]
        stopped = f"; the robot stopped at step {said[-1]}" if said else f"; the robot stopped: {e.message}"
    if e.success:
        return "SUCCESS" + (" (judged on ground truth)" if e.edited_goal is None else
                            " (the edited goal, on ground truth where it maps onto the task's bodies)")
    if e.edited_goal is not None:
        failed_facts = [c for c in e.edited_goal if c.holds is False]
        if failed_facts:
            c = failed_facts[0]
            return f"FAILURE: ({' '.join(c.fact)}): {c.why}{stopped}"
        return f"FAILURE: the robot did not reach the edited goal{stopped or ' (it did not believe it done)'}"
    failed = [r for r in e.relations if not r.holds]
    if not failed:
        return f"FAILURE: {stopped[2:] or e.error or 'the end state is not the goal'}"
    r = failed[0]
    more = f" (and {len(failed) - 1} more)" if len(failed) > 1 else ""
    return f"FAILURE: {r.relation} {r.object} {r.reference}: {r.why}{more}{stopped}"


__all__ = ["run_summary", "verdict_line"]
