"""Humanoid models standing on the ground: the model, a standing posture, the soles.

talos (``talos_reduced.urdf``, its SRDF's ``half_sitting``) and g1 (``g1_29dof_rev_1_0.urdf``)
from example-robot-data. Each standing posture puts both soles flat on ``z = 0``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from wbc.exceptions import InvalidInput
from wbc.robots import example_robots_dir, load_example_robot


@dataclass(frozen=True)
class Sole:
    """A rectangular sole: its frame (centre, z the normal) and its sides [m]."""

    frame: str
    length: float
    width: float


@dataclass
class Humanoid:
    """A humanoid standing on both feet.

    Attributes:
        name: "talos" or "g1".
        model: the Pinocchio model (free-flyer base, the soles' frames).
        q0: the standing configuration: both soles flat on z = 0.
        soles: (left, right).
        base_frame: the frame whose orientation the balance holds.
        source: where the posture and the sole sizes come from.
    """

    name: str
    model: pin.Model
    q0: np.ndarray
    soles: tuple[Sole, Sole]
    base_frame: str
    source: str

    @property
    def weight(self) -> float:
        """The weight, m g [N]."""
        mass = sum(inertia.mass for inertia in self.model.inertias)
        return float(mass * np.linalg.norm(self.model.gravity.linear))

    def actuated_joints(self) -> list[str]:
        """Every joint but the free-flyer, in model order."""
        return [self.model.names[j] for j in range(2, self.model.njoints)]


def _talos() -> Humanoid:
    model = load_example_robot("talos")
    srdf = example_robots_dir() / "talos_data/srdf/talos.srdf"
    pin.loadReferenceConfigurations(model, str(srdf), False)
    q0 = model.referenceConfigurations["half_sitting"].copy()
    for side in ("left", "right"):  # half_sitting closes the grippers at their upper stop
        q0[model.joints[model.getJointId(f"gripper_{side}_joint")].idx_q] = -0.5
    soles = (Sole("left_sole_link", 0.20, 0.10), Sole("right_sole_link", 0.20, 0.10))
    source = (
        "talos_reduced.urdf, its SRDF's half_sitting (grippers half open: -0.5 rad); soles "
        "0.20 x 0.10 m at the URDF's *_sole_link (Crocoddyl's biped examples' wrench cone, "
        "half-sides 0.1 and 0.05)"
    )
    return _on_ground(Humanoid("talos", model, q0, soles, "base_link", source))


WAIST_PITCH = -0.2
"""g1's standing waist pitch [rad]: its torso (14.9 kg with the arms and head) has its COM 2 mm
ahead of the waist's pitch axis, 33 mm at 0. The standing COM is then 2 mm ahead of the soles'
centres instead of 16 mm."""


def _g1() -> Humanoid:
    model = load_example_robot("g1")
    soles = []
    for side in ("left", "right"):
        joint = model.getJointId(f"{side}_ankle_roll_joint")
        parent = model.getFrameId(f"{side}_ankle_roll_link")
        # the four contact spheres of the URDF (x -0.05 .. 0.12, y +-0.025 .. 0.03, bottom
        # z -0.035): the sole's centre and the rectangle inside them
        placement = pin.SE3(np.eye(3), np.array([0.035, 0.0, -0.035]))
        model.addFrame(pin.Frame(f"{side}_sole", joint, parent, placement, pin.FrameType.OP_FRAME))
        soles.append(Sole(f"{side}_sole", 0.17, 0.05))
    q0 = pin.neutral(model)
    for side in ("left", "right"):  # legged_gym's g1 standing posture (knees bent)
        for joint, angle in (("hip_pitch", -0.1), ("knee", 0.3), ("ankle_pitch", -0.2)):
            q0[model.joints[model.getJointId(f"{side}_{joint}_joint")].idx_q] = angle
    # the torso leant back so that its COM is above the waist's pitch axis (2 mm ahead; 33 mm
    # at 0): the waist's 35 N m need not hold it up under the push-off's 3 g
    q0[model.joints[model.getJointId("waist_pitch_joint")].idx_q] = WAIST_PITCH
    source = (
        "g1_29dof_rev_1_0.urdf; posture: hip pitch -0.1, knee 0.3, ankle pitch -0.2 rad "
        "(legged_gym's g1 defaults), waist pitch -0.2 rad (the torso's COM above the waist's "
        "axis), the rest 0; soles 0.17 x 0.05 m inside the URDF's four foot contact spheres"
    )
    left, right = soles
    return _on_ground(Humanoid("g1", model, q0, (left, right), "pelvis", source))


def _on_ground(h: Humanoid) -> Humanoid:
    """Lower or raise the base so that the soles are on z = 0; check they are flat.

    talos' half_sitting tilts each sole by 0.0017 rad about x: within the 0.01 rad allowed.
    """
    data = h.model.createData()
    pin.framesForwardKinematics(h.model, data, h.q0)
    heights = []
    for sole in h.soles:
        M = data.oMf[h.model.getFrameId(sole.frame)]
        if math.acos(min(1.0, M.rotation[2, 2])) > 0.01:
            raise InvalidInput(f"{h.name} sole {sole.frame!r}", M.rotation.tolist(), "flat")
        heights.append(M.translation[2])
    h.q0[2] -= float(np.mean(heights))
    return h


HUMANOIDS = {"talos": _talos, "g1": _g1}
"""Name -> the loader of that humanoid."""


def load_humanoid(name: str) -> Humanoid:
    """The humanoid ``name`` ("talos" or "g1") standing on the ground.

    Raises:
        InvalidInput: another name (the valid ones are listed).
    """
    if not isinstance(name, str) or name not in HUMANOIDS:
        raise InvalidInput("humanoid", name, f"one of {', '.join(sorted(HUMANOIDS))}")
    return HUMANOIDS[name]()
