"""The shared tolerances: when two things are "in the same place" or "at the same height".

They are named once here and used by name wherever perception, learning, the executive or
the symbolic bridge compares two poses; :class:`vsl.settings.Settings` carries them.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerances:
    same_place: float = 0.015  # two centres closer than this (m) are the same place
    same_height: float = 0.006  # two tops closer than this (m) are at the same height


DEFAULT = Tolerances()

__all__ = ["DEFAULT", "Tolerances"]
