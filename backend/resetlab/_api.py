"""The public API of :mod:`resetlab`, loaded on first use of one of its names (see ``resetlab.__getattr__``)."""

from __future__ import annotations

import os
from collections.abc import Sequence

import numpy as np
from threadpoolctl import threadpool_limits

from .core import describing as _describing
from .core import loop as _loop
from .core.blocks import Block, ResetStateSpace, gain, parallel, series, ss_block, tf
from .core.blocks import state_space as _raw_state_space
from .core.closedloop import check as closed_loop_check
from .core.closedloop import closed_loop
from .core.controller import Controller, as_system
from .core.design import solve_cglp
from .core.errors import (
    InvalidFrequencyError,
    InvalidSystemError,
    PlantError,
    ResetLabError,
    SingularResetError,
    UnstableModeError,
)
from .core.export import export_controller
from .core.loop import Margins
from .core.plants import FrdPlant, Plant, TransferFunctionPlant, frd_plant, stage_plant, tf_plant
from .core.presets import PARAMS, PRESETS
from .core.presets import preset as _preset
from .core.simulate import Scenario, SimResult
from .core.simulate import simulate as _simulate
from .core.stability import h_beta
from .core.sweep import SweepResult
from .core.sweep import sweep as _sweep
from .core.tuning import tune_cglp

# one BLAS thread (see the package's __init__) also for a numpy imported before the package
threadpool_limits(limits=int(os.environ["OPENBLAS_NUM_THREADS"]), user_api="blas")


def preset(preset_id: str, *, reset_trigger=None, **params) -> Controller:
    """One of the eight paper controllers (ids in :data:`PRESETS`); parameters by name (:data:`PARAMS`).

    ``reset_trigger``: a shaped reset, the states jump where e_s = C_s e crosses zero; C_s is a proper, stable
    transfer function: ``resetlab.tf(num, den)``, a python-control ``TransferFunction`` or ``(num, den)``."""
    return _preset(preset_id, reset_trigger=reset_trigger, **params)


def state_space(
    A,
    B,
    C,
    D,
    reset: Sequence[float | None] | None = None,
    *,
    name: str = "state space",
    normalize: bool = False,
    w_c_rad_s: float = 942.0,
    reset_trigger=None,
) -> Controller:
    """A controller from raw matrices; ``reset`` lists ``None`` (linear) or gamma per state; ``reset_trigger`` as
    for :func:`preset`."""
    return Controller(
        _raw_state_space(A, B, C, D, reset, reset_trigger), name=name, normalize=normalize, w_c_rad_s=w_c_rad_s
    )


def blocks(
    block: Block, *, name: str = "blocks", normalize: bool = False, w_c_rad_s: float = 942.0, reset_trigger=None
) -> Controller:
    """A controller from a block diagram built with :func:`tf`, :func:`series`, :func:`parallel`, :func:`gain`;
    ``reset_trigger`` as for :func:`preset`."""
    return Controller.from_block(
        block, reset_trigger=reset_trigger, name=name, normalize=normalize, w_c_rad_s=w_c_rad_s
    )


def hosidf(controller: Controller | ResetStateSpace | Block, freq_hz, n: int | Sequence[int] = 1) -> np.ndarray:
    """DF (n = 1) or n-th HOSIDF of the controller at ``freq_hz`` (paper eqs. 2, 4); complex ndarray.

    The controller's own response: no normalisation gain (that needs a plant, see :func:`margins`).
    """
    return _describing.hosidf(as_system(controller), freq_hz, n)


def margins(controller: Controller | ResetStateSpace | Block, plant: Plant | None = None) -> Margins:
    """Gain crossovers with PM, phase crossovers with GM, peak |S| (dB) and the gain scale used.

    Presets are normalised to 0 dB at their w_c (``normalize``); the default plant is the stage model.
    """
    if isinstance(controller, Block):
        controller = blocks(controller)
    return _loop.margins(controller, plant if plant is not None else stage_plant())


def simulate(
    controllers, plant: Plant | None = None, scenario: Scenario | None = None, fs_hz: float = 10_000.0, **kw
) -> list[SimResult]:
    """Closed-loop simulation at ``fs_hz`` (Tustin controller with reset on sign change, exact ZOH plant with delay).

    ``controllers``: one controller or a list; ``scenario``: a :class:`Scenario` (default: 1 µm step, 0.1 s).
    Keywords: ``settle_s``, ``quantization_um``, ``noise_rms_um``, ``noise_seed``, ``max_points``.
    Returns per controller its metrics, the decimated t_s/e/y/u, the cumulative PSD of e and ``stable``.
    """
    if isinstance(controllers, (Controller, ResetStateSpace, Block)):
        controllers = [controllers]
    controllers = [blocks(c) if isinstance(c, Block) else c for c in controllers]
    return _simulate(
        controllers, plant if plant is not None else stage_plant(), scenario or Scenario(), fs_hz=fs_hz, **kw
    )


def design_trigger(
    controller: Controller,
    band_hz: Sequence[float],
    plant: Plant | None = None,
    *,
    kind: str = "auto",
    min_reset_interval_s: float = 0.0,
    harmonics: int = 9,
    target: str = "reference",
):
    """A first-order lead or lag reset trigger C_s for ``controller`` restoring two resets per period over
    ``band_hz`` (by the closed-loop prediction, with the smallest change of the DF phase at ω_c), with resets per
    period and the error peak without and with it, predicted and simulated; a
    :class:`~resetlab.core.trigger_design.TriggerProposal` (``note`` says when no candidate restores two resets)."""
    from .core.trigger_design import propose

    return propose(
        controller,
        plant if plant is not None else stage_plant(),
        band_hz,
        kind,
        min_reset_interval_s,
        harmonics,
        target,
    )


def sweep(
    controller: Controller | str,
    grid: dict[str, Sequence[float]],
    metrics: Sequence[str] = ("pm_deg",),
    plant: Plant | None = None,
    scenario: Scenario | None = None,
    client=None,
    **kw,
) -> SweepResult:
    """A design map: metric → ndarray shaped by ``grid``'s axes (one or two parameter names → values, in order).

    ``controller``: a preset id or a :func:`preset` controller (its parameters are the base the axes override).
    Metrics: pm_deg, crossover_hz, gm_db, peak_sensitivity_db, lead_deg_at_wc, stable, cl_peak_db (at
    ``cl_freq_hz``, on ``cl_target``), rms and max (of ``scenario``). Runs on a local process pool (``workers``,
    default all cores) or on ``client``, a ``dask.distributed.Client``; ``progress`` and ``should_stop`` callbacks.
    """
    return _sweep(controller, grid, metrics, plant, scenario, client, **kw)
