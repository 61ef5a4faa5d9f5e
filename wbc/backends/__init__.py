"""The backends of :class:`~wbc.QPController` and :class:`~wbc.ContactQPController`.

One small interface (:class:`~wbc.backends.base.Backend`), two implementations each:

- :class:`~wbc.backends.python.PythonBackend` and
  :class:`~wbc.backends.contact_python.ContactPythonBackend`: numpy and ProxSuite's Python
  bindings; the reference, and the extension point (any task, any limit).
- :class:`~wbc.backends.compiled.CompiledBackend` and
  :class:`~wbc.backends.contact_compiled.ContactCompiledBackend`: the same stacks in C++
  (``wbc._core``).

:func:`choose` and :func:`choose_contact` pick one for a stack, as the controllers'
``backend=...`` asks.
"""

from __future__ import annotations

import warnings

from .. import _compiled
from ..exceptions import BackendFallbackWarning, CompiledBackendError
from .base import Backend, QPResult, StackConfig
from .contact_base import ContactQPResult, ContactStackConfig
from .contact_python import ContactPythonBackend
from .python import PythonBackend

__all__ = [
    "Backend",
    "ContactPythonBackend",
    "ContactQPResult",
    "ContactStackConfig",
    "PythonBackend",
    "QPResult",
    "StackConfig",
    "choose",
    "choose_contact",
]


def _choose(front: str, config, backend: str, python, compiled, unsupported):
    """The backend for ``config`` by the rule of :func:`choose`.

    ``python(config)`` and ``compiled(config, model_spec)`` build one; ``unsupported()`` names
    a task or limit the compiled one cannot run, or returns None.
    """
    requested = _compiled.requested_backend(backend)
    if requested == "python":
        return python(config), "backend python requested"
    try:
        model_spec = _compiled.export_model(config.model)
        reason = unsupported()
        if reason is not None:
            raise CompiledBackendError("task or limit", reason)
    except CompiledBackendError as exc:
        if requested == "compiled":
            raise
        if exc.what == "task or limit":
            warnings.warn(
                f"{front}: {exc.reason}; the compiled backend cannot run it, so the whole "
                "stack runs on the Python backend (pass backend='python' to choose it)",
                BackendFallbackWarning,
                stacklevel=4,
            )
        return python(config), str(exc)
    return compiled(config, model_spec), None


def choose(config: StackConfig, backend: str = "auto") -> tuple[Backend, str | None]:
    """The backend for ``config`` and why "auto" chose Python (None otherwise).

    "auto" (or ``JUMPER_BACKEND``) is compiled where the extension is built and supports the
    model, every task and every limit; where a task or a limit is what it does not support,
    the Python backend runs the stack with a :class:`BackendFallbackWarning` naming it.

    Raises:
        CompiledBackendError: "compiled" asked for and not possible (the reason says why).
        InvalidInput: an unknown backend name.
    """

    def compiled(config, model_spec):
        from .compiled import CompiledBackend

        return CompiledBackend(config, model_spec)

    def unsupported():
        from .compiled import unsupported

        return unsupported(config.layout)

    return _choose("QPController", config, backend, PythonBackend, compiled, unsupported)


def choose_contact(config: ContactStackConfig, backend: str = "auto") -> tuple[Backend, str | None]:
    """The backend of a :class:`~wbc.ContactQPController`, by :func:`choose`'s rule.

    Compiled where the extension is built and supports the model, every task (as
    :func:`choose`) and every limit (:class:`~wbc.TorqueLimit`, :class:`~wbc.JointRangeLimit`
    and any limit with ``constant = True``).

    Raises:
        CompiledBackendError: "compiled" asked for and not possible (the reason says why).
        InvalidInput: an unknown backend name.
    """

    def compiled(config, model_spec):
        from .contact_compiled import ContactCompiledBackend

        return ContactCompiledBackend(config, model_spec)

    def unsupported():
        from .contact_compiled import unsupported_contact

        return unsupported_contact(config)

    return _choose(
        "ContactQPController", config, backend, ContactPythonBackend, compiled, unsupported
    )
