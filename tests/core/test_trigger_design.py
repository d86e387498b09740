"""The reset-trigger design helper (core/trigger_design.py) on PI(CI)D and the stage, numbers measured."""

from __future__ import annotations

import numpy as np
import pytest

from resetlab.core import trigger_design as td
from resetlab.core.errors import ResetLabError
from resetlab.core.plants import stage_plant
from resetlab.core.presets import preset

BAND = (5.0, 20.0)


@pytest.fixture(scope="module")
def proposal() -> td.TriggerProposal:
    return td.propose(preset("picid"), stage_plant(), BAND)


def test_the_filters_have_unity_dc_gain_and_their_phase_at_the_corner():
    for kind in td.KINDS:
        num, den = td.trigger_tf(kind, 12.0)
        assert num[-1] / den[-1] == pytest.approx(1.0, rel=1e-15)
    w = 2 * np.pi * 12.0
    num, den = td.trigger_tf("lag", 12.0)
    assert np.degrees(np.angle(np.polyval(num, 1j * w) / np.polyval(den, 1j * w))) == pytest.approx(-45.0, abs=1e-12)
    num, den = td.trigger_tf("lead", 12.0)
    peak = np.sqrt(td.LEAD_RATIO) * w  # the lead's largest phase, asin((N - 1) / (N + 1)) = 54.9° for N = 10
    phase = np.degrees(np.angle(np.polyval(num, 1j * peak) / np.polyval(den, 1j * peak)))
    assert phase == pytest.approx(np.degrees(np.arcsin(9 / 11)), abs=1e-12)
    with pytest.raises(ResetLabError, match="kind must be lead or lag"):
        td.trigger_tf("notch", 1.0)


def test_picid_resets_too_often_without_a_trigger(proposal):
    """The untriggered loop at 5-20 Hz: the prediction counts 10 zero crossings of e per period (6 at 20 Hz), the
    simulated loop 30 at 5 Hz down to 10 at 15-20 Hz."""
    p = proposal
    assert [b.freq_hz for b in p.points] == pytest.approx(np.geomspace(5, 20, 6).tolist())
    assert [b.predicted_resets_before for b in p.points] == [10, 10, 10, 10, 10, 6]
    assert [round(b.simulated_resets_before) for b in p.points] == [30, 22, 18, 14, 10, 10]


def test_the_proposal_restores_two_resets_per_period_and_lowers_the_peak(proposal):
    p = proposal
    assert p.restores_two_resets and p.candidates == 2 * td.corner_grid_hz(BAND).size == 76
    assert [b.predicted_resets_after for b in p.points] == [2] * 6
    assert all(abs(b.simulated_resets_after - 2) < 0.05 for b in p.points), [b.simulated_resets_after for b in p.points]
    # the simulated error peak per unit input falls at every frequency of the band (measured: by 5-18 dB)
    drops = [b.simulated_peak_db_before - b.simulated_peak_db_after for b in p.points]
    assert min(drops) > 3.0, drops
    assert "twice per period at every one of 16 frequencies" in p.note
    assert "the simulated loop resets twice per period at every reported frequency" in p.note


def test_the_proposal_is_the_middle_of_the_restoring_candidates_with_the_smallest_phase_change(proposal):
    """On PI(CI)D every lag from 0.05 Hz to 2.07 Hz restores two resets and shifts the DF phase at ω_c by -2.26° to
    -2.45°: all within the tolerance, so the middle corner (0.279 Hz), not the nearly-integrating 0.05 Hz."""
    restoring = [c for c in proposal.searched if c.excess_resets == 0]
    assert {c.kind for c in restoring} == {"lag"} and len(restoring) == 14
    corners = sorted(c.corner_hz for c in restoring)
    assert corners[0] == pytest.approx(0.05) and corners[-1] == pytest.approx(2.07, rel=1e-3)
    smallest = min(abs(c.df_phase_change_deg) for c in restoring)
    assert smallest == pytest.approx(2.26, abs=0.01)
    assert abs(proposal.df_phase_change_deg) <= smallest + td.PHASE_TOLERANCE_DEG
    assert proposal.kind == "lag" and proposal.corner_hz == pytest.approx(corners[6]) == pytest.approx(0.279, rel=1e-3)
    assert td.choose(restoring) is next(c for c in restoring if c.corner_hz == proposal.corner_hz)


def test_no_lead_restores_two_resets_on_picid_and_the_note_says_so():
    p = td.propose(preset("picid"), stage_plant(), BAND, kind="lead", simulate=False)
    assert not p.restores_two_resets and p.kind == "lead"
    best = min(c.excess_resets for c in p.searched)
    assert best > 0 and p.note.startswith("no first-order lead of the 38 searched restores two resets per period")
    assert f"({best:g} over 16 frequencies)" in p.note
    assert all(np.isnan(b.simulated_resets_after) for b in p.points)  # not simulated


def test_bad_bands_and_controllers_are_refused_by_field():
    plant, c = stage_plant(), preset("picid")
    for band, words in [
        ((20.0, 5.0), "f_lo_hz < f_hi_hz"),
        ((0.01, 1.0), "within 0.1 Hz to 2000 Hz"),
        ((1.0, 1000.0), "at most 2 decades"),
        ((1.0,), "band_hz must be"),
    ]:
        with pytest.raises(ResetLabError, match=words) as info:
            td.propose(c, plant, band)
        assert info.value.field == "band_hz"
    with pytest.raises(ResetLabError, match="no reset") as info:
        td.propose(preset("pid"), plant, BAND)
    assert info.value.field == "controller"
