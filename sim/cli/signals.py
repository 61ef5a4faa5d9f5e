"""Ctrl-C and SIGTERM while a command runs: both end it as an interrupt, cleaned up.

SIGINT raises KeyboardInterrupt and SIGTERM :class:`Terminated` where the program is; both are
recorded, so that one swallowed inside a callback still ends the command at its next safe point
(:func:`check_signals`).
"""

from __future__ import annotations

import signal
import threading


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the program is, so that it cleans up as for Ctrl-C."""


RECEIVED: list[int] = []
"""The signals received while a command runs. Python ignores an exception raised inside a
weakref callback or a ``__del__`` ("Exception ignored in ...": matplotlib's figures have such
callbacks), so a Ctrl-C that lands there would be lost; the commands check this list at their
safe points (:func:`check_signals`) and end as interrupted."""


def quiet_interrupts(hook):
    """An unraisable hook that keeps quiet about a swallowed interrupt.

    The interrupt is acted on at the next safe point (:func:`check_signals`); anything else
    goes to ``hook``.
    """

    def quiet(unraisable):
        if isinstance(unraisable.exc_value, KeyboardInterrupt) and RECEIVED:
            return
        hook(unraisable)

    return quiet


def check_signals() -> None:
    """Raise the interrupt of a signal received and not yet acted on (swallowed)."""
    if RECEIVED:
        signum = RECEIVED[0]
        raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt


def terminate_as_interrupt():
    """SIGINT raises KeyboardInterrupt and SIGTERM :class:`Terminated` (main thread only).

    Both are recorded in :data:`RECEIVED`. Returns the previous handlers.
    """
    if threading.current_thread() is not threading.main_thread():
        return None

    def interrupt(signum, frame):
        RECEIVED.append(signum)
        raise Terminated if signum == signal.SIGTERM else KeyboardInterrupt

    return {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
