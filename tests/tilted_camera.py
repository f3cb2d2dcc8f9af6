"""The synthetic camera of the tests that draw their own images: 0.9 m from the table origin,
tilted 15 degrees from vertical towards -y (image-up = +y), as the simulator's camera."""

import math

import numpy as np

TILT = math.radians(15.0)
DISTANCE = 0.9
#: the camera's centre in table coordinates
CENTRE = np.array([0.0, -DISTANCE * math.sin(TILT), DISTANCE * math.cos(TILT)])
#: table -> camera rotation: looking straight down, then pitched to face the origin
DOWN = np.array([[1.0, 0.0, 0.0], [0.0, -1.0, 0.0], [0.0, 0.0, -1.0]])
_PITCH = np.array([[1.0, 0.0, 0.0],
                   [0.0, math.cos(TILT), math.sin(TILT)],
                   [0.0, -math.sin(TILT), math.cos(TILT)]])
ROTATION = _PITCH @ DOWN
TRANSLATION = -ROTATION @ CENTRE
