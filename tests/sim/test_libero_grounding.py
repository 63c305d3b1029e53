"""Grounding LIBERO's relational phrases from object centres (no LIBERO needed).

The centres are libero_spatial's official init state 0 of each task (xy as LIBERO sets them,
z of the settled objects), with the goal's bowl called "black bowl A".
"""

from __future__ import annotations

import numpy as np
import pytest

from sim.libero.grounding import GroundingError, referring_phrase, resolve

CABINET, STOVE = (0.036, -0.263, 0.905), (-0.404, -0.141, 0.905)
SCENES = {
    "pick up the black bowl between the plate and the ramekin and place it on the plate":
        {"black bowl A": (-0.063, 0.202, 0.898), "black bowl B": (-0.189, 0.32, 0.898),
         "cookie box": (0.058, 0.026, 0.909), "ramekin": (-0.197, 0.189, 0.899), "plate": (0.053, 0.205, 0.903)},
    "pick up the black bowl next to the ramekin and place it on the plate":
        {"black bowl A": (-0.195, 0.315, 0.898), "black bowl B": (0.138, -0.085, 0.898),
         "cookie box": (0.064, 0.031, 0.909), "ramekin": (-0.186, 0.194, 0.899), "plate": (0.07, 0.188, 0.903)},
    "pick up the black bowl from table center and place it on the plate":
        {"black bowl A": (-0.075, 0.015, 0.898), "black bowl B": (-0.002, 0.307, 0.898),
         "cookie box": (0.077, 0.038, 0.909), "ramekin": (-0.201, 0.187, 0.899), "plate": (0.072, 0.2, 0.903)},
    "pick up the black bowl on the cookie box and place it on the plate":
        {"black bowl A": (0.068, 0.024, 0.96), "black bowl B": (0.022, -0.284, 1.126),
         "cookie box": (0.068, 0.024, 0.909), "ramekin": (-0.214, 0.211, 0.899), "plate": (0.07, 0.19, 0.903)},
    "pick up the black bowl in the top drawer of the wooden cabinet and place it on the plate":
        {"black bowl A": (0.085, -0.13, 1.063), "black bowl B": (0.018, -0.278, 1.126),
         "cookie box": (0.073, 0.041, 0.909), "ramekin": (-0.202, 0.192, 0.899), "plate": (0.055, 0.21, 0.903)},
    "pick up the black bowl on the ramekin and place it on the plate":
        {"black bowl A": (-0.197, 0.202, 0.96), "black bowl B": (0.057, 0.043, 0.96),
         "cookie box": (0.057, 0.043, 0.909), "ramekin": (-0.197, 0.202, 0.899), "plate": (0.073, 0.185, 0.903)},
    "pick up the black bowl next to the cookie box and place it on the plate":
        {"black bowl A": (0.137, -0.07, 0.898), "black bowl B": (-0.263, -0.135, 0.94),
         "cookie box": (0.073, 0.033, 0.909), "ramekin": (-0.213, 0.189, 0.899), "plate": (0.069, 0.194, 0.903)},
    "pick up the black bowl on the stove and place it on the plate":
        {"black bowl A": (-0.262, -0.131, 0.94), "black bowl B": (0.039, -0.282, 1.126),
         "cookie box": (0.057, 0.023, 0.909), "ramekin": (-0.193, 0.209, 0.899), "plate": (0.06, 0.205, 0.903)},
    "pick up the black bowl next to the plate and place it on the plate":
        {"black bowl A": (0.007, 0.298, 0.898), "black bowl B": (-0.179, 0.31, 0.898),
         "cookie box": (0.07, 0.045, 0.909), "ramekin": (-0.195, 0.21, 0.899), "plate": (0.055, 0.189, 0.903)},
    "pick up the black bowl on the wooden cabinet and place it on the plate":
        {"black bowl A": (0.039, -0.265, 1.126), "black bowl B": (-0.252, -0.141, 0.94),
         "cookie box": (0.067, 0.028, 0.909), "ramekin": (-0.202, 0.205, 0.899), "plate": (0.048, 0.215, 0.903)},
}


@pytest.mark.parametrize("instruction", sorted(SCENES))
def test_every_libero_spatial_relation_picks_the_goal_bowl(instruction):
    centres = {k: np.array(v) for k, v in SCENES[instruction].items()}
    centres["wooden cabinet"], centres["stove"] = np.array(CABINET), np.array(STOVE)
    assert resolve(instruction, centres) == "black bowl A"
    # names carry nothing: swapping the labels swaps the answer
    swapped = {("black bowl B" if k == "black bowl A" else "black bowl A" if k == "black bowl B" else k): v
               for k, v in centres.items()}
    assert resolve(instruction, swapped) == "black bowl B"


def test_phrase_and_errors():
    assert referring_phrase("Pick up the black bowl next to the plate and place it on the plate.") == \
        "next to the plate"
    centres = {"black bowl 1": np.zeros(3), "black bowl 2": np.ones(3), "plate": np.zeros(3)}
    with pytest.raises(GroundingError, match="cannot read the relation"):
        resolve("pick up the black bowl behind the plate and place it on the plate", centres)
    with pytest.raises(GroundingError, match="no object matches"):
        resolve("pick up the black bowl next to the teapot and place it on the plate", centres)
    with pytest.raises(GroundingError, match="does not mention"):
        resolve("pick up the red cube", centres)
