"""The engine behind :class:`~wbc.QPController` and :class:`~wbc.ContactQPController`.

One implementation (``wbc._core``, C++) and its Python face here:

- :class:`~wbc.backends.compiled.CompiledBackend`: a task stack over ``q̈``;
- :class:`~wbc.backends.contact_compiled.ContactCompiledBackend`: the inverse-dynamics QP over
  ``(q̈, f)`` on a floating model.

The built-in tasks and limits are computed in C++; any other :class:`~wbc.Task` or
:class:`~wbc.Limit` (a user's subclass) runs inside the same stack, its rows taken from its
``rows(state)`` at each tick (the extension point). The unoptimized Python references the
engine is tested against live in ``tests/reference/``, not here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .. import _compiled
from .base import Backend, QPResult, StackConfig
from .contact_base import ContactQPResult, ContactStackConfig

if TYPE_CHECKING:  # imported where built, as build()'s
    from .contact_compiled import ContactCompiledBackend

__all__ = [
    "Backend",
    "ContactQPResult",
    "ContactStackConfig",
    "QPResult",
    "StackConfig",
    "build",
    "build_contact",
]


def build(config: StackConfig) -> Backend:
    """The engine's stack for ``config``.

    Raises:
        CompiledBackendError: ``wbc._core`` is not built (the reason says why).
        UnsupportedJoint: a joint the engine does not know, named.
    """
    from .compiled import CompiledBackend

    return CompiledBackend(config, _compiled.export_model(config.model))


def build_contact(config: ContactStackConfig) -> ContactCompiledBackend:
    """The engine's contact stack for ``config`` (errors as :func:`build`)."""
    from .contact_compiled import ContactCompiledBackend

    return ContactCompiledBackend(config, _compiled.export_model(config.model))
