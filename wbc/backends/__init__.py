"""The backends of :class:`~wbc.QPController`: one small interface, two implementations.

- :class:`~wbc.backends.python.PythonBackend`: numpy and ProxSuite's Python bindings; the
  reference, and the extension point (any task, any limit).
- :class:`~wbc.backends.compiled.CompiledBackend`: the same stack in C++ (``wbc._core``).

:func:`choose` picks one for a stack, as ``QPController(backend=...)`` asks.
"""

from __future__ import annotations

import warnings

from .. import _compiled
from ..exceptions import BackendFallbackWarning, CompiledBackendError
from .base import Backend, QPResult, StackConfig
from .python import PythonBackend

__all__ = ["Backend", "PythonBackend", "QPResult", "StackConfig", "choose"]


def choose(config: StackConfig, backend: str = "auto") -> tuple[Backend, str | None]:
    """The backend for ``config`` and why "auto" chose Python (None otherwise).

    "auto" (or ``JUMPER_BACKEND``) is compiled where the extension is built and supports the
    model, every task and every limit; where a task or a limit is what it does not support,
    the Python backend runs the stack with a :class:`BackendFallbackWarning` naming it.

    Raises:
        CompiledBackendError: "compiled" asked for and not possible (the reason says why).
        InvalidInput: an unknown backend name.
    """
    requested = _compiled.requested_backend(backend)
    if requested == "python":
        return PythonBackend(config), "backend python requested"
    try:
        model_spec = _compiled.export_model(config.model)
        from .compiled import CompiledBackend, unsupported

        reason = unsupported(config.layout)
        if reason is not None:
            raise CompiledBackendError("task or limit", reason)
    except CompiledBackendError as exc:
        if requested == "compiled":
            raise
        if exc.what == "task or limit":
            warnings.warn(
                f"QPController: {exc.reason}; the compiled backend cannot run it, so the whole "
                "stack runs on the Python backend (pass backend='python' to choose it)",
                BackendFallbackWarning,
                stacklevel=3,
            )
        return PythonBackend(config), str(exc)
    return CompiledBackend(config, model_spec), None
