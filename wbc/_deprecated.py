"""Old public names that moved: forwarded, with a ``DeprecationWarning`` the first time."""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Callable, Mapping
from typing import Any

REMOVED_AFTER = "0.1"


def forwarder(old: str, moved: Mapping[str, str]) -> Callable[[str], Any]:
    """A module ``__getattr__`` (PEP 562) for the module named ``old``.

    ``moved`` maps each old name to the module that holds it now; a name not in it is an
    ``AttributeError`` as usual. Each name warns once per process.
    """
    warned: set[str] = set()

    def __getattr__(name: str) -> Any:
        home = moved.get(name)
        if home is None:
            raise AttributeError(f"module {old!r} has no attribute {name!r}")
        if name not in warned:
            warned.add(name)
            warnings.warn(
                f"{old}.{name} is deprecated and will be removed after {REMOVED_AFTER}: "
                f"use {home}.{name}",
                DeprecationWarning,
                stacklevel=2,
            )
        return getattr(importlib.import_module(home), name)

    return __getattr__


def moved_module(old: str, new: str) -> Callable[[str], Any]:
    """A module ``__getattr__`` for a module ``old`` whose contents moved to module ``new``.

    Every name of ``new`` is forwarded (see :func:`forwarder`), with one warning per name.
    """
    names = [name for name in vars(importlib.import_module(new)) if not name.startswith("__")]
    return forwarder(old, dict.fromkeys(names, new))
