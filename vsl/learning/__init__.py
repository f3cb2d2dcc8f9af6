"""The learning layer: a demonstration in, what was learned out.

The demonstration record and its folder (:mod:`.demonstration`), learning each operation
(:mod:`.task`), heights without depth (:mod:`.without_depth`), landmarks (:mod:`.landmarks`),
and the saved form of what was learned (:mod:`.saved`). Imports perception and camera.
"""
