"""Independent Python references of the engine (``wbc._core``), for the tests only.

The engine is the one implementation jumper ships; these are the unoptimized numpy and
ProxSuite-Python versions of the same steps, kept as second computations to test it against
(as Crocoddyl keeps Python copies of its C++ models in its unit tests):

- :mod:`.python`, :mod:`.contact_python`: the stack's and the contact stack's tick
  (assembly, stage 0, both ProxSuite stages, the certified face);
- :mod:`.strict`, :mod:`.hqp`, :mod:`.hqp_faces`, :mod:`.certify`: strict levels and the
  KKT certificate;
- :mod:`.solver`, :mod:`.assembly`: the ProxSuite wrapper and the numpy assembly;
- :mod:`.integrator`, :mod:`.dynamics`: RK4 on Pinocchio's ABA, and the flight controls.

:func:`on_reference` puts a controller's stack on the reference instead of the engine.
"""

from __future__ import annotations

_DELEGATED = ("solve", "solve_state", "prepare", "solve_prepared")


def on_reference(controller):
    """``controller`` (a :class:`wbc.QPController` or :class:`wbc.ContactQPController`) with
    its stack solved by the Python reference instead of the engine; returns it.

    The reference updates the controller's Python state at each solve (it computes the terms
    in Python from it).
    """
    import wbc

    from .contact_python import ContactPythonBackend
    from .python import PythonBackend
    from .strict import StrictStack

    config = controller._config
    if isinstance(controller, wbc.ContactQPController):
        backend = ContactPythonBackend(config)
        controller._backend = backend
        if controller._strict is not None:
            controller._strict = StrictStack(
                backend,
                config,
                controller.entries,
                None,
                config.damping,
                config.force_regularization,
            )
            return controller
    else:
        backend = PythonBackend(config)
        controller._backend = backend
    for name in _DELEGATED:  # the controller's own methods where it bound the engine's
        if name in vars(controller):
            setattr(controller, name, getattr(backend, name))
    return controller


def as_backend(controller, name: str):
    """``controller`` on the engine (``name`` "compiled") or on the reference ("python")."""
    if name == "python":
        return on_reference(controller)
    if name != "compiled":
        raise ValueError(f"backend {name!r}: 'compiled' (the engine) or 'python' (the reference)")
    return controller


def use_reference(monkeypatch) -> None:
    """Every controller, integrator and flight control built after this runs on the references.

    For whole-run comparisons (a simulated jump on the engine against the same jump on the
    references): ``monkeypatch`` (pytest's) undoes it at the test's end.
    """
    import wbc
    import wbc.contact_qp
    from wbc import backends

    from .contact_python import ContactPythonBackend
    from .dynamics import ReferenceDynamics
    from .integrator import ReferenceIntegrator
    from .python import PythonBackend
    from .strict import StrictStack

    def strict(backend, config, entries, damping, force_reg):
        return StrictStack(backend, config, entries, None, damping, force_reg)

    monkeypatch.setattr(backends, "build", PythonBackend)
    monkeypatch.setattr(backends, "build_contact", ContactPythonBackend)
    monkeypatch.setattr(wbc.contact_qp, "StrictStack", strict)
    monkeypatch.setattr(wbc._compiled, "integrator", ReferenceIntegrator)
    monkeypatch.setattr(wbc._compiled, "dynamics", ReferenceDynamics)
