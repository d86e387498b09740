"""The vibration matrix: Table 1 data, homogeneity, and linear predictions against |S| ratios."""

import subprocess
import sys

import numpy as np
import pytest

from resetlab.core import loop
from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, simulate
from resetlab.core.table1 import MEASURED, table_csv, table_markdown, vibration_table


def test_measured_table_is_the_papers():
    assert MEASURED["pid"]["reference"][0.5] == (5.04, 15)
    assert MEASURED["cglp_pi2d"]["disturbance"][20.0] == (248.43, 337)
    assert MEASURED["c_ibhpf"]["disturbance"][0.5] == (11.07, 51)
    assert len(MEASURED) == 8 and all(len(v[t]) == 3 for v in MEASURED.values() for t in v)


def test_reset_loop_is_homogeneous(stage):
    a = simulate([preset("picid")], stage, Scenario("sine", "disturbance", 1.0, 10.0, duration_s=1.0), max_points=None)[
        0
    ]
    b = simulate([preset("picid")], stage, Scenario("sine", "disturbance", 2.5, 10.0, duration_s=1.0), max_points=None)[
        0
    ]
    assert a.e is not None and b.e is not None
    np.testing.assert_allclose(b.e, 2.5 * a.e, rtol=1e-9, atol=1e-12 * np.abs(b.e).max())


@pytest.fixture(scope="module")
def cells():
    return vibration_table(duration_s=6.0)


def test_pid_is_scaled_to_the_measurement_and_linear_ratios_follow_sensitivity(cells, stage):
    by = {(c.preset, c.target, c.freq_hz): c for c in cells}
    assert len(cells) == 48
    for tg in ("reference", "disturbance"):
        for f in (0.5, 10.0, 20.0):
            assert by[("pid", tg, f)].predicted_rms == pytest.approx(MEASURED["pid"][tg][f][0], rel=1e-12)
    # PI²D and PID are linear: for a reference the error ratio is |S_pi2d / S_pid| (continuous model, 1 %)
    w = np.array([2 * np.pi * 10.0])
    S = {}
    for pid in ("pid", "pi2d"):
        sys, _ = loop.scaled_system(preset(pid), stage)
        S[pid] = abs(1 / (1 + loop.df_loop(sys, stage, w)[0]))
    assert by[("pi2d", "reference", 10.0)].predicted_rms_ratio == pytest.approx(S["pi2d"] / S["pid"], rel=0.01)
    assert all(c.stable for c in cells if c.freq_hz >= 10)


def test_table_renderings(cells):
    md = table_markdown(cells)
    flagged = sum(1 for c in cells if c.flag and c.preset == "cglp_pi2d")  # its rows in the flags table
    assert md.count("| CgLp-PI²D |") == 2 + flagged and "248.43" in md
    csv = table_csv(cells).splitlines()
    assert len(csv) == 49 and csv[0].startswith("preset,target,freq_hz")


def test_cli_table_csv():
    out = subprocess.run(
        [sys.executable, "-m", "resetlab", "table", "--csv", "--duration-s", "3"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout.splitlines()
    assert len(out) == 49


def _cell(pred_ratio, meas_ratio):
    from resetlab.core.table1 import Cell

    return Cell("picid", "reference", 10.0, 1.0, 1.0, 2.0, 1.0, 2.0, pred_ratio, meas_ratio, 1.0, 1.0, True)


def test_a_cell_outside_three_times_is_flagged_with_the_simulated_reason_and_one_inside_is_not():
    from resetlab.core.table1 import cell_flag

    chatter = {"resets_in_window": 500, "rms": 1.0, "max": 1.5, "hidden_state_drift": False}
    assert cell_flag(_cell(0.9, 0.31), chatter, 50.0, 0.05) is None  # 2.9× off: inside
    assert cell_flag(_cell(0.31, 0.9), chatter, 50.0, 0.05) is None
    flag = cell_flag(_cell(1.0, 0.32), chatter, 50.0, 0.05)  # 3.1× off
    assert flag is not None and "10 resets per period" in flag and "encoder" not in flag
    drift = {"resets_in_window": 100, "rms": 1.0, "max": 20.0, "hidden_state_drift": True, "hidden_state_ratio": 1e3}
    flag = cell_flag(_cell(55.0, 1.0), drift, 50.0, 0.05)
    assert flag is not None and "hidden state drifts" in flag and "bursts" in flag and "resets per period" not in flag
    flag = cell_flag(_cell(0.02, 0.8), {"resets_in_window": 0, "rms": 1.0, "max": 1.4}, 50.0, 0.0086)
    assert flag is not None and "below the encoder floor" in flag
    assert cell_flag(_cell(0.02, 0.8), {"resets_in_window": 0, "rms": 1.0, "max": 1.4}, 50.0, 0.05) == (
        "model 0.025× measured: no cause found in the simulation"
    )


def test_flags_of_the_matrix(cells):
    by = {(c.preset, c.target, c.freq_hz): c for c in cells}
    for c in cells:
        off = c.predicted_rms_ratio / c.measured_rms_ratio
        assert (c.flag is not None) == (not 1 / 3 <= off <= 3), (c.preset, c.target, c.freq_hz, off)
    # PI²D at 0.5 Hz reference: the model's 9 nm RMS is below what the 100 nm encoder resolves
    assert "encoder floor" in by[("pi2d", "reference", 0.5)].flag
    assert by[("pid", "reference", 0.5)].flag is None and by[("picid", "disturbance", 10.0)].flag is None
    assert "| flag |" in table_markdown(cells) and table_csv(cells).splitlines()[0].endswith(",stable,flag")
