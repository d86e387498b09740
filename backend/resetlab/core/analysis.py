"""Frequency analysis of one controller on one plant: what the analyze endpoint and the UI show."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import closedloop
from .closedloop import ClosedLoop
from .controller import Controller
from .describing import check_freq, hosidf_w
from .loop import Margins, loop_margins, scaled_system, unwrapped_phase_deg
from .plants import Plant


@dataclass
class Analysis:
    freq_hz: np.ndarray
    gain_scale: float
    df: np.ndarray  # C_1(w), gain scale applied
    hosidf: dict[int, np.ndarray]  # C_n(w), odd n >= 3
    loop: np.ndarray  # L_1 = C_1 P(jw)
    harmonic_loops: dict[int, np.ndarray]  # L_n = C_n(w) P(jnw)
    loop_phase_deg: np.ndarray | None  # unwrapped (None when freq_hz is not ascending)
    sensitivity: np.ndarray  # 1/(1 + L_1)
    margins: Margins | None
    closed_loop: dict[str, ClosedLoop]  # "reference", "disturbance" (empty when not asked for)


def analyze(
    controller: Controller,
    plant: Plant,
    freq_hz,
    harmonics: int = 9,
    with_margins: bool = True,
    with_closed_loop: bool = False,
) -> Analysis:
    """DF, odd HOSIDFs up to ``harmonics``, DF and harmonic loops, sensitivity, margins and closed-loop harmonics."""
    f = check_freq(freq_hz)
    w = 2 * np.pi * f
    sys, k = scaled_system(controller, plant)
    orders = np.arange(1, int(harmonics) + 1, 2)
    H = hosidf_w(sys, w, orders)
    P = plant.freqresp(orders[:, None] * w[None, :])  # P(jnw), rows as H's
    L = H[0] * P[0]
    hos = {int(n): H[i] for i, n in enumerate(orders) if n > 1}
    hl = {int(n): H[i] * P[i] for i, n in enumerate(orders) if n > 1}
    phase = None
    if f.size > 1 and np.all(np.diff(f) > 0) and np.all(np.isfinite(L)):
        phase = unwrapped_phase_deg(H[0] * plant.rational_freqresp(w), w, plant.delay_s)
    with np.errstate(divide="ignore", invalid="ignore"):
        S = 1.0 / (1.0 + L)
    m = loop_margins(sys, plant, gain_scale_used=k) if with_margins else None
    cl = closedloop.closed_loops(sys, plant, f, H, ("reference", "disturbance"), P) if with_closed_loop else {}
    return Analysis(f, k, H[0], hos, L, hl, phase, S, m, cl)
