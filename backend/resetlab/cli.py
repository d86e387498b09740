"""Command line: ``resetlab serve`` | ``resetlab margins`` | ``resetlab table [--csv] [--bandpass-realisation R]`` |
``resetlab sweep --preset P --param NAME=MIN:MAX:POINTS[:log] [--metric M] [--csv]``."""

from __future__ import annotations

import argparse
import logging
import os
import sys
import threading
import time
from typing import TYPE_CHECKING, Any, cast

from . import __version__
from .core.params import BANDPASS_REALISATION_DEFAULT, BANDPASS_REALISATIONS

if TYPE_CHECKING:
    from .api.deps import StageView
    from .viz import BackgroundStageView


def margins_table() -> str:
    from .core.loop import margins
    from .core.plants import stage_plant
    from .core.presets import all_presets

    plant = stage_plant()
    K, tau = plant.num[0], plant.delay_s
    lines = [
        f"Stage model: P(s) = {K:.5g} e^(-s·{tau * 1e3:.4f} ms) / (s² + {plant.den[1]:.4g} s + {plant.den[2]:.5g})",
        "",
        "| controller | crossover (Hz) | PM (°) | GM (dB) at (Hz) | peak |S| (dB) | gain scale |",
        "|---|---|---|---|---|---|",
    ]
    for c in all_presets():
        m = margins(c, plant)
        xo = ", ".join(f"{x.freq_hz:.2f}" for x in m.crossovers) or "—"
        pm = ", ".join(f"{x.phase_margin_deg:.2f}" for x in m.crossovers) or "—"
        # the gain margin that matters: the smallest positive one above the crossover
        above = [g for g in m.gain_margins if m.crossovers and g.freq_hz > m.crossovers[-1].freq_hz]
        gm = min(above, key=lambda g: g.gain_margin_db, default=None)
        gm_s = f"{gm.gain_margin_db:.2f} at {gm.freq_hz:.1f}" if gm else "—"
        lines.append(f"| {c.name} | {xo} | {pm} | {gm_s} | {m.peak_sensitivity_db:.2f} | {m.gain_scale:.4f} |")
    return "\n".join(lines)


def _warm_up(app: Any) -> None:
    """What the page's first requests would otherwise pay, paid before they come: the imports the app's import left
    out (scipy.signal, which the stage model's realisation needs; python-control with matplotlib, which a
    simulation's plant needs; cvxpy, the stability test's) and a first analysis of the eight presets and a first
    simulation, through the app's own computations (their compiled controllers stay in its caches)."""
    import scipy.signal  # noqa: F401

    from .api.schemas import AnalyzeRequest, SimulateRequest
    from .core.params import PRESETS

    computations = app.state.computations
    try:
        body = {"controllers": [{"preset": p} for p in PRESETS], "freq_hz": [1.0, 150.0], "harmonics": 3}
        computations.analyze(AnalyzeRequest.model_validate(body))
        body = {"controllers": [{"preset": "pid"}], "scenario": {"kind": "step", "duration_s": 0.01}}
        computations.simulate(SimulateRequest.model_validate(body))
    except Exception:  # a warm-up that fails leaves the first request to fail, with its own answer
        logging.getLogger("resetlab").exception("the warm-up's requests failed")
    import cvxpy  # noqa: F401


def _after_start(server: Any, app: Any, view: BackgroundStageView | None) -> None:
    """Once ``server`` answers (its imports would otherwise take the interpreter from the server's start): the
    warm-up, then the 3D view, then freeze what is loaded by then too (see gc.freeze in ``main``)."""
    import gc

    while not server.started:
        if server.should_exit or not threading.main_thread().is_alive():
            return
        time.sleep(0.02)
    _warm_up(app)
    workers = app.state.computations.workers
    if workers is not None:
        threading.Thread(target=workers.start, name="resetlab-workers", daemon=True).start()
    if view is not None and (started := view.start()) is not None:
        print(f"3D stage view on http://{_shown(view.host)}:{started.port}/", flush=True)
    gc.freeze()


def _shown(host: str) -> str:
    return "localhost" if host in ("127.0.0.1", "0.0.0.0") else host


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="resetlab", description="Reset-control loop shaping")
    sub = parser.add_subparsers(dest="command")
    sub.add_parser("margins", help="print the margins table of the eight presets on the stage model")
    sp = sub.add_parser("serve", help="start the web app (API + browser UI)")
    sp.add_argument("--host", default="127.0.0.1", help="bind address (default loopback)")
    sp.add_argument("--port", type=int, default=8000)
    sp.add_argument("--viser-port", type=int, default=8080, help="port of the 3D stage view (viser)")
    sp.add_argument("--no-viser", action="store_true", help="do not start the 3D stage view")
    sp.add_argument(
        "--allow-origin",
        action="append",
        default=[],
        metavar="URL",
        help="a web origin (http://host:port) besides the server's own whose pages may use /api/live (repeatable)",
    )
    sp.add_argument(
        "--analysis-workers",
        type=int,
        default=2 if (os.cpu_count() or 1) >= 2 else 0,
        metavar="N",
        help="processes computing the analyses (default 2, on one core 0: in the server's own threads)",
    )
    sp.add_argument("--dask-scheduler", metavar="ADDRESS", help="run sweeps on this Dask scheduler (tcp://host:8786)")
    tp = sub.add_parser("table", help="the paper's Table 1 side by side with the simulated vibration matrix")
    tp.add_argument("--csv", action="store_true", help="CSV instead of markdown")
    tp.add_argument("--quantization-um", type=float, default=0.0, help="encoder step (the paper's is 0.1 µm)")
    tp.add_argument("--duration-s", type=float, default=60.0, help="length of each run (default 60 s)")
    tp.add_argument(
        "--bandpass-realisation",
        choices=list(BANDPASS_REALISATIONS),
        default=BANDPASS_REALISATION_DEFAULT,
        help=f"states of the band-pass factor (default {BANDPASS_REALISATION_DEFAULT}; README 'Model vs measurement')",
    )
    _sweep_parser(sub)
    args = parser.parse_args(argv)
    if args.command in (None, "margins"):
        print(margins_table())
        return 0
    if args.command == "serve":
        import gc

        import uvicorn

        from .api import create_app, live
        from .viz import BackgroundStageView

        view = None if args.no_viser else BackgroundStageView(host=args.host, port=args.viser_port)
        print(
            f"ResetLab {__version__} on http://{_shown(args.host)}:{args.port}/  (API docs: /docs)"
            + ("; the 3D stage view starts in the background" if view else ""),
            flush=True,
        )
        # the API only reads the view's attributes, which BackgroundStageView has as properties
        app = create_app(
            stage_view=cast("StageView | None", view),
            allowed_origins=tuple(args.allow_origin),
            analysis_workers=max(0, args.analysis_workers),
            dask_scheduler=args.dask_scheduler,
        )
        # what is loaded by now lives as long as the server: frozen, full collections do not walk it (a pause
        # in the middle of a drag otherwise; bench/bench_gc.py measures it)
        gc.freeze()
        server = uvicorn.Server(
            uvicorn.Config(app, host=args.host, port=args.port, log_level="warning", **live.UVICORN_OPTIONS)
        )
        threading.Thread(target=_after_start, args=(server, app, view), name="resetlab-warm-up", daemon=True).start()
        try:
            server.run()
        finally:
            if view is not None:
                view.stop()
        return 0
    if args.command == "table":
        from .core.table1 import table_csv, table_markdown, vibration_table

        cells = vibration_table(
            quantization_um=args.quantization_um,
            duration_s=args.duration_s,
            bandpass_realisation=args.bandpass_realisation,
        )
        print(table_csv(cells) if args.csv else table_markdown(cells))
        return 0
    if args.command == "sweep":
        return _sweep(args, parser)
    parser.error(f"unknown command {args.command}")
    return 2


SWEEP_METRICS = "pm_deg, crossover_hz, gm_db, peak_sensitivity_db, lead_deg_at_wc, stable, cl_peak_db, rms, max"


def _sweep_parser(sub: Any) -> None:
    from .core.params import PRESETS

    wp = sub.add_parser("sweep", help="a preset's metrics over a grid of one or two parameters (a design map)")
    wp.add_argument("--preset", choices=list(PRESETS), default="cglp_pi2d")
    wp.add_argument(
        "--param",
        action="append",
        required=True,
        metavar="NAME=MIN:MAX:POINTS[:log]",
        help="an axis (once or twice, the first is the rows); NAME=v1,v2,... lists values",
    )
    wp.add_argument("--set", action="append", default=[], metavar="NAME=VALUE", help="another parameter's value")
    wp.add_argument("--metric", action="append", metavar="M", help=f"repeatable (default pm_deg): {SWEEP_METRICS}")
    wp.add_argument("--csv", action="store_true", help="one CSV row per cell instead of a table per metric")
    wp.add_argument("--scenario", choices=["step", "sine", "noise"], help="the simulated scenario of rms and max")
    wp.add_argument("--target", choices=["reference", "disturbance"], default="disturbance")
    wp.add_argument("--freq-hz", type=float, default=10.0, help="the sine's frequency (also cl_peak_db's)")
    wp.add_argument("--amplitude", type=float, default=1.0, help="the step's or sine's amplitude")
    wp.add_argument("--duration-s", type=float, default=5.0, help="the scenario's length")
    wp.add_argument("--workers", type=int, help="local pool processes (default: all cores)")
    wp.add_argument("--dask-scheduler", metavar="ADDRESS", help="run on this Dask scheduler instead")


def _sweep(args: Any, parser: argparse.ArgumentParser) -> int:
    import math

    from .core.errors import ResetLabError
    from .core.simulate import Scenario
    from .core.sweep import parse_axis, sweep

    try:
        grid = dict(parse_axis(text) for text in args.param)
        if len(grid) != len(args.param):
            raise ResetLabError("a parameter is on two axes", "param")
        params: dict[str, Any] = {}
        for text in args.set:
            name, _, value = text.partition("=")
            params[name] = value.lower() == "true" if name == "normalize" else float(value)
        from .core.presets import preset

        controller = preset(args.preset, **params)
        scenario = None
        if args.scenario:
            scenario = Scenario(args.scenario, args.target, args.amplitude, args.freq_hz, duration_s=args.duration_s)
        client = None
        if args.dask_scheduler:
            from .core.executors import connect

            client = connect(args.dask_scheduler)
        r = sweep(
            controller,
            grid,
            args.metric or ["pm_deg"],
            scenario=scenario,
            client=client,
            cl_freq_hz=args.freq_hz,
            cl_target=args.target,
            workers=args.workers,
        )
    except (ResetLabError, ValueError) as exc:
        parser.error(str(exc))
    names = list(r.axes)

    def num(v: float) -> str:
        return "" if math.isnan(v) else ("inf" if math.isinf(v) else f"{v:.6g}")

    lines = []
    if args.csv:
        import itertools

        lines.append(",".join([*names, *r.keys()]))
        for idx in itertools.product(*(range(len(v)) for v in r.axes.values())):
            axis_vals = [f"{r.axes[n][i]:.6g}" for n, i in zip(names, idx, strict=True)]
            lines.append(",".join([*axis_vals, *(num(float(a[idx])) for a in r.values())]))
    else:
        for metric, a in r.items():
            lines.append(
                f"## {metric} ({args.preset}; rows {names[0]}" + (f", columns {names[1]})" if len(names) > 1 else ")")
            )
            cols = [f"{v:.4g}" for v in r.axes[names[1]]] if len(names) > 1 else [metric]
            lines.append("| " + " | ".join([names[0], *cols]) + " |")
            lines.append("|" + "---|" * (len(cols) + 1))
            for i, v in enumerate(r.axes[names[0]]):
                row = a[i] if a.ndim > 1 else a[i : i + 1]
                lines.append("| " + " | ".join([f"{v:.4g}", *(num(float(x)) or "—" for x in row)]) + " |")
            lines.append("")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
