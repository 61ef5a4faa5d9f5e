"""The parameters of a jump, grouped by what they set: push-off, flight, landing, integration.

Each group is a frozen dataclass that validates its fields; :class:`JumpParameters` holds the
five groups and the two run-wide values (``mu``, ``t_max``). The CLI, ``summary.json`` and
parameter sweeps name every parameter by its *flat* name (``dt``, ``jump_height``,
``landing_kp_x``, ...): :data:`FLAT` maps each flat name to its grouped field, the constructor
and :meth:`JumpParameters.replace` take flat names, :meth:`JumpParameters.flat` gives them back
(the ``parameters`` dict of ``summary.json``), and each flat name reads as an attribute.
Errors name the flat parameter, its value and its range.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

from ..exceptions import InvalidParameter
from ..profiles import VerticalProfile
from .groups import (
    GAIN_RANGE,
    SEGMENTS,
    FlightParameters,
    HumanFootParameters,
    IntegrationParameters,
    LandingParameters,
    LimitParameters,
    PlantParameters,
    PushOffParameters,
    SensorParameters,
    _finite,
    _in_range,
    _require,
)

__all__ = [
    "FLAT",
    "GAIN_RANGE",
    "HUMAN_KEYS",
    "MODEL_ERROR_KEYS",
    "SCENARIO_KEYS",
    "SEGMENTS",
    "FlightParameters",
    "HumanFootParameters",
    "IntegrationParameters",
    "JumpParameters",
    "LandingParameters",
    "LimitParameters",
    "PlantParameters",
    "PushOffParameters",
    "SensorParameters",
    "check_applies",
]


FLAT: dict[str, str] = {
    "crouch": "push_off.crouch",
    "c1": "push_off.c1",
    "c2": "push_off.c2",
    "C1": "push_off.C1",
    "jump_height": "push_off.jump_height",
    "pushoff_duration": "push_off.duration",
    "stroke": "push_off.stroke",
    "dt": "integration.dt",
    "mu": "mu",
    "t_max": "t_max",
    "kp_x": "push_off.kp_x",
    "kd_x": "push_off.kd_x",
    "flight_kp": "flight.kp",
    "flight_kd": "flight.kd",
    "landing_kp_x": "landing.kp_x",
    "landing_kd_x": "landing.kd_x",
    "landing_kl_x": "landing.kl_x",
    "landing_kp_z": "landing.kp_z",
    "landing_kd_z": "landing.kd_z",
    "landing_depth": "landing.depth",
    "landing_kp_posture": "landing.kp_posture",
    "landing_kd_posture": "landing.kd_posture",
    "landing_posture_weight": "landing.posture_weight",
    "impact_joints": "landing.impact_joints",
    "substeps": "integration.flight_substeps",
    "stance_substeps": "integration.stance_substeps",
    "limits": "qp_limits.enabled",
    "effort_scale": "qp_limits.effort_scale",
    "limit_range_rate": "qp_limits.range_rate",
    **{
        f"plant_{kind}_{segment}": f"plant.{kind}[{i}]"
        for kind in ("mass", "length", "inertia")
        for i, segment in enumerate(SEGMENTS)
    },
    "noise_q": "sensors.noise_q",
    "noise_v": "sensors.noise_v",
    "noise_seed": "sensors.noise_seed",
    "human_knee": "human.knee",
    "human_hip": "human.hip",
    "human_shift": "human.shift",
    "human_touchdown_pitch": "human.touchdown_pitch",
    "human_kp_x": "human.kp_x",
    "human_kd_x": "human.kd_x",
    "human_landing_knee": "human.landing_knee",
    "human_landing_hip": "human.landing_hip",
}
"""Every flat parameter name and its grouped field (``group.field``, or a top-level field), in
the order of ``summary.json``'s ``parameters`` before the grouping. A plant factor's field is
one element of a tuple (``plant.mass[3]``: the trunk's mass factor)."""

MODEL_ERROR_KEYS = tuple(name for name in FLAT if name.startswith(("plant_", "noise_")))
"""The flat names of the plant's factors and the sensor noise: in ``summary.json``'s
``parameters`` only when the run has a model error (:attr:`JumpParameters.model_error`), so
that the paper's runs' summaries stay as they were."""

HUMAN_KEYS = tuple(name for name in FLAT if name.startswith("human_"))
"""The flat names of :class:`HumanFootParameters`: in ``summary.json``'s ``parameters`` only for
a human-foot run."""

SCENARIO_KEYS = HUMAN_KEYS
"""The flat names a scenario owns (today the human foot's, :data:`HUMAN_KEYS`): in a summary's
``parameters`` only in that scenario's runs (:class:`sim.recorder.Scenario`)."""


@dataclass(frozen=True, init=False)
class JumpParameters:
    """One parameter set shared by the three experiments (SI units), in eight groups.

    ``JumpParameters(dt=5e-4, jump_height=0.3)`` takes flat names (:data:`FLAT`), the groups
    themselves, or both (flat names override the groups' fields); each flat name also reads as
    an attribute (``params.landing_kp_x is params.landing.kp_x``).

    Attributes:
        push_off: :class:`PushOffParameters`.
        flight: :class:`FlightParameters`.
        landing: :class:`LandingParameters`.
        integration: :class:`IntegrationParameters`.
        qp_limits: :class:`LimitParameters`.
        plant: :class:`PlantParameters` (the simulated body's error from the model).
        sensors: :class:`SensorParameters` (joint-sensor noise).
        human: :class:`HumanFootParameters` (``--foot human``).
        mu: Coulomb friction coefficient at the toe (physical mode); 0.8, rubber sole on a
            dry floor (shoe-floor coefficients of 0.6-1.0 are typical).
        t_max: the run stops there at the latest [s].

    Raises:
        InvalidParameter: a value out of its range, or a name that is no parameter (the message
            lists the flat names).
    """

    push_off: PushOffParameters = field(default_factory=PushOffParameters)
    flight: FlightParameters = field(default_factory=FlightParameters)
    landing: LandingParameters = field(default_factory=LandingParameters)
    integration: IntegrationParameters = field(default_factory=IntegrationParameters)
    qp_limits: LimitParameters = field(default_factory=LimitParameters)
    plant: PlantParameters = field(default_factory=PlantParameters)
    sensors: SensorParameters = field(default_factory=SensorParameters)
    human: HumanFootParameters = field(default_factory=HumanFootParameters)
    mu: float = 0.8
    t_max: float = 3.0

    def __init__(
        self,
        push_off: PushOffParameters | None = None,
        flight: FlightParameters | None = None,
        landing: LandingParameters | None = None,
        integration: IntegrationParameters | None = None,
        qp_limits: LimitParameters | None = None,
        plant: PlantParameters | None = None,
        sensors: SensorParameters | None = None,
        human: HumanFootParameters | None = None,
        mu: float = 0.8,
        t_max: float = 3.0,
        **flat,
    ):
        given = {
            "push_off": (push_off, PushOffParameters),
            "flight": (flight, FlightParameters),
            "landing": (landing, LandingParameters),
            "integration": (integration, IntegrationParameters),
            "qp_limits": (qp_limits, LimitParameters),
            "plant": (plant, PlantParameters),
            "sensors": (sensors, SensorParameters),
            "human": (human, HumanFootParameters),
        }
        groups = {}
        for name, (value, kind) in given.items():  # a str or another group failed later
            if value is not None and type(value) is not kind:
                raise InvalidParameter(name, value, f"a sim.parameters.{kind.__name__} (or None)")
            groups[name] = kind() if value is None else value
        changes: dict[str, dict] = {}
        for name, value in flat.items():
            if name not in FLAT:
                raise InvalidParameter(name, value, f"one of {', '.join(FLAT)}")
            group, _, attribute = FLAT[name].partition(".")
            attribute, index = _element(attribute)
            fields = changes.setdefault(group, {})
            if index is None:
                fields[attribute] = value
            else:  # one factor of a tuple (a plant segment's)
                factors = list(fields.get(attribute, getattr(groups[group], attribute)))
                factors[index] = value
                fields[attribute] = tuple(factors)
        for group, fields in changes.items():
            groups[group] = dataclasses.replace(groups[group], **fields)
        _require(_finite(mu) and 0.0 < mu <= 5.0, "mu", mu, "a friction coefficient in (0, 5]")
        _in_range("t_max", t_max, 0.1, 60.0, "a duration in [0.1, 60] s")
        for group_name, group_value in groups.items():
            object.__setattr__(self, group_name, group_value)
        object.__setattr__(self, "mu", mu)
        object.__setattr__(self, "t_max", t_max)

    def replace(self, **changes) -> JumpParameters:
        """A copy with some parameters changed, by flat or group name (validated)."""
        return dataclasses.replace(self, **changes)

    @property
    def model_error(self) -> bool:
        """The plant differs from the controller's model, or the sensors are noisy."""
        return not (self.plant.nominal and self.sensors.exact)

    def flat(self) -> dict:
        """Every parameter by its flat name (:data:`FLAT` order): ``summary.json``'s dict."""
        return {name: self._get(path) for name, path in FLAT.items()}

    def profile(self, z0: float = 0.0) -> VerticalProfile:
        """The vertical COM profile of these parameters, starting at height ``z0`` [m]."""
        return self.push_off.profile(z0)

    def __getattr__(self, name: str):
        # a flat name reads as an attribute: params.landing_kp_x is params.landing.kp_x
        path = FLAT.get(name)
        if path is None or "." not in path:
            raise AttributeError(f"{type(self).__name__!r} object has no attribute {name!r}")
        return self._get(path)

    def _get(self, path: str):
        group, _, attribute = path.rpartition(".")
        attribute, index = _element(attribute)
        value = getattr(getattr(self, group) if group else self, attribute)
        return value if index is None else value[index]


def _element(attribute: str) -> tuple[str, int | None]:
    """``"mass[3]"`` -> ``("mass", 3)``; ``"kp"`` -> ``("kp", None)``."""
    name, bracket, rest = attribute.partition("[")
    return (name, int(rest[:-1])) if bracket else (name, None)


def check_applies(contact, foot, overrides: dict) -> None:
    """A parameter given that this run would not use is an error, not silently ignored.

    The human foot's (``human_*``) on the toe foot; ``mu``, the toe's friction, where the
    contact is not physical (nothing slides there). As the CLI refuses them.
    """
    if foot != "human":
        human = sorted(name for name in overrides if name.startswith("human_"))
        if human:
            raise InvalidParameter(
                human[0], overrides[human[0]], f"a parameter of foot='human' (this run's: {foot!r})"
            )
    if "mu" in overrides and contact != "physical":
        raise InvalidParameter(
            "mu",
            overrides["mu"],
            f"the toe's friction in contact='physical' (this run's: {contact!r}, nothing slides)",
        )
