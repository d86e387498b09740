"""The vibration-spectrum tuner of CgLp-PI²D: the phase-margin floor, seeding, and its best design re-simulated."""

from typing import Any

import pytest

from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, simulate
from resetlab.core.tuning import tune_cglp


def test_tuner_respects_the_floor_and_is_seeded(stage):
    kw: dict[str, Any] = dict(pm_floor_deg=25.0, duration_s=3.0, maxiter=2, popsize=4, seed=3)
    a = tune_cglp(stage, **kw)
    b = tune_cglp(stage, **kw)
    assert a.best is not None and a.best.phase_margin_deg is not None and a.best.phase_margin_deg >= 25.0
    assert [t.rms for t in a.trajectory] == [t.rms for t in b.trajectory]  # seeded
    feasible_rms = [t.rms for t in a.trajectory if t.feasible]
    assert None not in feasible_rms  # a feasible design was simulated stably
    assert a.best.rms == min(x for x in feasible_rms if x is not None)
    assert a.params["w_r_rad_s"] == a.best.w_r_rad_s
    # the best design's RMS is what a fresh simulation gives
    c = preset("cglp_pi2d", w_r_rad_s=a.best.w_r_rad_s, gamma=a.best.gamma)
    r = simulate([c], stage, Scenario("noise", "disturbance", rms=0.01, duration_s=3.0, seed=3), max_points=10)[0]
    assert r.metrics["rms"] == pytest.approx(a.best.rms, rel=1e-12)
    assert a.baseline is not None
    assert a.baseline.phase_margin_deg == pytest.approx(20.61, abs=0.01) and not a.baseline.feasible
