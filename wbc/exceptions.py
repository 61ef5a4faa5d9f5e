"""The project's exceptions: one root, :class:`JumperError`, each carrying the offending value.

``wbc`` raises :class:`WbcError` and its subclasses, ``sim`` raises :class:`sim.SimError` and
its subclasses; both derive from :class:`JumperError`, so ``except wbc.JumperError`` catches
every error either package raises on purpose. A bad value (wrong shape, out of range, unknown
name) is an :class:`InvalidInput` wherever it is found (``sim.InvalidParameter`` is its
simulation-parameter subclass): one class, ``field``, ``value`` and ``expected`` on both.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence


class JumperError(Exception):
    """Root of every error the project raises (``wbc`` and ``sim``)."""


class WbcError(JumperError):
    """Root of the errors raised by :mod:`wbc`."""


class UrdfError(WbcError):
    """The URDF is missing, malformed, or lacks a joint, link or frame the stack needs."""

    def __init__(self, path: object, element: str, problem: str):
        self.path = path
        self.element = element
        self.problem = problem
        super().__init__(f"URDF {path}: {element}: {problem}")


class UnknownJoint(WbcError):
    """A joint name that the model does not have."""

    def __init__(self, name: str, valid_names: Sequence[str]):
        self.name = name
        self.valid_names = list(valid_names)
        super().__init__(f"unknown joint {name!r}; valid joints: {', '.join(self.valid_names)}")


class InvalidInput(WbcError, ValueError):
    """An array of the wrong shape, a non-finite value, or a parameter out of its range."""

    def __init__(self, field: str, value: object, expected: str):
        self.field = field
        self.value = value
        self.expected = expected
        super().__init__(f"{field} = {value!r}: expected {expected}")


class SingularTaskMatrix(WbcError):
    """A closed form's square matrix (Eq. 11, 14 or 17) is singular or badly conditioned."""

    def __init__(self, equation: str, condition_number: float, threshold: float):
        self.equation = equation
        self.condition_number = float(condition_number)
        self.threshold = float(threshold)
        super().__init__(
            f"{equation}: task matrix is singular (condition number {condition_number:.3e} "
            f"> threshold {threshold:.1e}); use the QP controller, which returns a "
            "least-squares answer there"
        )


class QPError(WbcError):
    """The QP could not be solved: infeasible or not converged. Never a silent wrong answer."""

    def __init__(self, status: str, residuals: Mapping[str, float], detail: str = ""):
        self.status = status
        self.residuals = dict(residuals)
        res = ", ".join(f"{k}={v:.3e}" for k, v in self.residuals.items())
        res = f" (residuals: {res})" if res else ""
        super().__init__(f"QP {status}{': ' + detail if detail else ''}{res}")


class InfeasibleQP(QPError):
    """The hard tasks and constraints have no common solution (even in least squares)."""


class LimitsInfeasible(InfeasibleQP):
    """The limits, the dynamics and the contacts cannot be met together at this state.

    E.g. effort limits too low to hold the body up: no acceleration and force satisfy them,
    whatever the tasks ask (those were already given up to the limits).
    """

    def __init__(self, what: str, status: str):
        self.what = what
        WbcError.__init__(self, f"QP {status}: {what} cannot all be met at this state")
        self.status = status
        self.residuals = {}


class QPNotConverged(QPError):
    """The solver stopped (iteration limit) before reaching its tolerance."""


class CompiledBackendError(InvalidInput):
    """The engine (``wbc._core``) cannot be used: it is not built, or a model it cannot take.

    ``what`` names the part (its build, the model, a joint), ``reason`` says why.
    """

    def __init__(self, what: str, reason: object):
        super().__init__("backend", "compiled", f"a supported {what} ({reason})")
        self.what = what
        self.reason = reason


class UnsupportedJoint(CompiledBackendError):
    """A joint the compiled model cannot rebuild (not in ``wbc._compiled``'s joint sets)."""

    def __init__(self, joint: str, kind: str):
        super().__init__("joint", f"{joint!r} is a {kind}")
        self.joint = joint
        self.kind = kind


class OverdeterminedStack(UserWarning):
    """The hard tasks have more rows than the model has accelerations.

    They can then be met together only where their rows are consistent; in general the QP
    returns their least-squares answer (``status == "least_squares"``) with the residuals. The
    controller says so once, when it is built (``QPController.overdetermined``).
    """
