"""The symbolic bridge: observations to PDDL, planning, grounding and replanning."""
