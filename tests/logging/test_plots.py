import numpy as np
import pytest
from matplotlib.patches import Polygon

from balance_sim.exceptions import InputError
from balance_sim.logging.plots import (
    Phase,
    phases_from_labels,
    plot_com,
    plot_force,
    plot_path,
    plot_top,
    rectangle,
)

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _push_profile():
    """A synthetic push: approach, ramp to 60 N, hold, ramp down, rest (200 Hz)."""
    t = np.arange(0.0, 12.0, 0.005)
    target = np.interp(t, [0, 2, 5, 9, 11, 12], [0, 0, 60, 60, 0, 0])
    rng = np.random.default_rng(3)
    measured = target + rng.normal(0.0, 1.5, t.size)
    labels = ["approach" if x < 2 else "push" if x < 11 else "release" for x in t]
    return t, target, measured, labels


def _assert_png(path, min_bytes=10_000):
    data = path.read_bytes()
    assert data[:8] == PNG_MAGIC
    assert len(data) > min_bytes


def test_phases_from_labels_are_maximal_runs():
    t = np.arange(6) * 0.5
    phases = phases_from_labels(t, ["a", "a", "b", "b", "b", "a"])
    assert phases == [Phase(0.0, 1.0, "a"), Phase(1.0, 2.5, "b"), Phase(2.5, 2.5, "a")]
    with pytest.raises(InputError, match="6 times but 2 phase labels"):
        phases_from_labels(t, ["a", "b"])


def test_rectangle_has_the_sole_size_and_orientation():
    corners = rectangle([0.1, -0.1], [1.0, 1.0], length=0.2, width=0.1)
    assert corners.shape == (4, 2)
    np.testing.assert_allclose(corners.mean(axis=0), [0.1, -0.1])
    np.testing.assert_allclose(np.linalg.norm(corners[0] - corners[1]), 0.2)
    np.testing.assert_allclose(np.linalg.norm(corners[1] - corners[2]), 0.1)
    edge = corners[0] - corners[1]
    np.testing.assert_allclose(edge / np.linalg.norm(edge), [2**-0.5, 2**-0.5])


def test_force_figure_draws_the_data_with_phases(tmp_path):
    t, target, measured, labels = _push_profile()
    phases = phases_from_labels(t, labels)
    out = tmp_path / "force.png"
    fig = plot_force(
        out, t, target, measured, phases=phases, scenario="push_wall", controller="centroidal-qp"
    )
    _assert_png(out)
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_array_equal(lines["target"].get_ydata(), target)
    np.testing.assert_array_equal(lines["measured"].get_ydata(), measured)
    np.testing.assert_array_equal(lines["measured"].get_xdata(), t)
    lo, hi = ax.get_ylim()
    assert lo <= measured.min() and hi >= measured.max()
    assert ax.get_xlim() == (t[0], t[-1])
    assert len(ax.patches) == 3  # one shaded span per phase
    assert [txt.get_text() for txt in ax.texts] == ["approach", "push", "release"]
    assert "push_wall" in ax.get_title() and "centroidal-qp" in ax.get_title()
    assert ax.get_xlabel() == "time [s]" and "[N]" in ax.get_ylabel()


def test_com_figure_has_force_on_a_twin_axis(tmp_path):
    t, target, measured, _ = _push_profile()
    com_gt = 0.01 + 0.0008 * measured  # shifts forward with the force
    com_est = com_gt + 0.001
    com_qp = 0.01 + 0.0008 * target
    com_target = np.interp(t - 0.1, t, com_qp)  # the CoM task's reference, behind the QP's
    out = tmp_path / "com.png"
    fig = plot_com(
        out,
        t,
        measured=com_est,
        ground_truth=com_gt,
        target=com_target,
        qp_target=com_qp,
        force=measured,
        scenario="push_wall",
        controller="fixed-com",
    )
    _assert_png(out)
    ax, ax_force = fig.axes
    by_label = {line.get_label(): line.get_ydata() for line in ax.get_lines()}
    np.testing.assert_array_equal(by_label["CoM x ground truth"], com_gt)
    np.testing.assert_array_equal(by_label["CoM x observer"], com_est)
    np.testing.assert_array_equal(by_label["CoM x reference"], com_target)
    np.testing.assert_array_equal(by_label["CoM x QP target"], com_qp)
    lo, hi = ax.get_ylim()
    assert lo <= min(com_gt.min(), com_est.min()) and hi >= max(com_gt.max(), com_est.max())
    np.testing.assert_array_equal(ax_force.get_lines()[0].get_ydata(), measured)
    lo, hi = ax_force.get_ylim()
    assert lo <= measured.min() and hi >= measured.max()
    assert len(fig.legends[0].get_texts()) == 5
    assert "fixed-com" in ax.get_title()


def test_com_figure_rejects_a_series_of_the_wrong_length(tmp_path):
    t = np.arange(10) * 0.005
    with pytest.raises(InputError, match=r"'force' must have one value per time, shape \(10,\)"):
        plot_com(tmp_path / "com.png", t, ground_truth=np.zeros(10), force=np.zeros(9))
    assert not (tmp_path / "com.png").exists()


def test_top_view_shows_feet_csa_com_and_cops(tmp_path):
    feet = [
        rectangle([0.0, 0.09], [1, 0], 0.22, 0.12),
        rectangle([0.0, -0.09], [1, 0], 0.22, 0.12),
    ]
    csa_rest = np.array([[-0.11, -0.15], [0.11, -0.15], [0.11, 0.15], [-0.11, 0.15]])
    csa_push = csa_rest + np.array([0.04, 0.0])
    s = np.linspace(0, 1, 200)
    com = np.column_stack([0.01 + 0.03 * s, 0.002 * np.sin(6 * s), np.full_like(s, 0.75)])
    cops = {
        "left": np.column_stack([0.08 * s, 0.09 + 0 * s]),
        "right": np.column_stack([0.07 * s, -0.09 + 0 * s]),
    }
    out = tmp_path / "top.png"
    fig = plot_top(
        out,
        feet=feet,
        support_areas={"CSA at rest": csa_rest, "CSA at 60 N": csa_push},
        com=com,
        cops=cops,
        scenario="push_wall",
        controller="centroidal-qp",
    )
    _assert_png(out)
    ax = fig.axes[0]
    soles = [p for p in ax.patches if isinstance(p, Polygon)]
    assert len(soles) == 2
    np.testing.assert_allclose(soles[0].get_xy()[:4], feet[0])
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_array_equal(lines["CoM"].get_xdata(), com[:, 0])
    np.testing.assert_array_equal(lines["CoP right"].get_ydata(), cops["right"][:, 1])
    np.testing.assert_array_equal(lines["CSA at 60 N"].get_xdata()[:4], csa_push[:, 0])
    all_points = np.vstack([*feet, csa_rest, csa_push, com[:, :2]])
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 <= all_points[:, 0].min() and x1 >= all_points[:, 0].max()
    assert y0 <= all_points[:, 1].min() and y1 >= all_points[:, 1].max()
    assert ax.get_aspect() == 1.0


def test_path_figure_in_wall_coordinates(tmp_path):
    s = np.linspace(0, 2 * np.pi, 300)
    planned = np.column_stack([-0.2 + 0.1 * np.cos(s), 1.0 + 0.1 * np.sin(s)])
    trace = planned + 0.004 * np.sin(7 * s)[:, None]
    out = tmp_path / "path.png"
    fig = plot_path(out, planned, trace, scenario="wipe", controller="centroidal-qp")
    _assert_png(out)
    ax = fig.axes[0]
    lines = {line.get_label(): line for line in ax.get_lines()}
    np.testing.assert_array_equal(lines["planned path"].get_ydata(), planned[:, 1])
    np.testing.assert_array_equal(lines["hand trace"].get_xdata(), trace[:, 0])
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    assert x0 <= trace[:, 0].min() and x1 >= trace[:, 0].max()
    assert y0 <= trace[:, 1].min() and y1 >= trace[:, 1].max()
    assert ax.get_xlabel() == "wall y [m]" and ax.get_ylabel() == "wall z [m]"
    with pytest.raises(InputError, match=r"'trace' must be points of shape \(k, 2\)"):
        plot_path(tmp_path / "bad.png", planned, trace[:, 0])
