"""swaygym.benchmark.region: the physical limit, a controller's region inside it, and the
bang-bang search that finds no excitation history beyond it."""

from __future__ import annotations

import numpy as np
import swaygym
from swaygym.benchmark import region as rg

GRID = rg.Grid(5, 5)


def test_the_limit_holds_the_reference_and_not_the_far_corner() -> None:
    ref = rg.theta_ref()
    starts = np.array([[ref, 0.0], [np.deg2rad(rg.THETA_MAX_DEG), rg.OMEGA_RANGE[1]]])
    inside, outside = rg.physical_limit(starts)
    assert inside and not outside
    # Less than full excitation cannot do better: the MG alone stops less.
    pts = GRID.points(ref)
    full = rg.physical_limit(pts)
    mg_only = rg.physical_limit(pts, excitation=(1.0, 0.0))
    assert np.all(full | ~mg_only) and full.sum() > mg_only.sum()


def test_lqr_recovers_only_inside_the_limit_and_bang_bang_finds_nothing_beyond() -> None:
    pts = GRID.points(rg.theta_ref())
    limit = rg.physical_limit(pts)
    rec = rg.recovered(swaygym.LQRController.for_task("PushRecovery", symmetric=True), GRID, 1)
    assert np.all(limit | (rec[:, 0] == 0))  # nothing recovered beyond the physical limit
    outside = pts[~limit][:4]
    check = rg.bang_bang_check(outside)
    assert check["starts"] == len(outside) > 0
    assert check["stopped"] == 0
    area = rg.region_area(rec, GRID)
    assert 0.0 < area.low <= area.point <= area.high <= GRID.area(rg.theta_ref())
