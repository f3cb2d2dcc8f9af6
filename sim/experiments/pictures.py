"""The pictures of one episode: what the robot saw after each step, the matches it grounded
its steps on (or why nothing matched), and the demonstration and reproduction before and after."""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Sequence

import numpy as np

from sim.experiments.records import EpisodeRecord, records
from vsl.errors import VslError
from vsl.execution.grounding import GroundedAction

if TYPE_CHECKING:
    from sim.experiments.episode import Episode
    from sim.taskspec import TaskSpec


def episode_pictures(episode: "Episode") -> dict[str, np.ndarray]:
    """The pictures of ``vsl run --pictures``, by file name: a strip of what the robot saw after
    each step (``steps.png``); per step grounded by matching learned observations, the pick and
    place matches in what the robot saw (``stepNN_pick.png``, ``stepNN_place.png``); per step
    whose observation was not found, why (``stepNN_not_found.png``); and the before/after strip
    (``before_after.png``)."""
    from vsl.pictures.drawing import strip
    from vsl.pictures.overlay import match_overlay, not_found_overlay

    out: dict[str, np.ndarray] = {}
    learned, run = episode.learned, episode.run
    by_index = {op.index: op for op in learned.operations}
    seen = [st for st in run.steps if st.after is not None]
    if seen:
        out["steps.png"] = strip([st.after.rgb for st in seen], height=240,
                                 captions=[f"{st.index}: {st.label}" for st in seen])
    for step in run.steps:
        k = step.index
        g = step.grounding
        if isinstance(g, GroundedAction) and step.before is not None:
            op = by_index[g.operation]
            out[f"step{k:02d}_pick.png"] = match_overlay(op.pre_observation, step.before, g.pick_match,
                                                         f"step {k}: pick of operation {op.index}")
            out[f"step{k:02d}_place.png"] = match_overlay(op.post_observation, step.before, g.place_match,
                                                          f"step {k}: place of operation {op.index}")
        elif step.before is not None and step.missing is not None:
            out[f"step{k:02d}_not_found.png"] = not_found_overlay(step.missing, step.before, step.reason)
    if run.first_view is not None and run.final_view is not None:
        views = [learned.views[0].rgb, learned.views[-1].rgb, run.first_view.rgb, run.final_view.rgb]
        out["before_after.png"] = strip(views, height=360, captions=["demonstration: start", "demonstration: end",
                                                                     "reproduction: start", "reproduction: end"])
    return out


def match_picture(episode: "Episode", pictures: dict[str, np.ndarray] | None = None) -> np.ndarray | None:
    """One match overlay of an episode: its first pick match, or, where no step was grounded by
    matching (a planner's steps), the first learned operation's object found in the first view."""
    pictures = pictures if pictures is not None else episode_pictures(episode)
    for name in sorted(pictures):
        if name.endswith("_pick.png"):
            return pictures[name]
    view, learned = episode.run.first_view, episode.learned
    if view is None or learned is None or not learned.operations:
        return None
    from vsl.perception.matching import find_best_match
    from vsl.pictures.overlay import match_overlay

    op = learned.operations[0]
    try:
        m = find_best_match(view, op.pre_observation, what=f"{op.name}: the object to pick")
    except VslError:
        return None
    return match_overlay(op.pre_observation, view, m,
                         f"operation {op.index}'s object in what the robot saw first ({episode.config.mode} reproduction)")


def picture_episode(episodes: Sequence[EpisodeRecord | dict], task: str) -> EpisodeRecord | None:
    """The episode of ``task`` to draw: the first successful symbolic one, else the first one."""
    mine = [e for e in records(episodes) if e.task == task]
    return next((e for e in mine if e.mode == "symbolic" and e.success), mine[0] if mine else None)


def slug(name: str) -> str:
    """A name as a safe file-name part."""
    return re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("_") or "task"


@dataclass(frozen=True)
class PictureJob:
    """The re-run of one episode of a study for its pictures (the study's workers return no
    images): self-contained like an episode's job, with the task file's text."""

    task: str
    source: str  # a built-in task's name or a task file's path
    text: str | None  # the task file's text (None: read ``source``)
    episode: EpisodeRecord = field(repr=False)


def rerun_pictures(task: "TaskSpec", episode: EpisodeRecord) -> dict[str, np.ndarray]:
    """Re-run ``episode`` (its mode, seed, variant and settings) in this process and draw it."""
    from sim.experiments.episode import EpisodeConfig, run_episode
    from vsl.settings import Settings

    settings = Settings.from_dict(dict(episode.settings)) if episode.settings else Settings()
    again = run_episode(task, EpisodeConfig(mode=episode.mode, seed=episode.seed, variant=episode.variant,
                                            settings=settings))
    pictures = episode_pictures(again)
    out = {name: pictures[name] for name in ("before_after.png", "steps.png") if name in pictures}
    match = match_picture(again, pictures)
    if match is not None:
        out["match.png"] = match
    return out


def run_picture_job(job: PictureJob) -> dict[str, np.ndarray] | str:
    """The pictures of a :class:`PictureJob` by file name, or why they could not be made."""
    from sim.taskfile import load_task, parse_task

    try:
        spec = parse_task(job.text, job.source) if job.text is not None else load_task(job.source)
        return rerun_pictures(spec, job.episode)
    except Exception as err:
        return f"{type(err).__name__}: {err}"


__all__ = ["PictureJob", "episode_pictures", "match_picture", "picture_episode", "rerun_pictures",
           "run_picture_job", "slug"]
