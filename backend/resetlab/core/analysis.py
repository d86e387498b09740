"""Frequency analysis of one controller on one plant: what the analyze endpoint and the UI show."""

from __future__ import annotations

from collections.abc import Collection
from dataclasses import dataclass

import numpy as np

from . import closedloop
from .closedloop import ClosedLoop
from .controller import Controller
from .describing import check_freq, hosidf_w
from .loop import Margins, loop_margins, scaled_system, unwrapped_phase_deg
from .plants import Plant

#: the parts :func:`analyze` can leave out (``parts``); the closed loops are chosen by ``targets``
PARTS = frozenset({"df", "hosidf", "loop", "harmonic_loops", "loop_phase_deg", "sensitivity"})


@dataclass
class Analysis:
    freq_hz: np.ndarray
    gain_scale: float
    df: np.ndarray | None  # C_1(w), gain scale applied (None: not asked for, as each part below)
    hosidf: dict[int, np.ndarray] | None  # C_n(w), odd n >= 3
    loop: np.ndarray | None  # L_1 = C_1 P(jw)
    harmonic_loops: dict[int, np.ndarray] | None  # L_n = C_n(w) P(jnw)
    loop_phase_deg: np.ndarray | None  # unwrapped (None also when freq_hz is not ascending or L_1 not finite)
    sensitivity: np.ndarray | None  # 1/(1 + L_1)
    margins: Margins | None
    closed_loop: dict[str, ClosedLoop]  # "reference", "disturbance" (those asked for)


def analyze(
    controller: Controller,
    plant: Plant,
    freq_hz,
    harmonics: int = 9,
    with_margins: bool = True,
    with_closed_loop: bool = False,
    parts: Collection[str] | None = None,
    targets: Collection[str] = ("reference", "disturbance"),
) -> Analysis:
    """DF, odd HOSIDFs up to ``harmonics``, DF and harmonic loops, sensitivity, margins and closed-loop harmonics.

    ``parts``: which of :data:`PARTS` to compute (None: all); ``targets``: the closed loops computed when
    ``with_closed_loop``. What is not asked for is not computed (None in the result).
    """
    want = PARTS if parts is None else frozenset(parts)
    f = check_freq(freq_hz)
    w = 2 * np.pi * f
    sys, k = scaled_system(controller, plant)
    targets = tuple(t for t in ("reference", "disturbance") if t in targets) if with_closed_loop else ()
    need_loop = bool(want & {"loop", "loop_phase_deg", "sensitivity"})
    H = P = L = None
    hos = hl = phase = S = None
    if want or targets:
        orders = np.arange(1, int(harmonics) + 1, 2)
        H = hosidf_w(sys, w, orders)
        if targets or "harmonic_loops" in want:
            P = plant.freqresp(orders[:, None] * w[None, :])  # P(jnw), rows as H's
        if need_loop:
            L = H[0] * (P[0] if P is not None else plant.freqresp(w))
        if "hosidf" in want:
            hos = {int(n): H[i] for i, n in enumerate(orders) if n > 1}
        if "harmonic_loops" in want:
            assert P is not None
            hl = {int(n): H[i] * P[i] for i, n in enumerate(orders) if n > 1}
        ascending = f.size > 1 and np.all(np.diff(f) > 0)
        if "loop_phase_deg" in want and L is not None and ascending and np.all(np.isfinite(L)):
            phase = unwrapped_phase_deg(H[0] * plant.rational_freqresp(w), w, plant.delay_s)
        if "sensitivity" in want and L is not None:
            with np.errstate(divide="ignore", invalid="ignore"):
                S = 1.0 / (1.0 + L)
    m = loop_margins(sys, plant, gain_scale_used=k) if with_margins else None
    cl = closedloop.closed_loops(sys, plant, f, H, targets, P) if targets and H is not None else {}
    df = H[0] if H is not None and "df" in want else None
    return Analysis(f, k, df, hos, L if "loop" in want else None, hl, phase, S, m, cl)
