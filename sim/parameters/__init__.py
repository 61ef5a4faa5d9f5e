"""The parameters of a jump, grouped by what they set: push-off, flight, landing, integration.

Each group is a frozen dataclass that validates its fields; :class:`JumpParameters` holds the
eight groups and the two run-wide values (``mu``, ``t_max``). The CLI, ``summary.json`` and
parameter sweeps name every parameter by its *flat* name (``dt``, ``jump_height``,
``landing_kp_x``, ...): :data:`FLAT` maps each flat name to its grouped field, the constructor
and :meth:`JumpParameters.replace` take flat names, :meth:`JumpParameters.flat` gives them back
(the ``parameters`` dict of ``summary.json``), and each flat name reads as an attribute.
Errors name the flat parameter, its value and its range.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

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
    "GROUPS",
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


def _flat_names() -> dict[str, str]:
    """:data:`FLAT`, from the fields of :class:`JumpParameters` and of its groups, in order."""
    out = {}
    for top in dataclasses.fields(JumpParameters):
        group = GROUPS.get(top.name)
        if group is None:  # a run-wide value (mu, t_max)
            out[top.name] = top.name
            continue
        for f in dataclasses.fields(group):
            path = f"{top.name}.{f.name}"
            if f.metadata.get("per_segment"):
                for i, segment in enumerate(SEGMENTS):
                    out[group.flat_name(f.name, segment)] = f"{path}[{i}]"
            else:
                out[group.flat_name(f.name)] = path
    return out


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
        given = locals()  # the arguments by name: each group's, from its field (GROUPS)
        groups: dict[str, Any] = {}
        for name, kind in GROUPS.items():  # a str or another group failed later
            value = given[name]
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


GROUPS: dict[str, Any] = {  # each a dataclass deriving from Group
    f.name: f.default_factory
    for f in dataclasses.fields(JumpParameters)
    if f.default_factory is not dataclasses.MISSING
}
"""Each group's field of :class:`JumpParameters` and its class, in order."""

FLAT: dict[str, str] = _flat_names()
"""Every flat parameter name and its grouped field (``group.field``, or a top-level field), in
the order of the fields: :class:`JumpParameters`' groups, each group's fields, then ``mu`` and
``t_max``. A plant factor's field is one element of a tuple (``plant.mass[3]``: the trunk's mass
factor). The names are the fields' own (:class:`sim.parameters.groups.Group`)."""

MODEL_ERROR_KEYS = tuple(n for n, path in FLAT.items() if path.startswith(("plant.", "sensors.")))
"""The flat names of the plant's factors and the sensor noise: in ``summary.json``'s
``parameters`` only when the run has a model error (:attr:`JumpParameters.model_error`), so
that the paper's runs' summaries stay as they were."""

HUMAN_KEYS = tuple(n for n, path in FLAT.items() if path.startswith("human."))
"""The flat names of :class:`HumanFootParameters`: in ``summary.json``'s ``parameters`` only for
a human-foot run."""

SCENARIO_KEYS = HUMAN_KEYS
"""The flat names a scenario owns (today the human foot's, :data:`HUMAN_KEYS`): in a summary's
``parameters`` only in that scenario's runs (:class:`sim.recorder.Scenario`)."""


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
        human = sorted(name for name in overrides if name in HUMAN_KEYS)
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
