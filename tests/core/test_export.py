"""The exported C controller, compiled with gcc, reproduces the simulator's controller output."""

import dataclasses
import shutil
import subprocess

import numpy as np
import pytest

import resetlab
from resetlab.core.export import comment_text, export_controller
from resetlab.core.presets import preset
from resetlab.core.simulate import Scenario, simulate

pytestmark = pytest.mark.skipif(shutil.which("gcc") is None, reason="gcc not installed")

DRIVER = r"""
#include <stdio.h>
#include "ctl.h"
int main(void) {
    ctl_state_t s; double e; ctl_init(&s);
    while (scanf("%lf", &e) == 1) printf("%.17g\n", ctl_step(&s, e));
    fprintf(stderr, "%lu\n", s.resets);
    return 0;
}
"""


W = 2 * np.pi
TRIGGERS = {
    "untriggered": (None, 0.0),
    "lead+interval": (resetlab.tf([1 / (W * 3), 1], [1 / (W * 300), 1]), 2e-3),
    "lowpass2": (resetlab.tf([(W * 15) ** 2], [1, 1.4 * W * 15, (W * 15) ** 2]), 0.0),
    "interval": (None, 1.5e-3),
}


@pytest.mark.parametrize("trigger", list(TRIGGERS), ids=list(TRIGGERS))
@pytest.mark.parametrize("pid", ["cglp_pi2d", "picid", "c_hpf", "pid"])
def test_c_export_matches_the_simulator(tmp_path, stage, pid, trigger):
    reset_trigger, interval = TRIGGERS[trigger]
    c = preset(pid, reset_trigger=reset_trigger)
    ex = export_controller(c, stage, 10_000.0, name="ctl", min_reset_interval_s=interval)
    (tmp_path / "ctl.h").write_text(ex.header)
    (tmp_path / "ctl.c").write_text(ex.source)
    (tmp_path / "main.c").write_text(DRIVER)
    subprocess.run(
        [
            "gcc",
            "-std=c99",
            "-O2",
            "-Wall",
            "-Werror",
            "-pedantic",
            "-o",
            str(tmp_path / "ctl"),
            str(tmp_path / "main.c"),
            str(tmp_path / "ctl.c"),
        ],
        check=True,
    )
    sc = Scenario("noise", "disturbance", rms=0.05, duration_s=0.5, seed=4)
    r = simulate([c], stage, sc, max_points=None, min_reset_interval_s=interval)[0]
    e, u = r.e, r.u
    assert e is not None and u is not None
    run = subprocess.run(
        [str(tmp_path / "ctl")], input="\n".join(f"{v:.17g}" for v in e), capture_output=True, text=True, check=True
    )
    u_c = np.array(run.stdout.split(), float)
    assert u_c.size == e.size
    assert np.max(np.abs(u_c - u)) <= 1e-9 * np.max(np.abs(u))
    assert int(run.stderr.strip()) == (r.metrics["resets"] if c.system.reset_indices.size else int(run.stderr.strip()))
    assert ex.json["gain_scale"] == pytest.approx(r.gain_scale) and ex.json["fs_hz"] == 10_000.0
    assert ex.json["hold_samples"] == round(interval * 10_000.0) and ex.json["min_reset_interval_s"] == interval
    assert (ex.json["trigger"] is None) == (reset_trigger is None)
    trig = c.system.trigger
    if trig is not None:
        assert ex.json["trigger"]["n_states"] == trig.n_states
        assert len(ex.json["Ad"]) == c.system.n_states + trig.n_states


def test_export_validates_the_name(stage):
    from resetlab.core.errors import ResetLabError

    with pytest.raises(ResetLabError, match="C identifier"):
        export_controller(preset("pid"), stage, name="9lives")


HOSTILE = 'PID */\nint evil(void){return system("id");}\n/*'


def test_a_hostile_controller_name_stays_a_comment(tmp_path, stage):
    pid = preset("pid")
    c = dataclasses.replace(pid, name=HOSTILE)
    ex = export_controller(c, stage, name="ctl")
    assert "evil" in ex.header and "*/\nint evil" not in ex.header  # kept as text, inside the comment
    (tmp_path / "ctl.h").write_text(ex.header)
    (tmp_path / "ctl.c").write_text(ex.source)
    obj = tmp_path / "ctl.o"
    subprocess.run(
        ["gcc", "-std=c99", "-Wall", "-Werror", "-pedantic", "-c", "-o", str(obj), str(tmp_path / "ctl.c")], check=True
    )
    symbols = subprocess.run(["nm", "-g", "--defined-only", str(obj)], capture_output=True, text=True, check=True)
    assert sorted(line.split()[-1] for line in symbols.stdout.splitlines()) == ["ctl_init", "ctl_step"]
    assert ex.json["controller"] == HOSTILE  # JSON escapes it


@pytest.mark.parametrize("text", ["a */ b", "a /* b", "a **// b", "x\n*/y", "*//*/"])
def test_comment_text_cannot_close_or_open_a_comment(text):
    safe = comment_text(text)
    assert "*/" not in safe and "/*" not in safe and "\n" not in safe
