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
    assert md.count("| CgLp-PI²D |") == 2 and "248.43" in md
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
