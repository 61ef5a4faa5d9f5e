"""Argument checks shared by the tasks, the models and the controllers.

Each returns the value as a ``float`` or raises :class:`~wbc.exceptions.InvalidInput` naming
the argument, its value and what was expected: a string, ``None``, a complex number or a bool
where a real number belongs is refused here, not left to fail later as a ``TypeError``.
"""

from __future__ import annotations

import math
import numbers

from .exceptions import InvalidInput


def real(name: str, value, expected: str = "a finite number") -> float:
    """``value`` as a finite float; a bool, a string, None or a complex number is refused."""
    if isinstance(value, float) and value - value == 0.0:  # per tick: a finite float (or np)
        return float(value)
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise InvalidInput(name, value, expected)
    try:
        value = float(value)
    except OverflowError:  # an int beyond float's range (10**400)
        raise InvalidInput(name, value, expected) from None
    if not math.isfinite(value):
        raise InvalidInput(name, value, expected)
    return value


def gain(name: str, value) -> float:
    """A finite gain >= 0."""
    value = real(name, value, "a finite gain >= 0")
    if value < 0.0:
        raise InvalidInput(name, value, "a finite gain >= 0")
    return value


class Gain:
    """A gain attribute (>= 0, finite) checked where it is set, stored in ``_<name>``.

    ``kp = Gain("position gain [1/s^2]")`` in a class body: reading gives the float, setting
    anything else than a finite number >= 0 raises :class:`InvalidInput` naming the attribute.
    """

    def __init__(self, doc: str = ""):
        self.__doc__ = doc

    def __set_name__(self, owner, name: str) -> None:
        self.name, self.field = name, "_" + name

    def __get__(self, obj, owner=None):
        return self if obj is None else getattr(obj, self.field)

    def __set__(self, obj, value) -> None:
        setattr(obj, self.field, gain(self.name, value))
