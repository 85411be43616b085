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


def test_a_row_may_leave_signals_out_and_vectors_keep_their_shape():
    series = RunSeries(capacity=2)
    series.append(0.0, {"a": 1.0, "v": np.arange(3.0)})
    series.append(0.1, {"v": np.ones(3)})  # "a" left out: NaN
    series.append(0.2, {"a": 3.0})  # grows; "v" left out
    np.testing.assert_array_equal(series["a"], [1.0, np.nan, 3.0])
    np.testing.assert_array_equal(series["v"], [[0.0, 1.0, 2.0], [1.0, 1.0, 1.0], [np.nan] * 3])
    with pytest.raises(
        InputError, match=r"series 'v' holds values of shape \(3,\), got shape \(\)"
    ):
        series.append(0.3, {"v": 1.0})  # a scalar would broadcast into the row
    with pytest.raises(
        InputError, match=r"series 'a' holds values of shape \(\), got shape \(3,\)"
    ):
        series.append(0.3, {"a": np.zeros(3)})
    with pytest.raises(InputError, match="series name 't' is reserved"):
        series.append(0.3, {"t": 1.0})
    with pytest.raises(InputError, match=r"holds values of shape \(3,\), got shape \(2,\)"):
        series.append(0.3, {"a": 4.0, "v": np.zeros(2)})  # refused after writing "a"
    series.append(0.3, {"v": np.zeros(3)})
    assert len(series) == 4  # a refused row is not counted ...
    assert np.isnan(series["a"][3])  # ... and leaves no value behind


def test_rows_are_written_in_blocks_and_a_bad_tuple_is_named_when_written():
    from balance_sim.logging.series import BLOCK

    series = RunSeries(capacity=4)
    for i in range(BLOCK + 3):  # a block written, three rows kept
        series.append(0.01 * i, {"x": float(i), "cop": (float(i), -float(i))})
    assert len(series) == BLOCK + 3
    np.testing.assert_array_equal(series["x"], np.arange(BLOCK + 3.0))
    np.testing.assert_array_equal(series["cop"][:, 1], -np.arange(BLOCK + 3.0))
    series.append(9.0, {"cop": (1.0, (2.0, 3.0))})  # two numbers, the second not a number
    with pytest.raises(InputError, match=r"series 'cop' holds numbers or vectors of shape \(2,\)"):
        series["x"]
    assert len(series) == BLOCK + 3  # the rows since the last write are dropped
