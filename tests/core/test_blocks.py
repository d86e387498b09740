"""Block composition, reset placement, realisation, JSON round trip, leaf responses and the reset state space."""

import control
import numpy as np
import pytest

from resetlab.core import blocks as b
from resetlab.core.describing import hosidf_w
from resetlab.core.errors import InvalidSystemError
from resetlab.core.presets import PRESETS, structure

W = 2 * np.pi * np.logspace(-2, 4, 200)


def test_series_parallel_equal_python_control_composition():
    g1 = b.tf([2.0, 3.0], [1.0, 4.0, 5.0])
    g2 = b.tf([1.0], [0.01, 1.0])
    g3 = b.tf([5.0, 0.0], [1.0, 2.0])
    blk = b.series(g1, b.parallel(g2, g3), b.gain(0.7))
    ref = control.series(g1.sys, control.parallel(g2.sys, g3.sys), 0.7)
    got = hosidf_w(blk.compile(), W, [1])[0]
    np.testing.assert_allclose(got, ref(1j * W), rtol=1e-12)


def test_realisation_is_python_controls():
    """blocks realises num/den with scipy's tf2ss directly; python-control's ss(tf(...)) must give the same matrices
    (static gains without states), for every leaf of the presets and random proper transfer functions."""
    rng = np.random.default_rng(7)
    cases = {(lf.num, lf.den) for pid in PRESETS for lf in _leaves(structure(pid)) if lf.num is not None}
    for _ in range(100):
        order = int(rng.integers(0, 4))
        num = b._poly(rng.normal(size=int(rng.integers(1, order + 2))), "num")
        cases.add((tuple(num.tolist()), tuple(b._poly(rng.normal(size=order + 1), "den").tolist())))
    cases |= {((0.0,), (1.0, 2.0)), ((3.0,), (2.0,)), ((0.0,), (5.0,))}
    assert any(len(den) == 1 for _, den in cases) and len(cases) > 100
    for num, den in cases:
        ref = control.ss(control.tf(list(num), list(den)))
        n = ref.nstates
        want = (
            np.reshape(ref.A, (n, n)),
            np.reshape(ref.B, (n, 1)),
            np.reshape(ref.C, (1, n)),
            np.reshape(ref.D, (1, 1)),
        )
        for got, exp in zip(b._realise_tf(num, den), want, strict=True):
            np.testing.assert_array_equal(got, exp, err_msg=f"{num}/{den}")


def _leaves(block):
    if isinstance(block, b.LTIBlock):
        yield block
    for child in getattr(block, "blocks", ()):
        yield from _leaves(child)


def test_reset_marks_land_on_the_right_states():
    blk = b.series(
        b.tf([1], [1, 1]), b.parallel(b.gain(1.0), b.tf([3], [1, 0], reset=0.2)), b.tf([1], [1, 2, 3], reset=0.0)
    )
    sys = blk.compile()
    assert sys.reset == (None, 0.2, 0.0, 0.0)
    np.testing.assert_array_equal(sys.reset_indices, [1, 2, 3])
    np.testing.assert_array_equal(np.diag(sys.reset_matrix), [1, 0.2, 0, 0])
    # a composite mark resets every state inside it
    assert b.series(b.tf([1], [1, 1]), b.tf([1], [1, 0]), reset=0.5).compile().reset == (0.5, 0.5)


def test_block_json_round_trip():
    blk = structure("cglp_pi2d")
    back = b.from_dict(blk.to_dict())
    s1, s2 = blk.compile(), back.compile()
    assert s1.reset == s2.reset
    np.testing.assert_allclose(hosidf_w(s2, W, [1, 3]), hosidf_w(s1, W, [1, 3]), rtol=1e-12)


@pytest.mark.parametrize(
    "num,den,msg",
    [
        ([1, 0, 0], [1, 1], "improper"),
        ([1], [0, 0], "den is zero"),
        ([np.nan], [1, 1], "non-finite"),
        ([], [1], "non-empty"),
    ],
)
def test_bad_transfer_functions(num, den, msg):
    with pytest.raises(InvalidSystemError, match=msg):
        b.tf(num, den)


def test_bad_state_spaces():
    with pytest.raises(InvalidSystemError, match="one entry per state"):
        b.state_space([[0]], [[1]], [[1]], [[0]], [0, 0])
    with pytest.raises(InvalidSystemError, match="gamma"):
        b.state_space([[0]], [[1]], [[1]], [[0]], [1.5])
    with pytest.raises(InvalidSystemError, match="B must be"):
        b.state_space([[0, 1], [0, 0]], [[1]], [[1, 0]], [[0]])
    with pytest.raises(InvalidSystemError, match="without states"):
        b.gain(2.0).with_reset(0.0).compile()


def test_state_space_leaf_response_and_its_poles():
    from resetlab.core.blocks import ss_block

    leaf = ss_block([[0.0, 1.0], [-400.0, -4.0]], [[0], [1]], [[400.0, 0]], [[0.5]])
    s = 1j * np.array([[3.0, 20.0], [50.0, 1e3]])
    expected = 400 / (s**2 + 4 * s + 400) + 0.5
    np.testing.assert_allclose(leaf.freqresp(s), expected, rtol=1e-13)
    undamped = ss_block([[0.0, 1.0], [-400.0, 0.0]], [[0], [1]], [[400.0, 0]], [[0]])
    got = undamped.freqresp(np.array([10j, 20j, 30j]))  # a pole at 20 rad/s
    assert np.isinf(got[1]) and np.allclose(got[[0, 2]], 400 / (400 - np.array([100.0, 900.0])))
    with pytest.raises(ValueError, match="reset"):
        b.tf([1], [1, 0], reset=0).freqresp(np.array([1j]))


def test_system_arrays_are_read_only_private_copies():
    A = np.array([[0.0, 1.0], [-4.0, -2.0]])
    C = np.array([[1.0, 0.5]])
    sys = b.state_space(A, [[0.0], [1.0]], C, [[0.1]], [0.0, None])
    for name in ("A", "B", "C", "D", "reset_matrix", "reset_indices"):
        arr = getattr(sys, name)
        with pytest.raises(ValueError, match="read-only"):
            arr[(0,) * arr.ndim] = 5
    # the caller's arrays are neither frozen nor shared: editing them leaves the system as built
    A[0, 0], C[0, 1] = 7.0, 9.0
    assert sys.A[0, 0] == 0.0 and sys.C[0, 1] == 0.5
    compiled = b.series(b.tf([1], [1, 0], reset=0), b.tf([2.0], [1.0, 3.0])).compile()
    with pytest.raises(ValueError, match="read-only"):
        compiled.A[1, 1] = 0.0
    assert not compiled.scaled(2.0).C.flags.writeable


def test_content_key_is_the_content_once():
    a = b.series(b.tf([1], [1, 0], reset=0.2), b.tf([3.0], [1.0, 5.0])).compile()
    again = b.series(b.tf([1], [1, 0], reset=0.2), b.tf([3.0], [1.0, 5.0])).compile()
    assert a is not again and a.content_key == again.content_key and hash(a.content_key) == hash(again.content_key)
    assert a.content_key is a.content_key  # computed once per system
    # the block diagram is not part of the content: the bare matrices have the same key
    assert b.state_space(a.A, a.B, a.C, a.D, a.reset).content_key == a.content_key
    gamma = b.series(b.tf([1], [1, 0], reset=0.5), b.tf([3.0], [1.0, 5.0])).compile()
    pole = b.series(b.tf([1], [1, 0], reset=0.2), b.tf([3.0], [1.0, 6.0])).compile()
    keys = {a.content_key, gamma.content_key, pole.content_key, a.scaled(2.0).content_key}
    assert len(keys) == 4


def test_scaled_system_remembers_its_base_and_is_checked():
    base = b.tf([2.0], [1.0, 3.0], reset=0.0).compile()
    k = 2.5
    s = base.scaled(k)
    assert s.scaled_from == (base, k) and s.reset == base.reset
    np.testing.assert_array_equal(s.C, k * base.C)
    np.testing.assert_array_equal(s.D, k * base.D)
    with pytest.raises(InvalidSystemError, match="scaled_from"):
        b.ResetStateSpace(base.A, base.B, 3.0 * base.C, k * base.D, base.reset, scaled_from=(base, k))
