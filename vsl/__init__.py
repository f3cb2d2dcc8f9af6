"""vsl: Visuospatial Skill Learning.

Perception and learning work on camera images and a calibration only; nothing in
this package reads simulator state (see ``DESIGN.md``).
"""

from vsl.errors import VslError

__all__ = ["VslError", "__version__"]
__version__ = "0.1.0"
