"""The gap-jump experiment's acceptance rule and its drawn Fig. 6.5 frames."""

from __future__ import annotations

import numpy as np
import pytest
from pijax.envs import gap_jump as gj
from pijax.experiments import gap_jump as xp


def _runs(at_rest: int, fell: int = 0, n: int = 10) -> list[dict]:
    return [
        {
            "whole_body_beyond_at_rest": k < at_rest,
            "whole_body_beyond": k < at_rest,
            "nose_progress": 0.5 + 0.01 * k,
            "fell": k < fell,
        }
        for k in range(n)
    ]


def test_acceptance_points_follow_issue_30():
    demo = {"nose_progress": 0.4}
    # the thesis's curve: 500 -> 100, 120 after 5 updates
    curve = np.concatenate([[500.0], np.linspace(300, 120, 5), np.full(14, 100.0)])
    curves = np.stack([curve * 0.9, curve * 1.1])  # mean = curve
    a = xp.acceptance(curves, _runs(9), demo)
    assert a["mean_cost_drop"] == pytest.approx(0.8)
    assert a["after_5_over_final"] == pytest.approx(1.2)
    assert a["drop_pass"] and a["after_5_pass"] and a["at_rest_pass"]
    assert a["nose_gain_mean_m"] == pytest.approx(0.145)
    # 55 % drop, 8 of 10 at rest, still falling after 5 updates: each fails
    slow = curve.copy()
    slow[-1], slow[5] = 225.0, 400.0
    b = xp.acceptance(slow[None], _runs(8, fell=1), demo)
    assert not (b["drop_pass"] or b["after_5_pass"] or b["at_rest_pass"])
    assert b["runs_fell"] == 1
    # two-sided: far below the final mean is not "converged after 5" either
    rising = np.concatenate([[3.0], np.full(5, 20.0), np.full(14, 300.0)])
    c = xp.acceptance(rising[None], _runs(10), demo)
    assert c["after_5_over_final"] == pytest.approx(20 / 300)
    assert not c["after_5_pass"] and not c["drop_pass"]


def test_drawn_frames_follow_the_body():
    """Without OpenGL, Fig. 6.5 is drawn from native geom positions: moving
    the body 0.1 m forward moves its (orange) pixels by 0.1 m of the view."""
    import types

    from pijax.envs import gap_jump_model as gm

    s = gj.GapJumpSettings()
    task = types.SimpleNamespace(model=gm.build_model(s.gap), settings=s)
    q0 = np.zeros(task.model.nq)
    q0[2], q0[3] = 0.2, 1.0  # level body in the air, legs straight
    q1 = q0.copy()
    q1[0] += 0.1
    frames = xp.drawn_frames(task, np.stack([q0, q1]), 2, size=(360, 200))
    assert [f.shape for f in frames] == [(200, 360, 3)] * 2

    def torso_x(frame):  # columns of tab:orange pixels
        rgb = frame.astype(int)
        mask = (abs(rgb[..., 0] - 255) < 10) & (abs(rgb[..., 1] - 127) < 10)
        cols = np.flatnonzero(mask.any(axis=0))
        return cols.mean(), cols.max() - cols.min()

    (x0, w0), (x1, _) = torso_x(frames[0]), torso_x(frames[1])
    px_per_m = 360 / 0.9  # the view spans 0.9 m
    assert x1 - x0 == pytest.approx(0.1 * px_per_m, abs=2)
    assert w0 == pytest.approx(0.30 * px_per_m, abs=3)  # the 0.30 m body
