"""The paper's closed forms and its planar stance quantities.

"Stability Control of Human Inspired Jumping Robot": the three controllers' closed forms
(Eq. 11, 14 and 17), Eq. 18's torques and the ZMP of the planar stance. They are the
answers the generic stack (``wbc.QPController`` with ``ComTask``, ``ZmpTask`` and
``CouplingTask.eq9`` / ``eq15``) is checked against.
"""

from .closed_form import (
    CONDITION_THRESHOLD,
    ClosedFormResult,
    com_control,
    com_zmp_control,
    zmp_control,
)
from .dynamics import (
    GroundReaction,
    ground_reaction,
    stance_torques,
    zmp_from_centroidal,
    zmp_from_segments,
    zmp_from_toe_torque,
)

__all__ = [
    "CONDITION_THRESHOLD",
    "ClosedFormResult",
    "GroundReaction",
    "com_control",
    "com_zmp_control",
    "ground_reaction",
    "stance_torques",
    "zmp_control",
    "zmp_from_centroidal",
    "zmp_from_segments",
    "zmp_from_toe_torque",
]
