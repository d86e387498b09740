"""ResetLab: describing functions, harmonics, margins and simulation of reset control loops.

Quick use::

    import resetlab
    c = resetlab.preset("cglp_pi2d", w_r_rad_s=1500)
    G3 = resetlab.hosidf(c, [10, 150], n=3)
    m = resetlab.margins(c, resetlab.stage_plant())
"""

from __future__ import annotations

import os

# The numerics work on many small matrices: a multi-threaded BLAS only spins there, and on a loaded machine its
# threads thrash. One BLAS thread: set before numpy loads it, and enforced in _api (threadpoolctl) for a numpy
# imported before this package.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import importlib
from typing import Any

__version__ = "0.1.0"

#: the public names, defined in :mod:`resetlab._api`: importing the package loads none of the numerics (numpy,
#: scipy, python-control, numba, cvxpy); the first use of a name does
__all__ = [
    "PARAMS",
    "PRESETS",
    "Block",
    "Controller",
    "FrdPlant",
    "InvalidFrequencyError",
    "InvalidSystemError",
    "Margins",
    "Plant",
    "PlantError",
    "ResetLabError",
    "ResetStateSpace",
    "Scenario",
    "SimResult",
    "SingularResetError",
    "TransferFunctionPlant",
    "UnstableModeError",
    "blocks",
    "closed_loop",
    "closed_loop_check",
    "design_trigger",
    "export_controller",
    "frd_plant",
    "gain",
    "h_beta",
    "hosidf",
    "margins",
    "parallel",
    "preset",
    "series",
    "simulate",
    "solve_cglp",
    "ss_block",
    "stage_plant",
    "state_space",
    "sweep",
    "tf",
    "tf_plant",
    "tune_cglp",
]


def __getattr__(name: str) -> Any:
    if name in __all__:
        return getattr(importlib.import_module("._api", __name__), name)
    raise AttributeError(f"module 'resetlab' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *__all__])
