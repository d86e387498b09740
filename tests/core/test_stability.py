"""The H_beta certificate on known cases."""

import pytest

import resetlab
from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, simulate
from resetlab.core.stability import TEST_NAME, h_beta

FIRST_ORDER = resetlab.tf_plant([1.0], [1.0, 1.0])


def test_known_stable_reset_loop_is_certified_and_simulates_stably():
    # FORE 2/(s+1) with full reset on 1/(s+1): H_beta holds (first-order loop, Beker et al. 2004 §5)
    c = resetlab.blocks(resetlab.tf([2.0], [1.0, 1.0], reset=0.0))
    cert = h_beta(c, FIRST_ORDER)
    assert cert.verdict == "certified" and cert.base_linear_stable and cert.test == TEST_NAME
    assert cert.beta is not None and len(cert.beta) == 1
    r = simulate([c], FIRST_ORDER, Scenario("step", duration_s=20.0), max_points=None)[0]
    assert r.e is not None
    assert r.stable and abs(r.e[-1] - 1 / 3) < 1e-3  # e -> 1/(1 + 2) as for the linear loop at DC


def test_known_unstable_loop_is_not_certified(stage):
    c = preset("pid", k_p=30.0, normalize=False)  # GM 6.3 dB exceeded: the linear loop diverges
    cert = h_beta(c, stage)
    assert cert.verdict == "not certified" and cert.base_linear_stable is False and "unstable" in cert.detail
    assert simulate([c], stage, Scenario("step", duration_s=1.0))[0].stable is False


def test_presets_report_which_test_and_why(stage):
    pid = h_beta(preset("pid"), stage)
    assert pid.verdict == "certified" and "Padé approximant of order 3" in " ".join(pid.assumptions)
    band = h_beta(preset("c_lpf"), stage)
    assert band.verdict == "not certified" and "marginal mode" in band.detail  # two integrators, one hidden
    cglp = h_beta(preset("cglp_pi2d"), stage)
    assert cglp.base_linear_stable and cglp.verdict in ("certified", "not certified") and "t*" in cglp.detail


def test_frd_plant_is_refused():
    with pytest.raises(resetlab.PlantError):
        h_beta(preset("pid"), resetlab.frd_plant([1.0, 2.0], [1.0, 1.0]))
