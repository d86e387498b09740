import numpy as np

from resetlab.core import steadystate


def test_extrapolation_finds_the_fixed_point_of_an_affine_map_with_three_slow_modes():
    rng = np.random.default_rng(3)
    V = rng.normal(size=(6, 6))
    r, i = 0.9, 0.2  # a slow real mode and a slow complex pair (as C(IbHPF)'s), three modes gone after one step
    lam = np.zeros((6, 6))
    lam[0, 0], lam[1:3, 1:3] = 0.97, [[r, i], [-i, r]]
    M = V @ lam @ np.linalg.inv(V)
    c = rng.normal(size=6)
    fixed = np.linalg.solve(np.eye(6) - M, c)
    x = rng.normal(size=6)
    X = []
    for _ in range(steadystate.RRE_STATES + 1):
        x = M @ x + c
        X.append(x)
    X = np.array(X[1:])
    w = rng.normal(size=6)
    Y = np.stack([X @ w, X @ w + 1.0], axis=1)  # affine measures of the states
    s, jump, change = steadystate._extrapolate(X, Y)
    np.testing.assert_allclose(s, fixed, rtol=1e-8, atol=1e-8 * np.abs(fixed).max())
    assert jump > 0.01  # the last state is still far from it: 0.97⁵ of the first distance is left
    y_fixed = np.array([fixed @ w, fixed @ w + 1.0])
    np.testing.assert_allclose(change, np.abs(y_fixed / Y[-1] - 1).max(), rtol=1e-6)


def test_extrapolation_of_states_that_repeat_changes_nothing():
    X = np.tile(np.array([1.0, -2.0, 0.5]), (steadystate.RRE_STATES, 1))
    Y = np.ones((steadystate.RRE_STATES, 2))
    s, jump, change = steadystate._extrapolate(X, Y)
    np.testing.assert_array_equal(s, X[-1])
    assert jump == 0.0 and change == 0.0
