"""The vibration-spectrum tuner of CgLp-PI²D: the phase-margin floor, seeding, and its best design re-simulated."""

from typing import Any

import pytest

from resetlab.core.errors import ResetLabError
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


def test_an_infeasible_baseline_is_reported_with_its_margin(stage):
    """The paper's design has PM 20.6° < 25°: the result says so, by how much, and why the best has a higher rms."""
    r = tune_cglp(stage, pm_floor_deg=25.0, duration_s=3.0, maxiter=2, popsize=4, seed=3)
    assert r.baseline is not None and not r.baseline.feasible
    assert r.baseline_pm_shortfall_deg == pytest.approx(25.0 - 20.61, abs=0.01)
    assert r.outcome == "feasible_found" and r.best is not None and r.best.feasible
    assert r.best.rms is not None and r.baseline.rms is not None and r.best.rms > r.baseline.rms
    assert "infeasible: its PM is 20.6°, 4.39° below the 25° floor" in r.reasons[0]
    assert "higher than the baseline's" in r.reasons[1]
    # two generations are not enough to converge: the iteration limit is named in words, not scipy's message
    assert r.stop_reason == "iteration_limit" and "iteration limit (2 generations" in r.reasons[-1]
    assert "Maximum number of iterations" not in r.message and r.message == " ".join(r.reasons)


def test_a_feasible_baseline_no_design_beats_is_kept(stage):
    """With a 15° floor the paper's design (γ = 0, on γ's lower bound) is feasible and the best of this short run."""
    r = tune_cglp(stage, pm_floor_deg=15.0, duration_s=3.0, maxiter=2, popsize=4, seed=3)
    assert r.baseline is not None and r.baseline.feasible and r.baseline_pm_shortfall_deg is None
    assert r.outcome == "baseline_kept" and r.best is r.baseline
    assert r.params["w_r_rad_s"] == r.baseline.w_r_rad_s and r.params["gamma"] == 0.0
    baseline_rms = r.baseline.rms
    assert baseline_rms is not None
    assert all(t.rms is None or t.rms >= baseline_rms for t in r.trajectory if t.feasible)
    assert r.active_constraints == ["gamma_lower"]
    assert "the baseline is kept" in r.reasons[0] and "γ's lower search bound" in r.reasons[1]


def test_the_pm_floor_is_named_active_only_when_the_best_sits_on_it(stage):
    """This search's best has PM 33.0° for a 29.5° floor (interior) and 32.9° for a 32° floor (on the floor)."""
    kw: dict[str, Any] = dict(duration_s=3.0, maxiter=3, popsize=4, seed=3)
    free = tune_cglp(stage, pm_floor_deg=29.5, **kw)
    assert free.best is not None and free.best.phase_margin_deg == pytest.approx(32.98, abs=0.01)
    assert free.active_constraints == [] and "No constraint is active at the best" in free.reasons[2]
    held = tune_cglp(stage, pm_floor_deg=32.0, **kw)
    assert held.best is not None and held.best.phase_margin_deg == pytest.approx(32.95, abs=0.01)
    assert held.active_constraints == ["pm_floor"]
    assert "Active at the best: the PM floor (PM 32.9° against 32°" in held.reasons[2]


def test_a_stop_keeps_the_best_so_far(stage):
    """should_stop is asked before each evaluation after the baseline's: stopping after 5 keeps 5 and says why."""
    tried: list[int] = []

    def stop():
        tried.append(1)
        return "cancelled" if len(tried) > 5 else None

    r = tune_cglp(stage, pm_floor_deg=15.0, duration_s=2.0, maxiter=4, popsize=4, seed=3, should_stop=stop)
    assert r.stop_reason == "cancelled" and len(r.trajectory) == 6  # the baseline and five more
    assert r.best is not None and r.best.rms == min(t.rms for t in r.trajectory if t.feasible and t.rms is not None)
    assert r.reasons[-1] == "Cancelled after 6 designs: the best so far is kept."


@pytest.mark.parametrize("floor", [-5.0, 0.0, 90.0])
def test_the_pm_floor_must_lie_in_0_to_90_degrees(stage, floor):
    with pytest.raises(ResetLabError, match=r"PM floor must be in \(0°, 90°\)") as raised:
        tune_cglp(stage, pm_floor_deg=floor, duration_s=1.0, maxiter=1, popsize=3)
    assert raised.value.field == "pm_floor_deg"
