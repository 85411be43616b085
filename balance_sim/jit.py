"""The one way the package compiles its kernels with numba (when numba is installed).

The kernels (:mod:`balance_sim.balance.kkt_kernel`, ``turn_kernel``,
:mod:`balance_sim.robot.observer_kernel`, :mod:`balance_sim.control.ik_kernel`)
each keep a plain Python path with the same results; they compile through
:func:`njit` and check the compiled code on a case whose answer is known before
using it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any


def njit(*functions: Callable[..., Any]) -> list[Callable[..., Any]] | None:
    """Return numba's ``njit`` of each function, or None when numba is not installed.

    The compiled code is cached on disk (next to the source, in ``__pycache__``)
    so that a process loads it instead of compiling it; without a writable
    cache location each process compiles its own. Compilation is lazy (at the
    first call), so a module may rebind a global that a later kernel calls
    before calling it. Any other numba error is raised: the caller falls back
    to its Python path.
    """
    try:
        import numba
    except ImportError:
        return None
    try:
        jit = numba.njit(cache=True)
        return [jit(f) for f in functions]
    except RuntimeError:  # no writable cache location: compile per process
        jit = numba.njit(cache=False)
        return [jit(f) for f in functions]
