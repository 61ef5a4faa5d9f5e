"""A jump as a graph of phases: the scenario declares it, one runner chains the phases.

A phase runs until one of its events ends it and returns a :class:`Transition` naming that
event, with the state the next phase starts from; the :class:`Scenario`'s edges say which phase
the event leads to, and the scenario's builders make it from the transition. A phase never
builds the phase after it, and no flag chooses it. The planar jumper's scenarios
(:data:`sim.toe.phases.TOE_JUMP`, :data:`sim.human.scenario.HUMAN_JUMP`) and a humanoid's
(:data:`sim.humanoid.jump.SCENARIO`) are graphs of this kind, run by :meth:`Scenario.run`.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any, NamedTuple

import numpy as np


class Transition(NamedTuple):
    """A phase ended by an event: which, and the state the next phase starts from.

    ``data``: what the event's map found that the next phase's builder reads (the models of a
    new contact point, a height).
    """

    event: str
    q: np.ndarray
    v: np.ndarray
    t: float
    data: Mapping[str, Any] = MappingProxyType({})


Edge = tuple[str, str, "str | None"]
"""``(phase, event, next phase)``: the phase an event leads to (None: the run's end, which
the phase itself returns or raises)."""


@dataclass(frozen=True)
class Scenario:
    """A jump as a graph of phases a scenario declares: each phase's events and where each leads.

    Attributes:
        name: the scenario's name.
        edges: its :data:`Edge` s, the first phase's first.
    """

    name: str
    edges: tuple[Edge, ...]

    def __post_init__(self):
        graph: dict[tuple[str, str], str | None] = {}
        for phase, event, target in self.edges:
            if (phase, event) in graph:
                raise ValueError(f"scenario {self.name!r}: {phase!r} has two {event!r} edges")
            graph[phase, event] = target
        missing = {t for _, _, t in self.edges if t is not None} - set(self.phases)
        if missing:
            raise ValueError(f"scenario {self.name!r}: no edges from {sorted(missing)}")
        object.__setattr__(self, "_graph", graph)

    @property
    def first(self) -> str:
        """The phase a run starts in."""
        return self.edges[0][0]

    @property
    def phases(self) -> list[str]:
        """The phases, in the order the edges name them first."""
        return list(dict.fromkeys(phase for phase, _, _ in self.edges))

    def next(self, phase: str, event: str) -> str | None:
        """The phase ``event`` leads to from ``phase`` (None: the run's end)."""
        try:
            return self._graph[phase, event]  # type: ignore[attr-defined]
        except KeyError:
            raise ValueError(
                f"scenario {self.name!r} has no edge for {event!r} from {phase!r}"
            ) from None

    def run(
        self,
        build: Mapping[str, Callable[[Transition], Any]],
        start: Transition,
        run: Callable[[Any, Transition], Any],
    ):
        """Chain the phases from :attr:`first`, starting at ``start``; return the run's end.

        ``build[phase](transition)`` makes a phase from the transition into it; ``run(phase,
        transition)`` runs it, to a :class:`Transition` (the edge of its event is followed)
        or to anything else: the run's end, returned.
        """
        name, outcome = self.first, start
        while True:
            outcome = run(build[name](outcome), outcome)
            if not isinstance(outcome, Transition):
                return outcome
            target = self.next(name, outcome.event)
            if target is None:
                raise ValueError(f"{outcome.event!r} ends scenario {self.name!r}: no phase after")
            name = target


__all__ = ["Edge", "Scenario", "Transition"]
