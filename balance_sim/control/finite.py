"""Finiteness of the controller's small arrays: every value, as Python floats.

:func:`all_finite` rejects NaN and +-inf and accepts everything else, as
``np.isfinite(a).all()`` does for each array.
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
