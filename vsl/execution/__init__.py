"""The execution layer: the World protocol, the one executive loop, direct replay, grounding
of an action to poses, and trajectory generation (eqs. 4.6-4.8). Imports learning, perception
and camera.
"""
