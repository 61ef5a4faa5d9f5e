"""The paper's robot: its URDF, its two models (stance and flight) and the maps between them.

``load_models()`` builds the four-segment jumper from ``urdf/jumper.urdf`` (or a scaled body,
``BodyScales``) as a stance model hinged at the toe and a flight model on a planar base;
``stance_to_flight`` and ``flight_to_stance`` carry a state from one to the other.
"""

from .robot import (
    BodyScales,
    JumperModels,
    default_urdf_path,
    flight_to_stance,
    load_models,
    stance_to_flight,
)

__all__ = [
    "BodyScales",
    "JumperModels",
    "default_urdf_path",
    "flight_to_stance",
    "load_models",
    "stance_to_flight",
]
