"""A run's time series, recorded once per control tick.

:class:`RunSeries` holds one numpy column per named signal (a scalar or a
small vector per tick), next to the tick times. The columns are preallocated
and doubled when full, so a 200 Hz loop never reallocates per tick. The
scalar signals are the rows of one 2-D block, so that a tick's scalars are
written with one numpy assignment; a row's layout (which names, scalar or
vector, where) is worked out the first time those names come and reused
after. The metrics and the PNG plots read these columns; ``to_npz`` /
``from_npz`` keep them beside the run's other outputs, bit for bit.
"""

from __future__ import annotations

import hashlib
import json
import operator
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from balance_sim.exceptions import InputError

#: Name under which the tick times are stored in the .npz file.
TIME_KEY = "t"
#: Name under which :attr:`RunSeries.meta` is stored (a JSON string) in the .npz file.
META_KEY = "__meta__"

#: The block's rows are padded to a multiple of this many values (64 bytes), so
#: that every scalar column starts as aligned as an array of its own would.
_ROW_ALIGN = 8
#: Layouts kept (a loop has a handful; a caller that varies its names every
#: row only pays for building them).
_MAX_PLANS = 64


def _stride(capacity: int) -> int:
    return -(-capacity // _ROW_ALIGN) * _ROW_ALIGN


@dataclass(frozen=True)
class _Plan:
    """Where one row layout's values go.

    Attributes:
        rows: Block rows of the scalar values, ascending: a slice when they
            follow each other (a loop's usual layout), else an index array.
        scalars: Picks the scalar values out of a row's values, in ``rows`` order.
        vectors: (column, position in the row's values, name) of the others.
    """

    rows: slice | NDArray[np.intp]
    scalars: Callable[[Sequence[Any]], Any] | None
    vectors: tuple[tuple[NDArray[np.float64], int, str], ...]


class RunSeries:
    """Named columns of per-tick values, with their times.

    Every :meth:`append` adds one row: a time and a value for some of the
    signals. A signal's shape (``()`` for a scalar, ``(3,)`` for a point...)
    is fixed by its first value. A signal that starts late, or is missing from
    a row, reads NaN at those rows.

    Attributes:
        meta: Free-form strings saved with the columns (scenario, controller...).
    """

    def __init__(self, capacity: int = 1024, meta: Mapping[str, str] | None = None):
        """Create an empty recorder.

        Args:
            capacity: Rows preallocated; the columns double when full.
            meta: Strings saved with the columns.
        """
        if capacity < 1:
            raise InputError(f"capacity must be a positive number of rows, got {capacity}")
        self._capacity = int(capacity)
        self._n = 0
        self._t = np.empty(self._capacity)
        # name -> column: a row of the scalar block, or an array of its own
        self._columns: dict[str, NDArray[np.float64]] = {}
        self._scalar_row: dict[str, int] = {}
        self._block = np.full((0, _stride(self._capacity)), np.nan)
        self._plans: dict[tuple[str, ...], _Plan] = {}
        # the last row's names (the object) and plan: append_row skips the
        # lookup (hashing some 40 names) when the same tuple comes again
        self._last: tuple[tuple[str, ...], _Plan] | None = None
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

    def declare(self, shapes: Mapping[str, tuple[int, ...]]) -> None:
        """Create signals before their first value, in the mapping's order.

        A declared signal reads NaN until written (:meth:`append_row`,
        :meth:`overwrite`); the rows may then leave it out. Signals already
        recorded keep their place.

        Args:
            shapes: Each signal's value shape (``()`` for a scalar).

        Raises:
            InputError: A recorded signal was declared with another shape.
        """
        for name, shape in shapes.items():
            column = self._columns.get(name)
            if column is None:
                self._new_column(name, tuple(shape))
            elif column.shape[1:] != tuple(shape):
                raise InputError(
                    f"series '{name}' holds values of shape {column.shape[1:]}, "
                    f"declared {tuple(shape)}"
                )

    def overwrite(self, name: str, values: ArrayLike) -> None:
        """Replace every recorded value of a signal (a column computed after the rows).

        Args:
            name: A recorded signal.
            values: Its new values, one per row, of the signal's shape.

        Raises:
            InputError: No signal of that name, or ``values`` of another shape
                than (rows, *the signal's shape).
        """
        column = self[name]  # the message for an unknown name
        new = np.asarray(values, dtype=np.float64)
        if new.shape != column.shape:
            raise InputError(f"series '{name}' holds {column.shape} values, got shape {new.shape}")
        self._columns[name][: self._n] = new

    def get(
        self, name: str, default: NDArray[np.float64] | None = None
    ) -> NDArray[np.float64] | None:
        """Return a signal's column, or ``default`` when it was never recorded."""
        return self[name] if name in self._columns else default

    def append(self, t: float, values: Mapping[str, float | ArrayLike]) -> None:
        """Add one row.

        Args:
            t: Time of the row, s.
            values: Signal name -> value (a float, or an array whose shape
                matches the signal's first value).

        Raises:
            InputError: A value's shape differs from the signal's.
        """
        self.append_row(t, tuple(values), tuple(values.values()))

    def append_row(
        self, t: float, names: tuple[str, ...], values: Sequence[float | ArrayLike]
    ) -> None:
        """Add one row given as names and their values, in the same order.

        The same row as ``append(t, dict(zip(names, values)))``, cheaper when
        the same ``names`` come again (a loop's rows): their layout is reused,
        and the scalars are written in one assignment.

        Args:
            t: Time of the row, s.
            names: Signal names, all different.
            values: Their values, as many as ``names``.

        Raises:
            InputError: A value's shape differs from the signal's, a name is
                repeated, or names and values differ in number.
        """
        last = self._last
        if last is not None and last[0] is names and len(values) == len(names):
            plan = last[1]  # a loop's rows: the very same names tuple again
        else:
            cached = self._plans.get(names)
            if cached is None or len(values) != len(names):
                cached = self._plan(names, values)
            plan = cached
            self._last = (names, plan)
        n = self._n
        if n == self._capacity:
            self._grow()
            plan = self._plan(names, values)
            self._last = (names, plan)
        self._t[n] = t
        try:
            if plan.scalars is not None:
                self._block[:, n][plan.rows] = plan.scalars(values)
        except (ValueError, TypeError):
            # a value numpy cannot take as a float: write one by one, for the
            # message that names the signal (or the same error as append's)
            self._write_each(n, names, values)
            self._n = n + 1
            return
        for column, i, name in plan.vectors:
            try:
                column[n] = values[i]
            except ValueError:
                raise self._shape_error(name, column, values[i]) from None
        self._n = n + 1

    def _plan(self, names: tuple[str, ...], values: Sequence[Any]) -> _Plan:
        if len(names) != len(values):
            raise InputError(f"a row has {len(names)} names but {len(values)} values")
        if len(set(names)) != len(names):
            repeated = sorted({x for x in names if names.count(x) > 1})
            raise InputError(f"a row names a series twice: {', '.join(repeated)}")
        for name, value in zip(names, values, strict=True):
            if name not in self._columns:
                self._new_column(name, np.shape(value))
        rows, where, vectors = [], [], []
        for i, name in enumerate(names):
            row = self._scalar_row.get(name)
            if row is None:
                vectors.append((self._columns[name], i, name))
            else:
                rows.append(row)
                where.append(i)
        order = sorted(range(len(rows)), key=rows.__getitem__)
        rows, where = [rows[k] for k in order], [where[k] for k in order]
        span: slice | NDArray[np.intp] = np.array(rows, dtype=np.intp)
        if rows and rows == list(range(rows[0], rows[0] + len(rows))):
            span = slice(rows[0], rows[0] + len(rows))
        scalars = operator.itemgetter(*where) if where else None
        plan = _Plan(span, scalars, tuple(vectors))
        if len(self._plans) >= _MAX_PLANS:
            self._plans.clear()
        self._plans[names] = plan
        return plan

    def _write_each(self, n: int, names: tuple[str, ...], values: Sequence[Any]) -> None:
        for name, value in zip(names, values, strict=True):
            column = self._columns[name]
            try:
                column[n] = value
            except ValueError:
                raise self._shape_error(name, column, value) from None

    @staticmethod
    def _shape_error(name: str, column: NDArray[np.float64], value: Any) -> InputError:
        return InputError(
            f"series '{name}' holds values of shape {column.shape[1:]}, got shape {np.shape(value)}"
        )

    def _new_column(self, name: str, shape: tuple[int, ...]) -> NDArray[np.float64]:
        if shape:
            column = np.full((self._capacity, *shape), np.nan)
        else:
            row = len(self._scalar_row)
            if row == self._block.shape[0]:
                self._resize_block(max(16, 2 * row), self._block.shape[1])
            self._scalar_row[name] = row
            column = self._block[row, : self._capacity]
        self._columns[name] = column
        return column

    def _resize_block(self, rows: int, stride: int) -> None:
        """Reallocate the scalar block (the values kept), and point the columns at it."""
        block = np.full((rows, stride), np.nan)
        old = self._block
        block[: old.shape[0], : self._n] = old[:, : self._n]
        self._block = block
        for name, row in self._scalar_row.items():
            self._columns[name] = block[row, : self._capacity]

    def _grow(self) -> None:
        capacity = 2 * self._capacity
        t = np.empty(capacity)
        t[: self._n] = self._t[: self._n]
        self._t = t
        for name, column in self._columns.items():
            if name in self._scalar_row:
                continue
            grown = np.full((capacity, *column.shape[1:]), np.nan)
            grown[: self._n] = column[: self._n]
            self._columns[name] = grown
        self._capacity = capacity
        self._resize_block(self._block.shape[0], _stride(capacity))
        self._plans.clear()  # they hold the old vector columns
        self._last = None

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
            if name in (TIME_KEY, META_KEY):
                raise InputError(f"series name '{name}' is reserved in the .npz file")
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
