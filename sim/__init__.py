"""The simulated tabletop: PyBullet physics, camera, arm, procedural looks, tasks, tutor and scoring.

The only package that imports ``pybullet``. It implements :class:`vsl.world.World`.
"""
