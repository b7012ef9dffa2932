"""Every figure type renders once, labels every curve, and keeps its bands visible."""

import subprocess

import numpy as np
import pytest
from helpers import load, run_python
from pijax.runner import plots, plots_arms


def _legend(ax) -> list[str]:
    legend = ax.get_legend()
    assert legend is not None
    return [t.get_text() for t in legend.get_texts()]


def _assert_distinct(ax, labels):
    lines = {ln.get_label(): ln for ln in ax.get_lines()}
    styles = [
        (lines[k].get_color(), lines[k].get_linestyle(), lines[k].get_linewidth())
        for k in labels
    ]
    assert len(set(styles)) == len(styles), styles
    # each (colour, dash) pair differs from every other one, not just the width
    assert len({s[:2] for s in styles}) == len(styles)


def _curve(mean, std, runs=None):
    c = {"rollouts": np.arange(len(mean)) * 10, "mean": mean, "std": std}
    if runs is not None:
        c["runs"] = runs
    return c


def test_learning_curve_bands_stay_positive_on_log_axes(tmp_path):
    u = np.arange(30)
    mean = 100.0 * np.exp(-0.2 * u) + 1.0
    # the door case: std larger than the mean (mean - std < 0 late in learning)
    curves = {
        "PI2": _curve(mean, 2.0 * mean),
        "PoWER": _curve(mean, 0.1 * mean),
        "REINFORCE": _curve(mean, 0.0, runs=np.stack([mean * 0.5, mean, mean * 3.0])),
    }
    fig = plots.plot_learning_curve(tmp_path / "lc.png", curves, "t", yscale="log")
    ax = fig.axes[0]
    assert _legend(ax) == list(curves)
    _assert_distinct(ax, list(curves))
    assert ax.get_yscale() == "log"
    assert len(ax.collections) == 3
    for band in ax.collections:
        y = np.concatenate([p.vertices[:, 1] for p in band.get_paths()])
        assert np.all(y > 0), y.min()
    # the run-quantile band spans 10-90 % of the three runs
    lo, hi = plots.band(curves["REINFORCE"], log=True)
    np.testing.assert_allclose(lo, np.quantile([0.5, 1.0, 3.0], 0.1) * mean)
    np.testing.assert_allclose(hi, np.quantile([0.5, 1.0, 3.0], 0.9) * mean)
    # mean +- std in log space: the same factor either side, mean - std on linear
    lo, hi = plots.band(curves["PI2"], log=True)
    np.testing.assert_allclose(hi / mean, mean / lo)
    np.testing.assert_allclose(hi, 3.0 * mean)
    lo, _ = plots.band(curves["PI2"], log=False)  # mean - std < 0: cut at 0
    np.testing.assert_allclose(lo, 0.0)
    lo, _ = plots.band(curves["PoWER"], log=False)
    np.testing.assert_allclose(lo, 0.9 * mean)
    assert (tmp_path / "lc.png").stat().st_size > 1000


def test_identical_trajectories_stay_distinguishable(tmp_path):
    """Fig. 6.1a,b: five algorithms reach the same motion; all five must show."""
    t = np.linspace(0, 0.5, 51)
    y = (t / 0.5)[:, None]
    d = {"t": t, "y": y, "yd": np.gradient(y, t, axis=0), "via_time": 0.3, "via": 0.25}
    labels = ["initial", "PI2", "REINFORCE", "PoWER", "eNAC", "FD"]
    fig = plots.plot_dmp_trajectories(tmp_path / "ab.png", dict.fromkeys(labels, d))
    ax_p, ax_v = fig.axes
    assert _legend(ax_p) == labels + ["G"]
    _assert_distinct(ax_p, labels)
    _assert_distinct(ax_v, labels)


def test_planar_arm_and_arm_figures_label_every_curve(tmp_path):
    T = 51
    pts = np.zeros((T, 4, 2))
    pts[:, 1:, 0] = np.linspace(0, 1, T)[:, None] * np.array([1 / 3, 2 / 3, 1.0])
    planar = {"points": pts, "via": np.array([0.5, 0.5]), "via_time": 0.3}
    labels = ["initial", "PI2", "PoWER"]
    fig = plots.plot_trajectory(
        tmp_path / "p.png", "planar_arm", dict.fromkeys(labels, planar)
    )
    assert _legend(fig.axes[0]) == labels + ["G"]
    _assert_distinct(fig.axes[0], labels)

    N, J = 100, 3
    t = np.arange(N + 1) * 0.01
    arm = {
        "t": t,
        "q": np.tile(np.sin(t)[:, None], (1, J)),
        "kp": np.full((N, J), 6.0),
        "ee": np.stack([t[:-1], t[:-1] ** 2, np.zeros(N)], axis=1),
        "joint_names": ["SR", "SFE", "EB"],
        "k_min": np.ones(J),
        "via_times": np.array([0.2, 0.4, 0.6]),
        "via_angles": np.array([0.1, 0.2, 0.3]),
        "via_time": 0.5,
        "via_point": np.array([0.5, 0.25, 0.0]),
    }
    snaps = ["0 updates", "30 updates", "100 updates"]
    fig = plots_arms.plot_arm_gains(tmp_path / "g.png", dict.fromkeys(snaps, arm))
    assert _legend(fig.axes[0]) == snaps
    _assert_distinct(fig.axes[0], snaps)
    _assert_distinct(fig.axes[1], snaps)  # the gain schedules overlap exactly
    fig = plots_arms.plot_ee_paths(tmp_path / "e.png", dict.fromkeys(snaps, arm))
    assert _legend(fig.axes[0]) == snaps + ["G"]

    cost = np.geomspace(500.0, 50.0, 11)
    curves = {
        "total cost": {"mean": cost, "std": 2 * cost},
        "gain cost": {"mean": cost / 5, "std": 0 * cost, "runs": [cost / 6, cost / 4]},
    }
    fig = plots_arms.plot_arm_learning_curve(tmp_path / "c.png", curves)
    assert _legend(fig.axes[0]) == list(curves)
    for band in fig.axes[0].collections:
        y = np.concatenate([p.vertices[:, 1] for p in band.get_paths()])
        assert np.all(y > 0)


def _python(code: str, **env) -> subprocess.CompletedProcess:
    unset = ("MPLBACKEND", "MUJOCO_GL")
    return run_python(code, timeout=120, env=env, unset=unset)


@pytest.mark.slow
def test_imports_choose_no_backend_and_a_users_choice_stands():
    r = _python(
        "import os, matplotlib, pijax.runner.plots, pijax.runner.plots_arms, "
        "pijax.experiments.arms, pijax.experiments.gap_jump\n"
        "assert matplotlib.rcParams._get_backend_or_none() is None\n"
        "assert 'MUJOCO_GL' not in os.environ\n"
        "assert pijax.runner.plots.plt.get_backend().lower() == 'agg'\n"
    )
    assert r.returncode == 0, r.stderr
    r = _python(
        "from pijax.runner.plots import plt\nassert plt.get_backend() == 'svg'\n",
        MPLBACKEND="svg",
    )
    assert r.returncode == 0, r.stderr


def test_compare_beyond_runs_a_pair_with_the_runners_settings():
    """The beyond-the-thesis comparison composes its configs as ``pijax-run``
    does (it once imported a helper that had moved, unnoticed)."""
    from pijax.experiments import compare_beyond

    out = compare_beyond.run_pair("viapoint_ndof", "pibb", {"dof": 2}, 2, 4, 0)
    assert out["runs"] == 2 and out["updates"] == 4
    assert np.all(np.isfinite(out["final"])) and out["nan_rollouts"] == 0
    assert out["mean"].shape == (5,) and np.isclose(out["mean"][0], out["initial"])
    # the tuned file of the rhythmic task is what pijax-run uses (noise 0.05)
    assert load("rhythmic_viapoint", "pi2")[1]["noise"] == 0.05


def test_a_diverging_curve_is_cut_at_the_axis_and_never_rescales_it(tmp_path):
    """Fig. 6.1d once had REINFORCE at 4e31 squashing every curve: the axis
    ends at 1.05x the initial cost, the diverging curve stops there with a
    marker, and each algorithm keeps its own colour in every figure."""
    mean = np.geomspace(1e5, 1e4, 20)
    bad = mean.copy()
    bad[12:] = np.geomspace(2e5, 4e31, 8)
    curves = {
        "PI2": {**_curve(mean, 0.5 * mean), "algo": "pi2"},
        "REINFORCE": {**_curve(bad, 3.0 * bad), "algo": "reinforce"},
    }
    fig = plots.plot_learning_curve(tmp_path / "d.png", curves, "t")
    ax_lin, ax_log = fig.axes
    for ax in (ax_lin, ax_log):
        assert ax.get_ylim()[1] == 1.05e5
        lines = {ln.get_label(): ln for ln in ax.get_lines()}
        y = lines["REINFORCE"].get_ydata()
        assert np.all(np.isnan(y[12:])) and np.allclose(y[:12], bad[:12])
        markers = [ln for ln in ax.get_lines() if ln.get_marker() == "^"]
        assert len(markers) == 1 and markers[0].get_ydata()[0] == 1.05e5
        assert lines["PI2"].get_color() == plots.ALGO_STYLES["pi2"]["color"]
        for band in ax.collections:
            yb = np.concatenate([p.vertices[:, 1] for p in band.get_paths()])
            assert yb.min() >= (0 if ax is ax_lin else 0.0) and yb.max() <= 1.05e5
    assert ax_lin.get_yscale() == "linear" and ax_lin.get_ylim()[0] == 0
    assert ax_log.get_yscale() == "log"
    # one (colour, dash) per algorithm across the whole table
    styles = [(s["color"], str(s["ls"])) for s in plots.ALGO_STYLES.values()]
    assert len(set(styles)) == len(styles)
