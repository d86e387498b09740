"""The stage model (K and tau solved from the paper's design statement), transfer-function plants and measured FRFs."""

import numpy as np
import pytest

import resetlab
from resetlab.core import loop
from resetlab.core.errors import InvalidSystemError, PlantError
from resetlab.core.plants import frd_plant, tf_plant
from resetlab.core.presets import preset


def test_stage_model_solves_k_and_tau(stage):
    # DESIGN.md: w_n = 83.574 rad/s, zeta = 0.0200; K ≈ 5.049e4, tau ≈ 0.4848 ms follow from PM 30° at 942 rad/s
    wn = np.sqrt(stage.den[2])
    assert wn == pytest.approx(83.574, abs=1e-3)
    assert stage.den[1] / (2 * wn) == pytest.approx(0.0200, abs=1e-4)
    assert stage.num[0] == pytest.approx(5.049e4, rel=2e-4)
    assert stage.delay_s == pytest.approx(0.4848e-3, rel=2e-4)


def test_pid_on_stage_crosses_at_942_with_pm_30(stage):
    m = resetlab.margins(preset("pid"), stage)
    assert len(m.crossovers) == 1
    assert 2 * np.pi * m.crossovers[0].freq_hz == pytest.approx(942.0, rel=1e-9)
    assert m.crossovers[0].phase_margin_deg == pytest.approx(30.0, abs=1e-6)
    assert m.gain_scale == pytest.approx(1.0, rel=1e-12)


def test_custom_tf_plant_validation():
    with pytest.raises(InvalidSystemError, match="improper"):
        tf_plant([1, 0, 0], [1, 1])
    with pytest.raises(InvalidSystemError, match="delay_s"):
        tf_plant([1], [1, 1], delay_s=-1e-3)
    with pytest.raises(InvalidSystemError, match="non-finite"):
        tf_plant([np.inf], [1, 1])


def test_frd_plant_interpolates_and_refuses_simulation(stage):
    # a power law is a straight line on log-frequency in dB and phase: interpolation is exact there
    f_c = np.logspace(-1, 4, 12)
    power = frd_plant(f_c, 30.0 / (2j * np.pi * f_c) ** 2)
    f_mid = np.sqrt(f_c[:-1] * f_c[1:])
    np.testing.assert_allclose(power.freqresp(2 * np.pi * f_mid), 30.0 / (2j * np.pi * f_mid) ** 2, rtol=1e-12)
    # the stage (lightly damped resonance, delay) from a dense measurement
    f = np.logspace(-1, 4, 20000)
    frd = frd_plant(f, stage.freqresp(2 * np.pi * f))
    f_mid = np.sqrt(f[:-1] * f[1:])[::50]
    np.testing.assert_allclose(frd.freqresp(2 * np.pi * f_mid), stage.freqresp(2 * np.pi * f_mid), rtol=2e-4)
    assert np.isnan(frd.freqresp(np.array([2 * np.pi * 2e4]))).all()
    with pytest.raises(PlantError, match="frequency analysis only"):
        frd.simulation_model()
    m_frd = loop.margins(preset("cglp_pi2d"), frd)
    m_tf = loop.margins(preset("cglp_pi2d"), stage)
    assert m_frd.crossovers[0].phase_margin_deg == pytest.approx(m_tf.crossovers[0].phase_margin_deg, abs=1e-3)
    with pytest.raises(InvalidSystemError, match="increasing"):
        frd_plant([2.0, 1.0], [1.0, 1.0])


def test_frd_refusal_message_is_one_constant():
    from resetlab.core.plants import FRF_NO_TIME_DOMAIN_MODEL, no_time_domain_model

    frd = frd_plant([1.0, 10.0], [1.0, 0.5])
    with pytest.raises(PlantError) as info:
        frd.simulation_model()
    assert str(info.value) == FRF_NO_TIME_DOMAIN_MODEL == no_time_domain_model() and info.value.field == "plant"
    assert FRF_NO_TIME_DOMAIN_MODEL.startswith("a measured FRF has no time-domain model")
    # what the API writes before the reason: "<why>: <reason>"
    assert no_time_domain_model("tuning simulates the loop") == f"tuning simulates the loop: {info.value}"
