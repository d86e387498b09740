"""JSON of the answers: orjson with numpy arrays, complex arrays as ``{"re", "im"}``, non-finite values as null.

The ``*_json`` functions turn a core result into the content of its answer (see :mod:`.schemas.responses`).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Collection, Sequence
from dataclasses import dataclass
from typing import Any, TypeVar

import numpy as np
import orjson
from fastapi.responses import Response
from starlette.types import Receive, Scope, Send

from ..core import closedloop
from ..core.analysis import Analysis
from ..core.closedloop import CheckPoint, ClosedLoop
from ..core.design import CglpDesign
from ..core.export import Exported
from ..core.loop import Margins
from ..core.simulate import SimResult
from ..core.table1 import UNIT_UM, Cell
from ..core.trigger_design import TriggerProposal

JSONDict = dict[str, Any]
T = TypeVar("T")


def flist(x: Any) -> np.ndarray:
    """A float array for the response; orjson writes non-finite values as null."""
    return np.ascontiguousarray(np.asarray(x, dtype=float).ravel())


def cjson(z: Any) -> dict[str, np.ndarray]:
    z = np.asarray(z, dtype=complex)
    return {"re": flist(z.real), "im": flist(z.imag)}


def fnum(x: float | None) -> float | None:
    return float(x) if x is not None and np.isfinite(x) else None


def dumps(content: Any) -> bytes:
    """JSON with numpy arrays; NaN and infinities become null (never NaN in the output)."""
    return orjson.dumps(content, option=orjson.OPT_SERIALIZE_NUMPY | orjson.OPT_NON_STR_KEYS)


def json_response(content: Any) -> Response:
    return Response(dumps(content), media_type="application/json")


@dataclass(frozen=True)
class Joined:
    """A JSON object whose last member ``key`` is an array of items already serialised (each controller's answer,
    as cached): written as its parts, without copying the items into one document (:meth:`parts`), or as content
    for :func:`dumps` (:meth:`content`)."""

    head: JSONDict
    key: str
    items: Sequence[bytes]

    def content(self) -> JSONDict:
        return self.head | {self.key: [orjson.Fragment(b) for b in self.items]}

    def parts(self) -> list[bytes]:
        """The document's bytes in pieces: the head up to the array's ``[``, the items with the commas between
        them, ``]}``; joined, they are ``dumps(self.content())``."""
        opening = dumps(self.head | {self.key: []})  # ...,"key":[]}
        out = [opening[:-2]]
        for i, item in enumerate(self.items):
            out += [b",", item] if i else [item]
        out.append(opening[-2:])
        return out


class PartsResponse(Response):
    """A JSON answer sent as its parts (one body message each, the length of them all declared); below
    :attr:`JOIN_BYTES` joined into one (a message costs the event loop more than copying a small answer)."""

    media_type = "application/json"
    JOIN_BYTES = 1 << 20

    def __init__(self, parts: Sequence[bytes]):
        size = sum(map(len, parts))
        self.parts = [b"".join(parts)] if size < self.JOIN_BYTES and len(parts) > 1 else list(parts)
        super().__init__(b"", headers={"content-length": str(size)})

    async def __call__(self, scope: Scope, receive: Receive, send: Send) -> None:
        await send({"type": "http.response.start", "status": self.status_code, "headers": self.raw_headers})
        last = len(self.parts) - 1
        for i, part in enumerate(self.parts):
            await send({"type": "http.response.body", "body": part, "more_body": i < last})


def _finite_floats(d: dict[str, Any]) -> JSONDict:
    return {k: (fnum(v) if isinstance(v, float) else v) for k, v in d.items()}


def analysis_json(a: Analysis, include: Collection[str] | None = None) -> JSONDict:
    """One controller's analysis (:class:`.schemas.AnalyzeResult` without its id and name): the fields of
    ``include`` (None: all); the closed loops only where computed."""
    m, cl = a.margins, a.closed_loop
    fields: dict[str, Callable[[], Any]] = {
        "gain_scale": lambda: a.gain_scale,
        "df": lambda: cjson(_part(a.df)),
        "hosidf": lambda: {str(n): cjson(v) for n, v in _part(a.hosidf).items()},
        "loop": lambda: cjson(_part(a.loop)),
        "harmonic_loops": lambda: {str(n): cjson(v) for n, v in _part(a.harmonic_loops).items()},
        "loop_phase_deg": lambda: flist(a.loop_phase_deg) if a.loop_phase_deg is not None else None,
        "sensitivity": lambda: cjson(_part(a.sensitivity)),
        "undefined_points": lambda: int(np.count_nonzero(~np.isfinite(_part(a.loop)))),
        "margins": lambda: None if m is None else _margins_json(m),
    }
    for t, name in (("reference", "closed_loop"), ("disturbance", "closed_loop_disturbance")):
        if t in cl:
            fields[name] = functools.partial(_closed_loop_json, cl[t])
    return {name: value() for name, value in fields.items() if include is None or name in include}


def _part(x: T | None) -> T:
    assert x is not None, "a part of the analysis the answer includes was not computed"
    return x


def _margins_json(m: Margins) -> JSONDict:
    return {
        "crossovers": [{"freq_hz": x.freq_hz, "phase_margin_deg": x.phase_margin_deg} for x in m.crossovers],
        "gain_margins": [{"freq_hz": g.freq_hz, "gain_margin_db": g.gain_margin_db} for g in m.gain_margins],
        "peak_sensitivity_db": fnum(m.peak_sensitivity_db),
        "peak_sensitivity_freq_hz": fnum(m.peak_sensitivity_freq_hz),
        "phase_margin_deg": fnum(m.phase_margin_deg),
    }


def _closed_loop_json(c: ClosedLoop) -> JSONDict:
    return {
        "e1": cjson(c.e1),
        "harmonics": {str(n): cjson(v) for n, v in c.harmonics.items()},
        "pseudo_sensitivity_db": flist(c.pseudo_sensitivity_db),
        "resets_per_period": flist(c.resets_per_period),
        "assumption": closedloop.ASSUMPTION,
    }


def simulation_json(r: SimResult) -> JSONDict:
    """One controller's simulation (:class:`.schemas.SimulationResult`): the signals it was asked for."""
    out: JSONDict = {
        "id": r.id,
        "name": r.name,
        "stable": r.stable,
        "gain_scale": r.gain_scale,
        "metrics": _finite_floats(r.metrics),
        "t_s": flist(r.t_s),
    }
    for k in ("e", "y", "u"):
        if getattr(r, k) is not None:
            out[k] = flist(getattr(r, k))
    if r.cumulative_psd is not None:
        out["cumulative_psd"] = {
            "freq_hz": flist(r.cumulative_psd["freq_hz"]),
            "value": flist(r.cumulative_psd["value"]),
        }
    return out


def table_json(cells: list[Cell], duration_s: float) -> JSONDict:
    return {
        "unit": "100 nm",
        "unit_um": UNIT_UM,
        "duration_s": duration_s,
        "cells": [_finite_floats(vars(c)) for c in cells],
    }


def _peak_db(peak: float) -> float | None:
    return fnum(20 * np.log10(peak)) if peak > 0 else None


def check_point_json(p: CheckPoint) -> JSONDict:
    """One frequency of the closed-loop check (:class:`.schemas.ClosedLoopCheckPoint`)."""
    return {
        "freq_hz": p.freq_hz,
        "predicted_peak_db": _peak_db(p.predicted_peak),
        "simulated_peak_db": _peak_db(p.simulated_peak),
        "deviation_db": fnum(p.deviation_db),
        "resets_per_period": fnum(p.resets_per_period),
        "resets_as_assumed": p.resets_as_assumed,
        "stable": p.stable,
        "predicted_harmonics": {str(n): {"re": v.real, "im": v.imag} for n, v in p.predicted_harmonics.items()},
        "simulated_harmonics": {str(n): {"re": v.real, "im": v.imag} for n, v in p.simulated_harmonics.items()},
        "sim_freq_hz": fnum(p.sim_freq_hz),
        "converged": p.converged,
        "settled_s": fnum(p.settled_s),
        "residual": fnum(p.residual),
        "orbit_samples": p.orbit_samples,
    }


def design_json(d: CglpDesign) -> JSONDict:
    return {
        "solve_for": d.solve_for,
        "value": d.value,
        "lead_deg": d.lead_deg,
        "phase_margin_deg": fnum(d.phase_margin_deg),
        "params": d.params,
    }


def export_files(ex: Exported) -> dict[str, str]:
    """The generated files by name: ``NAME.h``, ``NAME.c``, ``NAME.json``."""
    return {
        f"{ex.name}.h": ex.header,
        f"{ex.name}.c": ex.source,
        f"{ex.name}.json": orjson.dumps(ex.json, option=orjson.OPT_INDENT_2).decode(),
    }


def export_json(ex: Exported) -> JSONDict:
    return {"name": ex.name, "fs_hz": ex.fs_hz, "gain_scale": ex.gain_scale, "files": export_files(ex), "json": ex.json}


def trigger_design_json(p: TriggerProposal, band_hz: tuple[float, float], min_reset_interval_s: float) -> JSONDict:
    return {
        "kind": p.kind,
        "corner_hz": p.corner_hz,
        "num": p.num,
        "den": p.den,
        "restores_two_resets": p.restores_two_resets,
        "df_phase_change_deg": fnum(p.df_phase_change_deg),
        "candidates": p.candidates,
        "band_hz": list(band_hz),
        "min_reset_interval_s": min_reset_interval_s,
        "points": [{k: fnum(v) if k != "freq_hz" else v for k, v in vars(b).items()} for b in p.points],
        "note": p.note,
    }
