"""The server's version and what it offers: parameters, preset controllers, plant kinds."""

from __future__ import annotations

from typing import Any

from fastapi import APIRouter

from ... import __version__
from ...core.plants import stage_plant
from ...core.presets import CHOICES, PARAMS, PRESETS, structure
from ..deps import ComputationsDep
from ..schemas import HealthResponse, PresetsResponse
from .common import answers

router = APIRouter(tags=["meta"])


@router.get("/api/health", response_model=None, responses=answers(HealthResponse))
async def health(computations: ComputationsDep) -> dict[str, str | int]:
    """The server is up; its version; the worker processes computing analyses (0 while they start, or when the
    server computes them in its own threads). Answered on the event loop (no trip through the thread pool), so it
    says how soon the server answers, whatever its threads compute."""
    workers = computations.workers
    running = workers.count if workers is not None and workers.ready.is_set() else 0
    return {"status": "ok", "version": __version__, "analysis_workers": running}


@router.get("/api/presets", response_model=None, responses=answers(PresetsResponse))
def presets() -> dict[str, Any]:
    """The preset parameters (value, unit, range), the named-choice parameters (default, options: the band-pass
    family's realisation), the eight preset controllers with their block structure, and
    the plants a request may give (the stage model with its coefficients, a transfer function, a measured FRF)."""
    p = stage_plant()
    return {
        "params": {
            k: {"value": v.value, "unit": v.unit, "min": v.min, "max": v.max, "label": v.label}
            for k, v in PARAMS.items()
        },
        "choices": {k: {"value": c.value, "options": dict(c.options), "label": c.label} for k, c in CHOICES.items()},
        "controllers": [{"id": i, "name": n, "structure": structure(i).to_dict()} for i, n in PRESETS.items()],
        "plants": [
            {
                "kind": "stage",
                "name": "stage model",
                "num": list(p.num),
                "den": list(p.den),
                "delay_s": p.delay_s,
                "default": True,
            },
            {"kind": "tf", "name": "custom transfer function", "fields": ["num", "den", "delay_s"]},
            {"kind": "frd", "name": "measured FRF (analysis only)", "fields": ["freq_hz", "re", "im"]},
        ],
    }
