"""The planar positioning stage in 3D with viser, animated with simulated displacements.

The 'Spyder' stage of the paper (its setup figure): a central mass (2) linked by leaf flexures to three masses
(3), each driven by a voice-coil actuator (1A, 1B, 1C) and read by a linear encoder (4). The loop controls the
mass at actuator 1A (SISO). Two stages stand side by side, one per chosen controller, each with the design's
parameters (those on the app's screen, else the paper's defaults) on the design's plant; the controlled mass moves
along its actuator axis by the simulated output y(t), magnified (the scale is shown), with play / pause / speed.
Each stage's title names its controller and whether it is the design or the paper's defaults. The animation runs
only while a browser shows the view.
"""

from __future__ import annotations

import threading
import time
from typing import cast

import numpy as np
import viser

from ..core.plants import Plant, stage_plant
from ..core.presets import PRESETS, preset
from ..core.simulate import Scenario, simulate

SCENARIOS = {
    "step 1 µm (reference)": Scenario("step", "reference", 1.0, duration_s=0.1),
    "sine 10 Hz 1 µm (reference)": Scenario("sine", "reference", 1.0, 10.0, duration_s=1.0),
    "sine 10 Hz 0.05 V (disturbance)": Scenario("sine", "disturbance", 0.05, 10.0, duration_s=1.0),
    "sine 20 Hz 0.05 V (disturbance)": Scenario("sine", "disturbance", 0.05, 20.0, duration_s=1.0),
    "band-limited noise 0.05 V rms (disturbance)": Scenario("noise", "disturbance", rms=0.05, duration_s=5.0, seed=1),
}
ARMS = ("1A", "1B", "1C")
SIDES = {"a": -0.45, "b": 0.45}  # x offsets of the two stages (m)
R_ARM = 0.15  # radius of the outer masses (m)
IDLE_POLL_S = 0.2  # without a viewer connected, how often the animation looks for one
PLANT_TEXT = {"stage": "the stage model", "tf": "the design's transfer-function plant"}


def _quat_mul(a, b):
    """Hamilton product of two (w, x, y, z) quaternions."""
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (
        w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2,
        w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
        w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2,
        w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2,
    )


class StageView:
    """A viser server with two animated stages. ``controllers`` and ``scenario`` can be set from the API too."""

    def __init__(
        self,
        host: str = "127.0.0.1",
        port: int = 8080,
        plant: Plant | None = None,
        controllers: tuple[str, str] = ("pi2d", "cglp_pi2d"),
        scenario: str = "step 1 µm (reference)",
        fps: float = 30.0,
    ):
        self.plant = plant or stage_plant()
        self.plant_kind, self.plant_text = "stage", PLANT_TEXT["stage"]
        self.params: dict | None = None
        self.names: tuple[str, ...] = ()
        self.server = viser.ViserServer(host=host, port=port, label="ResetLab stage", verbose=False)
        self.port = self.server.get_port()  # viser takes the next free port when ``port`` is taken
        self.fps = fps
        self.lock = threading.Lock()
        self.time_s = 0.0
        self.frames = 0
        self.traces: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.node_names: list[str] = []
        self._build_scene()
        self._build_gui(controllers, scenario)
        self.set_design(controllers, scenario, None, self.plant)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._animate, daemon=True, name="stage3d")
        self._thread.start()

    # -- scene ------------------------------------------------------------------------------------
    def _add(self, kind: str, name: str, **kw):
        handle = getattr(self.server.scene, f"add_{kind}")(name, **kw)
        self.node_names.append(name)
        return handle

    def _build_scene(self):
        sc = self.server.scene
        sc.set_up_direction("+z")
        cam = self.server.initial_camera  # both stages in view, seen from the front and above
        cam.position, cam.look_at, cam.up = (0.0, -0.85, 0.75), (0.0, 0.0, 0.0), (0.0, 0.0, 1.0)
        self._add("grid", "/floor", width=2.0, height=1.0, cell_size=0.05, position=(0, 0, -0.03))
        self.moving: dict[str, viser.SceneNodeHandle] = {}
        self.labels: dict[str, viser.LabelHandle] = {}
        for side, x0 in SIDES.items():
            root = f"/stage_{side}"
            self._add("frame", root, show_axes=False, position=(x0, 0.0, 0.0))
            self._add("cylinder", f"{root}/central_mass", radius=0.06, height=0.03, color=(120, 130, 150))
            for k, arm in enumerate(ARMS):
                ang = np.pi / 2 + 2 * np.pi * k / 3
                ux, uy = np.cos(ang), np.sin(ang)
                q = (np.cos(ang / 2), 0.0, 0.0, np.sin(ang / 2))  # rotation about z
                # leaf flexures from the central mass to mass 3 (two thin plates)
                for j, off in enumerate((-0.025, 0.025)):
                    self._add(
                        "box",
                        f"{root}/flexure_{arm}_{j}",
                        dimensions=(0.08, 0.002, 0.025),
                        color=(200, 200, 210),
                        wxyz=q,
                        position=(0.1 * ux - off * uy, 0.1 * uy + off * ux, 0.0),
                    )
                mass = self._add(
                    "frame", f"{root}/mass_{arm}", show_axes=False, wxyz=q, position=(R_ARM * ux, R_ARM * uy, 0.0)
                )
                self._add("box", f"{root}/mass_{arm}/body", dimensions=(0.05, 0.07, 0.03), color=(70, 110, 190))
                self._add(
                    "box",
                    f"{root}/mass_{arm}/encoder_scale",
                    dimensions=(0.05, 0.01, 0.004),
                    color=(230, 200, 60),
                    position=(0, 0, -0.018),
                )
                self._add(
                    "box",
                    f"{root}/encoder_{arm}",
                    dimensions=(0.012, 0.012, 0.01),
                    color=(40, 40, 40),
                    position=(R_ARM * ux, R_ARM * uy, -0.028),
                )
                # voice coil: a cylinder (axis z) turned 90° about the arm's tangent so it lies along the arm
                tilt = _quat_mul(q, (np.cos(np.pi / 4), 0.0, np.sin(np.pi / 4), 0.0))
                self._add(
                    "cylinder",
                    f"{root}/actuator_{arm}",
                    radius=0.022,
                    height=0.04,
                    color=(180, 80, 60),
                    wxyz=tilt,
                    position=(0.215 * ux, 0.215 * uy, 0.0),
                )
                if arm == "1A":
                    self.moving[side] = mass
                    self.rest = (R_ARM * ux, R_ARM * uy)
                    self.axis = (ux, uy)
            self.labels[side] = self._add("label", f"{root}/title", text="", position=(0.0, -0.2, 0.06))
        self.scale_label = self._add("label", "/scale", text="", position=(0.0, 0.3, 0.08))

    # -- gui --------------------------------------------------------------------------------------
    def _build_gui(self, controllers, scenario):
        g = self.server.gui
        ids = list(PRESETS)
        self.gui_a = g.add_dropdown("left controller", ids, initial_value=controllers[0])
        self.gui_b = g.add_dropdown("right controller", ids, initial_value=controllers[1])
        self.gui_scn = g.add_dropdown("scenario", list(SCENARIOS), initial_value=scenario)
        self.gui_play = g.add_checkbox("play", True)
        self.gui_speed = g.add_slider("speed (× real time)", 0.005, 1.0, 0.005, 0.02)
        self.gui_mag = g.add_slider("magnification (mm per µm)", 1.0, 200.0, 1.0, 20.0)
        self.gui_time = g.add_markdown("t = 0 s")

        def changed(_):
            design = ((self.gui_a.value, self.gui_b.value), self.gui_scn.value)
            if not getattr(self, "_syncing", False) and design != (
                getattr(self, "controllers", None),
                getattr(self, "scenario", None),
            ):
                self.set_design(*design, self.params, self.plant, self.plant_kind)

        for h in (self.gui_a, self.gui_b, self.gui_scn):
            h.on_update(changed)

    # -- data -------------------------------------------------------------------------------------
    def set_design(
        self,
        controllers: tuple[str, str],
        scenario: str,
        params: dict | None = None,
        plant: Plant | None = None,
        plant_kind: str = "stage",
    ):
        """Simulate the two controllers with ``params`` (None: the paper's defaults) on ``plant`` (None: the stage
        model) for the scenario; the animation restarts at t = 0. A refused parameter raises ResetLabError."""
        if scenario not in SCENARIOS:
            raise ValueError(f"scenario must be one of {', '.join(SCENARIOS)}")
        sc = SCENARIOS[scenario]
        plant = plant or stage_plant()
        built = [preset(c, **(params or {})) for c in controllers]
        results = simulate(built, plant, sc, max_points=None)
        origin = "paper defaults" if params is None else "design on screen"
        with self.lock:
            self.controllers, self.scenario = tuple(controllers), scenario
            self.params = None if params is None else dict(params)
            self.plant, self.plant_kind = plant, plant_kind
            self.plant_text = PLANT_TEXT.get(plant_kind, plant_kind)
            self.names = tuple(r.name for r in results)
            # y is among simulate's default signals, never None here
            self.traces = {side: (r.t_s, cast(np.ndarray, r.y)) for side, r in zip(SIDES, results, strict=True)}
            self.time_s = 0.0
            self.revision = getattr(self, "revision", 0) + 1
            for side, r in zip(SIDES, results, strict=True):
                self.labels[side].text = f"{r.name} ({origin}){'' if r.stable else ', unstable'}"
        # mirror a change made through the API in the GUI (its callbacks see no difference and do nothing)
        self._syncing = True
        try:
            for h, v in ((self.gui_a, controllers[0]), (self.gui_b, controllers[1]), (self.gui_scn, scenario)):
                if h.value != v:
                    h.value = v  # type: ignore[misc]  # viser's dropdown types value read-only; it has a setter
        finally:
            self._syncing = False

    def displacement_um(self, side: str, t_s: float) -> float:
        t, y = self.traces[side]
        return float(np.interp(t_s % max(t[-1], 1e-9), t, y)) if t.size else 0.0

    def _animate(self):
        last = time.perf_counter()
        while not self._stop.is_set():
            now = time.perf_counter()
            dt, last = now - last, now
            if not self.server.get_clients():
                # nobody is watching: no frames (each holds the GIL, 30 times a second, while requests wait)
                self._stop.wait(IDLE_POLL_S)
                last = time.perf_counter()  # the animation resumes where it paused
                continue
            with self.lock:
                if self.gui_play.value:
                    self.time_s += dt * float(self.gui_speed.value)
                mag_m_per_um = float(self.gui_mag.value) * 1e-3
                for side, node in self.moving.items():
                    d = self.displacement_um(side, self.time_s) * mag_m_per_um
                    node.position = (self.rest[0] + d * self.axis[0], self.rest[1] + d * self.axis[1], 0.0)
                self.scale_label.text = (
                    f"displacement × {mag_m_per_um * 1e6:.0f} (1 µm shown as {mag_m_per_um * 1e3:.0f} mm)"
                )
                self.gui_time.content = f"t = {self.time_s:.4f} s (scenario {self.scenario})"
                self.frames += 1
            self._stop.wait(1.0 / self.fps)

    def stop(self):
        self._stop.set()
        self._thread.join(2)
        self.server.stop()
