"""End-of-run outputs that are extras (figures, videos, the replay, tracker uploads): a failure is a warning.

A finished run's answer is ``best.yaml``, ``result.json`` and the checkpoint; a
figure or a video that cannot be made (a matplotlib release that refuses a
layout, a codec missing, a tracker server gone) must not turn that run into a
traceback, nor keep the outputs after it from being written. Each extra is made
through :func:`optional`: its failure is one warning line naming the output and
the cause, and -- inside :func:`collecting_failures`, which a session holds
around its outputs -- an entry of ``result.json``'s ``outputs_failed``.
Ctrl-C is not a failure: it ends the run as interrupted (resumable), as anywhere else.
"""

from __future__ import annotations

import contextlib
import contextvars
import logging
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

log = logging.getLogger(__name__)
T = TypeVar("T")

_failures: contextvars.ContextVar[list[dict[str, str]] | None] = contextvars.ContextVar("output_failures", default=None)


@contextlib.contextmanager
def collecting_failures() -> Iterator[list[dict[str, str]]]:
    """The list that :func:`optional` fills with ``{"output": name, "cause": line}`` inside this block."""
    failures: list[dict[str, str]] = []
    token = _failures.set(failures)
    try:
        yield failures
    finally:
        _failures.reset(token)


def optional(name: str, make: Callable[[], T]) -> T | None:
    """``make()``, or ``None`` and one warning when it raises (``name``: the file or output the user knows)."""
    try:
        return make()
    except Exception as exc:  # any failure of an extra output is reported, whatever its type
        cause = _one_line(exc)
        log.warning("%s not written: %s", name, cause)
        failures = _failures.get()
        if failures is not None:
            failures.append({"output": name, "cause": cause})
        return None


def _one_line(exc: BaseException) -> str:
    text = " ".join(str(exc).split())
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def failed_outputs() -> list[dict[str, Any]]:
    """What failed so far in the current :func:`collecting_failures` block (empty outside one)."""
    return list(_failures.get() or [])
