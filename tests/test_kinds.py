"""Failures named by kind, and tasks counted per family (sim/experiments/kinds.py)."""

from sim.experiments.kinds import failure_kind, family_of, family_table


def _episode(task="towers-1-012", success=False, mode="direct", **kw):
    return {"task": task, "mode": mode, "variant": "standard", "seed": 0, "success": success,
            "operations": kw.pop("operations", []), "reproduction": kw.pop("reproduction", {}), **kw}


def test_families_are_names_without_their_numbers():
    assert family_of("towers-1-012") == "towers"
    assert family_of("tower-of-hanoi") == "tower-of-hanoi"
    assert family_of("mixed-20-3") == "mixed"


def test_failures_are_named_by_what_the_record_says():
    assert failure_kind(_episode(success=True)) == ""
    assert failure_kind(_episode(error="VslError: the goal names a, which the robot cannot see")) == "not found"
    assert failure_kind(_episode(error="RuntimeError: boom")) == "broke"
    assert failure_kind(_episode(reproduction={"message": "replanning failed: unsolvable: goal facts never "
                                                          "reachable: (on a b)"})) == "unsolvable"
    assert failure_kind(_episode(operations=[{"reason": "no grasp: fingers closed without contact"}])) == "grasp missed"
    step = {"believed": True, "succeeded": False, "truth": {"position_error_mm": 2.0, "yaw_error_deg": 29.0}}
    assert failure_kind(_episode(operations=[step])) == "believed done, turned"
    ended = {"relations": [{"holds": True, "why": ""}, {"holds": False, "why": "32.6 mm off"}]}
    assert failure_kind(_episode(operations=[{"believed": False, "succeeded": True}], score=ended)) \
        == "ended off in position"


def test_the_family_table_counts_per_family_mode_and_variant():
    es = [_episode("towers-1-000", True), _episode("towers-1-008", False, error="x"),
          _episode("twins-1-003", True), _episode("twins-1-011", True)]
    table = family_table(es)
    assert "| towers | direct | standard | 1/2 (50.0 %)" in table and "broke 1" in table
    assert "| twins | direct | standard | 2/2 (100.0 %)" in table
    assert "| **all** | direct | standard | 3/4 (75.0 %)" in table
    assert family_table([_episode("tower-of-hanoi", True), _episode("domino", True)]) == ""
