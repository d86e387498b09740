"""The block-diagonal evaluation: clusters of eigenvalues, parameter sweeps across cluster changes, the compiled
cluster exponential."""

import numpy as np
import pytest
from numerics import mp_hosidf, rel_norm_err, whole_system

from resetlab.core import describing, spectral
from resetlab.core.presets import preset, structure


def test_nearly_parallel_eigenvectors_are_one_cluster():
    # the band-pass reset factor alone: eigenvalues 0 and -w_b/3000 (twice each) with nearly parallel eigenvectors.
    # Split into two blocks, the decomposition lost 6 digits of its small 3rd harmonic at 1 kHz (1.4e-6).
    sys = whole_system(structure("c_lpf").split_linear_tail[0].compile())
    assert [len(cl.T) for cl in spectral.decompose(sys).clusters] == [4]
    w = 2 * np.pi * 1000.0
    exact = mp_hosidf(sys, w, 3)
    assert abs(describing.hosidf_w(sys, np.array([w]), [3])[0, 0] - exact) <= 1e-12 * abs(exact)


@pytest.mark.parametrize(
    "pid,params",
    [
        ("cglp_pi2d", {"w_r_rad_s": 20.0}),
        ("cglp_pi2d", {"w_r_rad_s": 100.0}),
        ("cglp_pi2d", {"w_r_rad_s": 8000.0}),
        ("cglp_pi2d", {"gamma": 0.5}),
        ("cglp_pi2d", {"gamma": -0.5}),
        ("c_lpf", {"w_b_rad_s": 1.0}),
        ("c_ibhpf", {"w_b_rad_s": 100.0}),
        ("picid", {"w_i2_rad_s": 2000.0}),
        ("c_hpf", {"w_b_rad_s": 1e-3}),
    ],
)
def test_parameter_sweeps_stay_accurate(pid, params):
    # moving a slider merges or splits pole clusters (e.g. the CgLp lag pole next to the integrators):
    # the decomposition must stay accurate and never overflow at low frequencies
    sys = preset(pid, **params).system
    w = 2 * np.pi * np.logspace(-2, 4, 120)
    fast = describing.hosidf_w(sys, w, [1, 3])
    for i, n in enumerate((1, 3)):
        assert rel_norm_err(fast[i], describing.hosidf_reference(sys, w, n)) < 1e-9, (pid, params, n)
