"""How the package compiles its numeric kernels: numba's ``njit``, cached on disk.

A kernel is one Python function, decorated with :func:`kernel`; it runs
compiled, or interpreted when ``NUMBA_DISABLE_JIT=1`` is set (the same
source, e.g. for a test or a debugger). There is no hand-written twin.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar, cast

import numba

F = TypeVar("F", bound=Callable[..., Any])


def kernel(function: F) -> F:
    """Return ``function`` compiled by numba (lazily, at its first call).

    The machine code is cached beside the source (or in numba's user-wide
    cache when the package's folder is read-only), so a process loads it
    instead of compiling it.
    """
    try:
        return cast(F, numba.njit(cache=True)(function))
    except RuntimeError:  # no writable cache location at all: compile per process
        return cast(F, numba.njit(cache=False)(function))
