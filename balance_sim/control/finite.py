"""A cheap finiteness check for the controller's small arrays.

``np.all(np.isfinite(a))`` on a 3-vector costs a few microseconds of numpy
dispatch (a temporary array, then the reduction's Python wrapper); the tick
makes dozens of such checks. Reading the values as Python floats and testing
each with :func:`math.isfinite` gives the same answer for every input (NaN
and +-inf are rejected, everything else accepted) at a fraction of the cost.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike


def all_finite(*arrays: ArrayLike) -> bool:
    """Return True when every value of every array is finite (no NaN, no +-inf)."""
    isfinite = math.isfinite
    for a in arrays:
        for x in np.asarray(a, dtype=float).ravel().tolist():
            if not isfinite(x):
                return False
    return True
