"""The CgLp design helper: a target phase lead at the bandwidth by w_r or gamma."""

import pytest

from resetlab.core import loop
from resetlab.core.design import cglp_lead_deg, solve_cglp
from resetlab.core.errors import ResetLabError
from resetlab.core.presets import preset


def test_cglp_design_for_a_target_lead(stage):
    d = solve_cglp(11.0, stage, "w_r_rad_s")
    assert d.lead_deg == pytest.approx(11.0, abs=1e-9)
    assert cglp_lead_deg(w_r_rad_s=d.value) == pytest.approx(11.0, abs=1e-9)
    m = loop.margins(preset("cglp_pi2d", w_r_rad_s=d.value), stage)
    assert d.phase_margin_deg == pytest.approx(m.phase_margin_deg, abs=1e-9)
    # 11° of lead recovers the ~11° PI²D lost against PID's 30°
    pi2d_pm = loop.margins(preset("pi2d"), stage).phase_margin_deg
    assert pi2d_pm is not None
    assert d.phase_margin_deg == pytest.approx(pi2d_pm + 11.0, abs=0.1)
    g = solve_cglp(5.0, stage, "gamma")
    assert cglp_lead_deg(gamma=g.value) == pytest.approx(5.0, abs=1e-9)
    with pytest.raises(ResetLabError, match="not reachable"):
        solve_cglp(85.0, stage)
