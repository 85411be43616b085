import numpy as np
import pytest

from balance_sim.exceptions import InputError
from balance_sim.logging.series import RunSeries


def _filled(n: int = 700) -> tuple[RunSeries, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(7)
    series = RunSeries(capacity=16, meta={"scenario": "push_wall", "controller": "fixed-com"})
    force = rng.normal(60.0, 2.0, n)
    com = rng.normal(0.0, 0.01, (n, 3))
    for i in range(n):
        row = {"hand_force_measured": force[i], "com_gt": com[i]}
        if i >= 10:  # a signal that starts late
            row["qp_us"] = 100.0 + i
        series.append(i * 0.005, row)
    return series, force, com


def test_columns_grow_and_keep_every_row():
    series, force, com = _filled()
    assert len(series) == 700
    assert series.names == ["hand_force_measured", "com_gt", "qp_us"]
    np.testing.assert_array_equal(series.t, np.arange(700) * 0.005)
    np.testing.assert_array_equal(series["hand_force_measured"], force)
    np.testing.assert_array_equal(series["com_gt"], com)
    qp = series["qp_us"]
    assert np.isnan(qp[:10]).all()
    np.testing.assert_array_equal(qp[10:], 100.0 + np.arange(10, 700))
    assert series.get("nothing") is None
    with pytest.raises(ValueError, match="read-only"):
        series["com_gt"][0, 0] = 1.0


def test_npz_round_trip_is_exact(tmp_path):
    series, _, _ = _filled()
    path = series.to_npz(tmp_path / "series.npz")
    back = RunSeries.from_npz(path)
    assert back.names == series.names
    assert back.meta == {"scenario": "push_wall", "controller": "fixed-com"}
    np.testing.assert_array_equal(back.t, series.t)
    for name in series:
        np.testing.assert_array_equal(back[name], series[name])  # NaNs compare equal here
    back.append(99.0, {"qp_us": 1.0})  # a loaded series can be extended
    assert len(back) == 701 and np.isnan(back["hand_force_measured"][-1])


def test_errors_name_the_series(tmp_path):
    series = RunSeries()
    series.append(0.0, {"com_gt": [0.0, 0.0, 0.8]})
    with pytest.raises(
        InputError, match=r"series 'com_gt' holds values of shape \(3,\), got shape \(2,\)"
    ):
        series.append(0.005, {"com_gt": [0.0, 0.8]})
    with pytest.raises(InputError, match="no series named 'com'; recorded: com_gt"):
        series["com"]
    bad = tmp_path / "bad.npz"
    np.savez(bad, x=np.zeros(3))
    with pytest.raises(InputError, match=r"bad\.npz: not a run series: no 't' array"):
        RunSeries.from_npz(bad)
    with pytest.raises(InputError, match=r"missing\.npz: cannot read a run series"):
        RunSeries.from_npz(tmp_path / "missing.npz")


def test_append_row_records_what_append_records():
    rng = np.random.default_rng(11)
    by_dict, by_row = RunSeries(capacity=4), RunSeries(capacity=4)  # both grow
    rows = []
    for i in range(150):
        row = {"f": float(rng.normal()), "com": rng.normal(size=3), "flag": i % 3 == 0}
        if i >= 7:  # a vector and 20 scalars that start late: the block gets more rows
            row["cop"] = rng.normal(size=2)
            row.update({f"ctl/s{j}": float(j * i) for j in range(20)})
        if i % 10 == 4:
            row["rare"] = np.float64(i)  # missing from most rows
        rows.append(row)
        by_dict.append(i * 0.005, row)
        by_row.append_row(i * 0.005, tuple(row), list(row.values()))
    assert by_row.names == by_dict.names
    assert by_row.names[:5] == ["f", "com", "flag", "rare", "cop"]
    np.testing.assert_array_equal(by_row.t, by_dict.t)
    for name in by_dict:
        # the plain construction: NaN where a row lacks the signal
        shape = np.shape(next(r[name] for r in rows if name in r))
        expected = np.full((len(rows), *shape), np.nan)
        for i, r in enumerate(rows):
            if name in r:
                expected[i] = r[name]
        for got in (by_row[name], by_dict[name]):
            assert got.shape == expected.shape and got.tobytes() == expected.tobytes(), name
            assert got.flags.c_contiguous and got.ctypes.data % 16 == 0, name


def test_append_row_keeps_reading_views_read_only_and_values_exact(tmp_path):
    series = RunSeries(capacity=2)
    for i in range(5):
        series.append_row(float(i), ("a", "v"), (1.0 / (i + 3), np.full(3, i)))
    assert series["a"].tolist() == [1.0 / 3, 1.0 / 4, 1.0 / 5, 1.0 / 6, 1.0 / 7]
    with pytest.raises(ValueError, match="read-only"):
        series["a"][0] = 0.0
    back = RunSeries.from_npz(series.to_npz(tmp_path / "s.npz"))
    assert back["a"].tobytes() == series["a"].tobytes()
    back.append_row(9.0, ("a", "v"), (2.0, np.zeros(3)))
    assert len(back) == 6 and back["a"][-1] == 2.0


def test_append_row_errors_name_the_series():
    series = RunSeries()
    series.append_row(0.0, ("x", "com"), (1.0, np.zeros(3)))
    with pytest.raises(
        InputError, match=r"series 'x' holds values of shape \(\), got shape \(3,\)"
    ):
        series.append_row(0.005, ("x", "com"), (np.ones(3), np.zeros(3)))
    with pytest.raises(
        InputError, match=r"series 'com' holds values of shape \(3,\), got shape \(2,\)"
    ):
        series.append_row(0.005, ("x", "com"), (1.0, np.zeros(2)))
    with pytest.raises(InputError, match="a row names a series twice: x"):
        series.append_row(0.005, ("x", "x"), (1.0, 2.0))
    with pytest.raises(InputError, match="a row has 2 names but 1 values"):
        series.append_row(0.005, ("x", "com"), (1.0,))
    assert len(series) == 1  # no failed row was counted


def test_the_same_names_tuple_again_writes_the_same_rows_as_fresh_tuples():
    # append_row recognises the very tuple object of the last row (a loop's
    # rows) and skips the lookup: the same columns as equal but new tuples,
    # across a growth of the columns and a change of layout and back
    names_a = ("x", "v", "y")
    names_b = ("y", "x", "w")
    same, fresh = RunSeries(capacity=2), RunSeries(capacity=2)
    for i in range(40):
        layout = names_a if i < 15 or i >= 30 else names_b
        values = (float(i), np.full(3, -i), 0.5 * i) if layout is names_a else (i, -i, 3.0 * i)
        same.append_row(0.01 * i, layout, values)
        fresh.append_row(0.01 * i, tuple(list(layout)), values)
    assert same.names == fresh.names == ["x", "v", "y", "w"]
    for name in same:
        assert same[name].tobytes() == fresh[name].tobytes(), name
    i = np.arange(40.0)
    np.testing.assert_array_equal(same["x"], np.where((i >= 15) & (i < 30), -i, i))
    np.testing.assert_array_equal(same["w"][15:30], 3.0 * i[15:30])
    assert np.isnan(same["w"][:15]).all() and np.isnan(same["v"][15:30]).all()
    # the same tuple with too few values is still refused
    with pytest.raises(InputError, match=r"a row has 3 names but 2 values"):
        same.append_row(1.0, names_a, (1.0, np.zeros(3)))
    assert len(same) == 40


def test_overwrite_replaces_a_column_and_checks_its_shape():
    series, force, com = _filled(40)
    series.overwrite("hand_force_measured", 2.0 * force)
    np.testing.assert_array_equal(series["hand_force_measured"], 2.0 * force)
    series.overwrite("com_gt", -com)
    np.testing.assert_array_equal(series["com_gt"], -com)
    np.testing.assert_array_equal(series["qp_us"][10:], 100.0 + np.arange(10, 40))  # untouched
    msg = r"series 'com_gt' holds \(40, 3\) values, got shape \(40,\)"
    with pytest.raises(InputError, match=msg):
        series.overwrite("com_gt", force)
    with pytest.raises(InputError, match="no series named 'nope'"):
        series.overwrite("nope", force)
    np.testing.assert_array_equal(series["com_gt"], -com)  # a refused overwrite changes nothing


def test_declared_signals_keep_their_order_and_read_nan_until_written():
    series = RunSeries(capacity=4)
    series.declare({"a": (), "v": (3,), "b": ()})
    for i in range(6):  # past the capacity: the declared columns grow too
        series.append_row(0.1 * i, ("a", "b", "c"), [float(i), -float(i), 2.0])
    assert series.names == ["a", "v", "b", "c"]
    assert np.isnan(series["v"]).all() and series["v"].shape == (6, 3)
    np.testing.assert_array_equal(series["b"], -np.arange(6.0))
    series.overwrite("v", np.ones((6, 3)))
    np.testing.assert_array_equal(series["v"], np.ones((6, 3)))
    series.declare({"a": ()})  # already there: kept
    np.testing.assert_array_equal(series["a"], np.arange(6.0))
    msg = r"series 'v' holds values of shape \(3,\), declared \(2,\)"
    with pytest.raises(InputError, match=msg):
        series.declare({"v": (2,)})
