"""A run's time series, recorded once per control tick.

:class:`RunSeries` holds one numpy column per named signal (a scalar or a
small vector per tick), next to the tick times. The columns are preallocated
and doubled when full. A signal that starts late, or that a row leaves out,
reads NaN at those rows. The metrics and the PNG plots read these columns;
``to_npz`` / ``from_npz`` keep them beside the run's other outputs, bit for
bit; :func:`state_sha256` hashes the state trajectory they hold.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_sim.exceptions import InputError

#: Name under which the tick times are stored in the .npz file.
TIME_KEY = "t"
#: Name under which :attr:`RunSeries.meta` is stored (a JSON string) in the .npz file.
META_KEY = "__meta__"


class RunSeries:
    """Named columns of per-tick values, with their times.

    Every :meth:`append` adds one row: a time and a value for some of the
    signals. A signal's shape (``()`` for a scalar, ``(3,)`` for a point...)
    is fixed by its first value.

    Args:
        capacity: Rows preallocated; the columns double when full.
        meta: Strings saved with the columns.

    Attributes:
        meta: Free-form strings saved with the columns (scenario, controller...).
    """

    def __init__(self, capacity: int = 1024, meta: Mapping[str, str] | None = None):
        if capacity < 1:
            raise InputError(f"capacity must be a positive number of rows, got {capacity}")
        self._capacity = int(capacity)
        self._n = 0
        self._t = np.empty(self._capacity)
        self._columns: dict[str, NDArray[np.float64]] = {}
        self.meta: dict[str, str] = dict(meta or {})

    def __len__(self) -> int:
        """Return the number of rows."""
        return self._n

    def __contains__(self, name: object) -> bool:
        """Return whether a signal of that name has been recorded."""
        return name in self._columns

    def __iter__(self) -> Iterator[str]:
        """Iterate over the signal names, in the order they first appeared."""
        return iter(self._columns)

    @property
    def names(self) -> list[str]:
        """The signal names, in the order they first appeared."""
        return list(self._columns)

    @property
    def t(self) -> NDArray[np.float64]:
        """The tick times, s, shape (n,) (a read-only view)."""
        view = self._t[: self._n]
        view.flags.writeable = False
        return view

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """Return a signal's column, shape (n, *shape) (a read-only view).

        Raises:
            InputError: No signal of that name; the message lists the recorded ones.
        """
        try:
            column = self._columns[name]
        except KeyError:
            raise InputError(
                f"no series named '{name}'; recorded: {', '.join(self._columns) or '(none)'}"
            ) from None
        view = column[: self._n]
        view.flags.writeable = False
        return view

    def append(self, t: float, values: Mapping[str, float | ArrayLike]) -> None:
        """Add one row.

        Args:
            t: Time of the row, s.
            values: Signal name -> value (a float, or an array whose shape
                matches the signal's first value).

        Raises:
            InputError: A value's shape differs from the signal's.
        """
        if self._n == self._capacity:
            self._grow()
        n = self._n
        try:
            for name, value in values.items():
                self._write(n, name, value)
        except InputError:
            for column in self._columns.values():  # a refused row leaves nothing behind
                column[n] = np.nan
            raise
        self._t[n] = t
        self._n = n + 1

    def _write(self, row: int, name: str, value: float | ArrayLike) -> None:
        column = self._columns.get(name)
        if column is None:
            column = self._new_column(name, np.shape(value))
        elif column.ndim > 1 and np.shape(value) != column.shape[1:]:
            raise self._shape_error(name, column, value)
        try:
            column[row] = value
        except (ValueError, TypeError):
            raise self._shape_error(name, column, value) from None

    @staticmethod
    def _shape_error(name: str, column: NDArray[np.float64], value: Any) -> InputError:
        return InputError(
            f"series '{name}' holds values of shape {column.shape[1:]}, got shape {np.shape(value)}"
        )

    def _new_column(self, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
        if name in (TIME_KEY, META_KEY):
            raise InputError(f"series name '{name}' is reserved in the .npz file")
        column = np.full((self._capacity, *shape), np.nan)
        self._columns[name] = column
        return column

    def _grow(self) -> None:
        capacity = 2 * self._capacity
        self._t = np.concatenate([self._t, np.empty(capacity - self._capacity)])
        for name, column in self._columns.items():
            grown = np.full((capacity, *column.shape[1:]), np.nan)
            grown[: self._n] = column[: self._n]
            self._columns[name] = grown
        self._capacity = capacity

    def to_npz(self, path: str | Path) -> Path:
        """Write the columns to an uncompressed .npz file (exact values).

        Args:
            path: Destination; its folder must exist.

        Returns:
            The path written.
        """
        path = Path(path)
        arrays: dict[str, NDArray[np.generic]] = {TIME_KEY: np.array(self.t)}
        for name in self._columns:
            arrays[name] = np.array(self[name])
        arrays[META_KEY] = np.array(json.dumps(self.meta, sort_keys=True))
        with path.open("wb") as stream:
            np.savez(stream, allow_pickle=False, **arrays)
        return path

    @classmethod
    def from_npz(cls, path: str | Path) -> RunSeries:
        """Read a file written by :meth:`to_npz`.

        Raises:
            InputError: The file is missing or is not such a file.
        """
        path = Path(path)
        try:
            with np.load(path, allow_pickle=False) as npz:
                arrays = {key: npz[key] for key in npz.files}
        except (OSError, ValueError) as exc:
            raise InputError(
                f"cannot read a run series from it ({exc})", source=str(path)
            ) from None
        if TIME_KEY not in arrays:
            raise InputError(
                f"not a run series: no '{TIME_KEY}' array (found: {', '.join(arrays)})",
                source=str(path),
            )
        t = arrays.pop(TIME_KEY)
        meta = json.loads(str(arrays.pop(META_KEY))) if META_KEY in arrays else {}
        series = cls(capacity=max(1, len(t)), meta=meta)
        series._t[: len(t)] = t
        for name, column in arrays.items():
            if column.shape[:1] != t.shape:
                raise InputError(
                    f"series '{name}' has {column.shape[0]} rows but '{TIME_KEY}' has {len(t)}",
                    source=str(path),
                )
            series._new_column(name, column.shape[1:])[: len(t)] = column
        series._n = len(t)
        return series


#: Ground-truth (and command) columns of the run's series that make up its state
#: trajectory for :func:`state_sha256`; wall-clock columns (tick_us, qp_us,
#: ik_us, ctl/tick_us) are left out.
STATE_COLUMNS = (
    "com_gt",
    "palm_gt",
    "hand_force_measured",
    "hand_force_target",
    "rf_fz",
    "lf_fz",
    "rf_cop",
    "lf_cop",
    "foot_tilt_deg",
    "foot_slip_m",
    "com_est",
    "com_target",
)


def state_sha256(series: RunSeries) -> str:
    """Return the SHA-256 of a run's state trajectory (hex).

    The hash covers the tick times and the :data:`STATE_COLUMNS` that the
    series holds, as little-endian float64 bytes, each preceded by its name:
    two runs hash alike exactly when their trajectories are bit-identical.
    """
    h = hashlib.sha256()
    h.update(b"t")
    h.update(_canonical_bytes(series.t))
    for name in STATE_COLUMNS:
        if name in series:
            h.update(name.encode())
            h.update(_canonical_bytes(series[name]))
    return h.hexdigest()


def _canonical_bytes(x: Any) -> bytes:
    """Little-endian float64 bytes with every NaN as the one canonical NaN.

    A NaN's sign and payload bits are not part of its value and do vary from
    run to run: numpy's SIMD loops pick which NaN operand propagates by the
    arrays' memory alignment (seen on the wipe scenario: equal series, two
    hashes).
    """
    a = np.array(x, dtype="<f8")
    a[np.isnan(a)] = np.nan
    return a.tobytes()
