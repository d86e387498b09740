"""Typed errors of the core: one base class (a ValueError), the offending field, the frequency of a singularity."""

import numpy as np
import pytest

from resetlab.core import errors
from resetlab.core.describing import check_freq, hosidf
from resetlab.core.errors import (
    InvalidFrequencyError,
    InvalidSystemError,
    PlantError,
    ResetLabError,
    SingularResetError,
    UnstableModeError,
)
from resetlab.core.plants import frd_plant
from resetlab.core.presets import preset


def test_every_domain_error_is_a_resetlab_error_and_a_value_error():
    classes = [InvalidSystemError, InvalidFrequencyError, UnstableModeError, SingularResetError, PlantError]
    assert {c for c in vars(errors).values() if isinstance(c, type) and issubclass(c, ResetLabError)} == {
        ResetLabError,
        *classes,
    }
    assert all(issubclass(c, ResetLabError) and issubclass(c, ValueError) for c in classes)


def test_field_defaults_and_overrides():
    assert ResetLabError("why").field is None
    e = ResetLabError("why", "scenario.duration_s")
    assert e.field == "scenario.duration_s" and str(e) == "why"
    assert InvalidFrequencyError("bad").field == "freq_hz"  # the class default
    assert InvalidFrequencyError("bad", "grid").field == "grid"
    assert PlantError("no model").field == "plant"
    assert ResetLabError("why").field is None  # an instance's field does not leak into the class


def test_singular_reset_error_carries_its_frequency():
    e = SingularResetError("Delta_R is singular at 12.5 Hz", np.float64(12.5))
    assert e.freq_hz == 12.5 and type(e.freq_hz) is float and e.field == "freq_hz"


def test_errors_raised_by_the_core_name_their_field():
    with pytest.raises(InvalidFrequencyError) as info:
        check_freq([1.0, -2.0], field="grid_hz")
    assert info.value.field == "grid_hz" and str(info.value).startswith("grid_hz[1] = ")
    assert str(info.value).endswith("frequencies must be positive and finite")
    with pytest.raises(ResetLabError) as order:
        hosidf(preset("picid").system, [1.0], 0)
    assert order.value.field == "n"
    with pytest.raises(PlantError) as plant:
        frd_plant([1.0, 2.0], [1.0, 1.0]).simulation_model()
    assert plant.value.field == "plant"
