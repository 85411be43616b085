"""A run's time series, recorded once per control tick.

:class:`RunSeries` holds one numpy column per named signal (a scalar or a
vector of fixed length per tick), next to the tick times. A signal that
starts late, or that a row leaves out, reads NaN at those rows. Rows are
checked when appended and kept as they came; they are written into the
columns :data:`BLOCK` at a time, and before any column is read. The metrics
and the PNG plots read these columns; ``to_npz`` / ``from_npz`` keep them
beside the run's other outputs, bit for bit; :func:`state_sha256` hashes the
state trajectory they hold.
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
from balance_sim.robot.description import SOLES

#: Name under which the tick times are stored in the .npz file.
TIME_KEY = "t"
#: Name under which :attr:`RunSeries.meta` is stored (a JSON string) in the .npz file.
META_KEY = "__meta__"
#: Rows kept before they are written into the columns.
BLOCK = 256
#: A signal not recorded yet (RunSeries.append).
_UNSEEN: Any = object()


class RunSeries:
    """Named columns of per-tick values, with their times.

    Every :meth:`append` adds one row: a time and a value for some of the
    signals. A signal's length (a scalar, or a vector such as a point's 3
    coordinates) is fixed by its first value.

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
        self._n = 0  # rows written into the columns
        self._t = np.empty(self._capacity)
        self._columns: dict[str, NDArray[np.float64]] = {}
        self._widths: dict[str, int | None] = {}  # None: a scalar signal
        self._rows: list[tuple[float, Mapping[str, Any]]] = []  # appended, not written yet
        self.meta: dict[str, str] = dict(meta or {})

    def __len__(self) -> int:
        """Return the number of rows."""
        return self._n + len(self._rows)

    def __contains__(self, name: object) -> bool:
        """Return whether a signal of that name has been recorded."""
        return name in self._widths

    def __iter__(self) -> Iterator[str]:
        """Iterate over the signal names, in the order they first appeared."""
        return iter(list(self._widths))

    @property
    def names(self) -> list[str]:
        """The signal names, in the order they first appeared."""
        return list(self._widths)

    @property
    def t(self) -> NDArray[np.float64]:
        """The tick times, s, shape (n,) (a read-only view)."""
        self._write_rows()
        view = self._t[: self._n]
        view.flags.writeable = False
        return view

    def __getitem__(self, name: str) -> NDArray[np.float64]:
        """Return a signal's column, shape (n,) or (n, length) (a read-only view).

        Raises:
            InputError: No signal of that name; the message lists the recorded ones.
        """
        if name not in self._widths:
            raise InputError(
                f"no series named '{name}'; recorded: {', '.join(self._widths) or '(none)'}"
            )
        self._write_rows()
        view = self._columns[name][: self._n]
        view.flags.writeable = False
        return view

    def append(self, t: float, values: Mapping[str, float | ArrayLike]) -> None:
        """Add one row.

        Args:
            t: Time of the row, s.
            values: Signal name -> value: a number, or a vector (an array, a
                tuple) whose length matches the signal's first value.

        Raises:
            InputError: A value's shape differs from the signal's (nothing is
                added), or a name is reserved in the .npz file.
        """
        widths = self._widths
        new: dict[str, int | None] = {}
        for name, value in values.items():
            known = widths.get(name, _UNSEEN)
            if known is None and isinstance(value, float):
                continue  # a number for a scalar signal: the usual case
            width = _width(name, value)
            if known is _UNSEEN:
                if name in (TIME_KEY, META_KEY):
                    raise InputError(f"series name '{name}' is reserved in the .npz file")
                known = new.setdefault(name, width)
            if known != width:
                raise InputError(
                    f"series '{name}' holds values of shape {_shape(known)}, "
                    f"got shape {_shape(width)}"
                )
        widths.update(new)
        self._rows.append((t, values))
        if len(self._rows) == BLOCK:
            self._write_rows()

    def _write_rows(self) -> None:
        """Write the rows kept so far into the columns (NaN where a row has no value)."""
        rows = self._rows
        if not rows:
            return
        n0, n1 = self._n, self._n + len(rows)
        while n1 > self._capacity:
            self._grow()
        self._t[n0:n1] = [t for t, _ in rows]
        for name, width in self._widths.items():
            column = self._columns.get(name)
            if column is None:
                column = np.full(
                    (self._capacity,) if width is None else (self._capacity, width), np.nan
                )
                self._columns[name] = column
            missing = np.nan if width is None else np.full(width, np.nan)
            try:
                column[n0:n1] = [values.get(name, missing) for _, values in rows]
            except (ValueError, TypeError):
                self._rows = []
                raise InputError(
                    f"series '{name}' holds numbers or vectors of shape {_shape(width)}; "
                    f"a row between t = {rows[0][0]} and {rows[-1][0]} s has another value "
                    "(the rows since the last write are dropped)"
                ) from None
        self._n = n1
        self._rows = []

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
        for name in self._widths:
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
            if column.shape[:1] != t.shape or column.ndim > 2:
                raise InputError(
                    f"series '{name}' has shape {column.shape}, not ({len(t)},) or "
                    f"({len(t)}, length) as '{TIME_KEY}' has {len(t)} rows",
                    source=str(path),
                )
            width = column.shape[1] if column.ndim == 2 else None
            series._widths[name] = width
            series._columns[name] = np.full((series._capacity, *column.shape[1:]), np.nan)
            series._columns[name][: len(t)] = column
        series._n = len(t)
        return series


#: Each sole site's prefix in the run's columns (``rf_fz``, ``lf_cop``, ``rf_pos``, ...).
SOLE_PREFIX = {SOLES[0]: "rf", SOLES[1]: "lf"}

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


def _width(name: str, value: Any) -> int | None:
    """Return a value's length as a series' row: None for a number (see RunSeries.append)."""
    if isinstance(value, float):  # numpy's float64 too
        return None
    if isinstance(value, tuple | list):  # a vector of numbers (checked when written)
        return len(value)
    shape = value.shape if isinstance(value, np.ndarray) else np.shape(value)
    if len(shape) > 1:
        raise InputError(f"series '{name}' takes numbers or vectors, got shape {shape}")
    return shape[0] if shape else None


def _shape(width: int | None) -> tuple[int, ...]:
    """Return the shape of one row's value of a signal of that width."""
    return () if width is None else (width,)
