"""A controller: a reset state space with a name, its block diagram and its normalisation request."""

import numpy as np
import pytest

from resetlab.core import loop
from resetlab.core.blocks import state_space, tf
from resetlab.core.controller import Controller, as_system
from resetlab.core.describing import hosidf
from resetlab.core.plants import tf_plant

CLEGG = tf([1], [1, 0], reset=0)  # Clegg integrator: 1/s, full reset


def test_from_block_compiles_the_diagram_and_keeps_it():
    c = Controller.from_block(CLEGG, name="CI", id="ci")
    assert (c.name, c.id, c.structure) == ("CI", "ci", CLEGG)
    f = np.array([0.5, 20.0, 300.0])
    w = 2 * np.pi * f
    # DF of the Clegg integrator (1/jw)(1 + j 4/pi) (DESIGN.md)
    np.testing.assert_allclose(hosidf(c.system, f, 1), (1 + 4j / np.pi) / (1j * w), rtol=1e-13)
    assert c.structure_dict() == {"tf": {"num": [1.0], "den": [1.0, 0.0]}, "reset": 0.0}


def test_defaults():
    c = Controller(state_space([[0.0]], [[1.0]], [[2.0]], [[0.5]]))
    assert (c.name, c.id, c.structure, c.normalize, c.w_c_rad_s, c.params) == (
        "controller",
        None,
        None,
        False,
        942.0,
        {},
    )
    assert c.structure_dict() is None


def test_with_options_is_a_copy_sharing_the_system():
    c = Controller.from_block(CLEGG)
    d = c.with_options(normalize=True, w_c_rad_s=500.0, name="normalised CI")
    assert (d.normalize, d.w_c_rad_s, d.name) == (True, 500.0, "normalised CI")
    assert (c.normalize, c.w_c_rad_s, c.name) == (False, 942.0, "controller")
    assert d.system is c.system and d.structure is c.structure


def test_normalisation_puts_the_df_loop_at_0db_at_w_c():
    # on P = 1 the normalised Clegg integrator is k/jw (1 + 4j/pi) with |.| = 1 at w_c: k = w_c / sqrt(1 + 16/pi^2)
    w_c = 250.0
    c = Controller.from_block(CLEGG, normalize=True, w_c_rad_s=w_c)
    _, k = loop.scaled_system(c, tf_plant([1.0], [1.0]))
    assert k == pytest.approx(w_c / np.sqrt(1 + 16 / np.pi**2), rel=1e-13)
    _, k_off = loop.scaled_system(c.with_options(normalize=False), tf_plant([1.0], [1.0]))
    assert k_off == 1.0


def test_as_system_accepts_the_three_forms():
    c = Controller.from_block(CLEGG)
    assert as_system(c) is c.system
    raw = state_space([[0.0]], [[1.0]], [[1.0]], [[0.0]], [0.0])
    assert as_system(raw) is raw
    compiled = as_system(CLEGG)
    assert compiled.structure is CLEGG and compiled.reset == raw.reset
    for name in "ABCD":
        np.testing.assert_array_equal(getattr(compiled, name), getattr(raw, name))
    with pytest.raises(TypeError, match="expected a Controller, Block or ResetStateSpace, got int"):
        as_system(3)  # type: ignore[arg-type]  # the wrong type on purpose
