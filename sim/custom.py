"""Your own push-off controller in the simulator: any callable, or a stack of :mod:`wbc` tasks.

``sim.simulate(controller=...)`` takes, besides the paper's three names, a *controller factory*:
a callable ``factory(models, profile, params) -> control`` that the simulator calls once per run
with the jumper's models (the toe at ``models.toe_x``), the push-off's vertical COM profile
(:class:`~sim.profiles.VerticalProfile`: ``profile.acceleration(t)``, ``.position(t)``, ...) and
the run's :class:`~sim.parameters.JumpParameters`; ``control(q, v, t) -> (q̈, τ)`` then gives the
stance model's accelerations and torques (four each: toe hinge α, ankle, knee, hip) at every
control step of the push-off. The torques are applied as they are (in physical contact the toe's
is withheld: the hinge is passive), so any callable is a controller: a task-space QP, a closed
form, a learned policy. Flight and landing keep the simulator's own controllers (with
``limits=True``, the limits' ones, within the efforts times ``effort_scale``).

:class:`TaskStack` is such a factory built from tasks: a :class:`wbc.QPController` on the
stance model with the tasks and regularization given, and the tasks named in ``follow`` set each
step from the profile (a ``ComTask("z")`` to the profile's acceleration).

The factory's name (``factory.name``, else its ``__name__``) is the summary's ``controller``;
its ``requested_jump_height`` (where it has one; None for none) the rise the summary's
``target_missed`` measures the run against, in place of the profile's.
"""

from __future__ import annotations

import importlib
import os
import sys

import numpy as np

import wbc
from wbc.exceptions import JumperError

from .exceptions import InvalidParameter

ANGLES = 4


def build(factory, name: str, models, profile, params) -> Checked:
    """Call a factory for one run; its control, checked (:class:`Checked`).

    Raises:
        InvalidParameter: the factory raised, or returned something that is not callable.
    """
    try:
        control = factory(models, profile, params)
    except JumperError:
        raise
    except Exception as exc:
        raise InvalidParameter(
            f"controller {name}",
            f"{type(exc).__name__}: {exc}",
            "a factory(models, profile, params) that returns control(q, v, t)",
        ) from exc
    return Checked(control, name)


def factory_name(factory) -> str:
    """The summary's ``controller`` for a factory: its ``name``, else its ``__name__``."""
    name = getattr(factory, "name", None) or getattr(factory, "__name__", None)
    return str(name or type(factory).__name__)


class Checked:
    """A user controller whose answers are checked: ``(q̈, τ)`` of four finite numbers each."""

    def __init__(self, control, name: str):
        if not callable(control):
            raise InvalidParameter(
                "controller", name, "a factory returning a callable control(q, v, t)"
            )
        self.control = control
        self.name = name

    def __call__(self, q: np.ndarray, v: np.ndarray, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The user's ``(q̈, τ)``, as float arrays of four, or an error naming what came back."""
        try:
            answer = self.control(q, v, t)
        except JumperError:
            raise
        except Exception as exc:  # the user's code failed: say whose and where, no traceback
            raise InvalidParameter(
                f"controller {self.name} at t = {t:.4f} s",
                f"{type(exc).__name__}: {exc}",
                "a control(q, v, t) that returns (q̈, τ)",
            ) from exc
        try:
            qdd, tau = answer
            qdd = np.asarray(qdd, dtype=float).reshape(ANGLES)
            tau = np.asarray(tau, dtype=float).reshape(ANGLES)
        except (TypeError, ValueError):
            raise InvalidParameter(
                f"controller {self.name}", repr(answer)[:80], "(q̈, τ): two arrays of 4 numbers"
            ) from None
        if not (np.all(np.isfinite(qdd)) and np.all(np.isfinite(tau))):
            raise InvalidParameter(
                f"controller {self.name} at t = {t:.4f} s",
                (qdd.tolist(), tau.tolist()),
                "finite accelerations and torques",
            )
        return qdd, tau


class TaskStack:
    """A push-off controller factory from :mod:`wbc` tasks, for ``sim.simulate(controller=)``.

    Args:
        tasks: the stack's tasks (:class:`wbc.Task` hard, or :class:`wbc.TaskEntry` with their
            weights and priorities), or a callable ``tasks(models) -> list`` for tasks that need
            the models (the toe's x).
        regularization: soft tasks below them (e.g. ``wbc.CouplingTask.eq9(c1, c2)``).
        follow: tasks whose reference is the profile's COM acceleration at each step (a
            ``ComTask("z")``); by default every ``ComTask`` on ``z`` in the stack.
        name: the summary's ``controller`` (default ``"task-stack"``).

    A task of your own class (a :class:`wbc.Task` subclass) runs inside the engine with the
    built-in ones: its ``rows(state)`` is called at each tick.

    Example (the ZMP held 2 cm ahead of the toe, the COM height on the profile)::

        stack = sim.TaskStack(
            lambda m: [wbc.ComTask("z", 0.0), wbc.ZmpTask(point=m.toe_x + 0.02)],
            [wbc.CouplingTask.eq9(-1.2, 1.0)],
        )
        result = sim.simulate(stack, contact="ideal")
    """

    def __init__(
        self,
        tasks,
        regularization=(),
        follow=None,
        name: str = "task-stack",
    ):
        self.tasks = tasks
        self.regularization = list(regularization)
        self.follow = follow
        self.name = name

    def __call__(self, models, profile, params):
        """Build the stack's QP for one run; returns its ``control(q, v, t)``."""
        tasks = self.tasks(models) if callable(self.tasks) else list(self.tasks)
        qp = wbc.QPController(models.stance, tasks, self.regularization)
        bare = [entry.task if isinstance(entry, wbc.TaskEntry) else entry for entry in tasks]
        follow = self.follow
        if follow is None:
            follow = [t for t in bare if isinstance(t, wbc.ComTask) and t.axis == "z"]

        def control(q, v, t):
            zdd = profile.acceleration(t)
            for task in follow:
                task.set_reference(zdd)
            res = qp.solve(q, v)
            return res.qdd, res.tau

        return control


def load_factory(spec: str):
    """``"module:name"`` -> that module's attribute (a controller factory).

    The module is looked up on ``sys.path`` and in the current folder (as ``python -m`` would).

    Raises:
        InvalidParameter: not ``module:name``, the module cannot be imported, no such name, or
            it is not callable.
    """
    module_name, colon, attribute = spec.partition(":")
    expected = "MODULE:FACTORY, an importable module and its controller factory"
    if not colon or not module_name or not attribute:
        raise InvalidParameter("controller", spec, expected)
    if os.getcwd() not in sys.path and "" not in sys.path:
        sys.path.append(os.getcwd())
    try:
        module = importlib.import_module(module_name)
    except Exception as exc:  # ImportError, or the module's own error at import
        raise InvalidParameter(
            "controller", spec, f"{expected} ({type(exc).__name__}: {exc})"
        ) from None
    factory = getattr(module, attribute, None)
    if not callable(factory):
        raise InvalidParameter("controller", spec, f"{expected} (no callable {attribute!r})")
    return factory
