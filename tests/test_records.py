"""Typed episode records: what a study keeps, read back with named fields; older records read
with defaults; a broken episode is a failed one; the JSON is kept as written."""

from sim.experiments.records import EpisodeRecord, records
from sim.experiments.study import Job, broken
from sim.experiments.summary import summarise

EPISODE = {
    "task": "tower-of-hanoi", "mode": "symbolic", "seed": 3, "variant": "standard", "success": False,
    "exercised": ["relative-positioning"], "tutor": [{"after": 1, "object": "small", "support": "base3"}],
    "operations": [
        {"step": 1, "label": "(put-on a b c)", "operation": 1, "executed": True, "believed": True, "reason": "",
         "succeeded": True, "truth": {"moved": "small", "support": "base3", "position_error_mm": 1.5},
         "command": {"pick": {"x": 0.1, "y": 0.0, "z": 0.02, "theta_deg": 0.0},
                     "place": {"x": -0.1, "y": 0.0, "z": 0.02, "theta_deg": 90.0}, "opening": None}},
        {"step": 2, "label": "(put-on d e f)", "operation": 2, "executed": True, "believed": True,
         "reason": "", "succeeded": False, "truth_reason": "it fell off"}],
    "score": {"success": False, "relations": [{"relation": "on", "object": "small", "reference": "medium",
                                               "holds": False, "why": "12.0 mm off"}]},
    "reproduction": {"believed_done": True, "message": "", "replans": 1, "planning_s": 0.5, "waits": 0,
                     "plans": [{"planner": "fast-downward", "status": "SOLVED", "length": 2, "seconds": 0.4,
                                "actions": ["(put-on a b c)", "(put-on d e f)"]}]},
    "timings": {"wall_s": 9.0, "learning_s": 1.0, "reproduction_s": 7.0},
    "settings": {"planning": {"planner": "fast-downward"}}, "key": "k1",
}


def test_an_episode_reads_back_with_named_fields():
    e = EpisodeRecord.from_dict(EPISODE)
    assert (e.task, e.mode, e.seed, e.variant, e.planner, e.success) == ("tower-of-hanoi", "symbolic", 3, "standard",
                                                                           "fast-downward", False)
    assert [s.succeeded for s in e.steps] == [True, False] and e.steps_succeeded == 1
    assert e.steps[0].moved == "small" and e.steps[0].position_error_mm == 1.5 and e.steps[1].why == "it fell off"
    assert e.steps[0].command["place"]["theta_deg"] == 90.0
    assert e.relations[0].why == "12.0 mm off" and e.tutor[0].support == "base3"
    assert e.replans == 1 and e.plans[0].actions == ("(put-on a b c)", "(put-on d e f)") and e.wall_s == 9.0
    assert e.to_dict() == EPISODE  # the JSON as written


def test_an_older_record_reads_with_defaults_and_a_broken_one_is_a_failure():
    old = EpisodeRecord.from_dict({"task": "domino", "mode": "direct", "seed": 0, "variant": "standard",
                                   "success": True})
    assert old.steps == () and old.planner == "" and old.replans is None and old.exercised is None
    job = Job("domino", "domino", "", mode="direct", seed=4, variant="colour-only")
    bad = EpisodeRecord.from_dict(broken(job, RuntimeError("worker died")))
    assert not bad.success and bad.error == "RuntimeError: worker died" and bad.seed == 4


def test_the_summary_is_the_same_from_records_and_from_their_json():
    second = {**EPISODE, "seed": 4, "success": True, "key": "k2"}
    assert summarise([EPISODE, second]) == summarise(records([EPISODE, second]))
    row = summarise([EPISODE, second])[0]
    assert (row["successes"], row["episodes"], row["operations_failed"], row["believed_but_failed"]) == (1, 2, 2, 2)
