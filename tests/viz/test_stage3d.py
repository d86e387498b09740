"""The 3D stage view: the viser server answers, the scene holds the stage, the animation follows the scenario."""

import socket
import time
import urllib.request
from contextlib import contextmanager

import msgspec
import numpy as np
import pytest
import viser
from fastapi.testclient import TestClient
from websockets.sync.client import connect
from websockets.typing import Subprotocol

from resetlab.api import create_app
from resetlab.viz import StageView


def _free_port():
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def view():
    v = StageView(port=_free_port())
    yield v
    v.stop()


def test_viser_server_answers(view):
    with urllib.request.urlopen(f"http://127.0.0.1:{view.port}/", timeout=5) as r:
        assert r.status == 200 and b"<html" in r.read(2000).lower()


def test_scene_holds_the_stage(view):
    for side in ("a", "b"):
        for arm in ("1A", "1B", "1C"):
            for part in (f"mass_{arm}/body", f"actuator_{arm}", f"encoder_{arm}", f"flexure_{arm}_0"):
                assert f"/stage_{side}/{part}" in view.node_names
        assert f"/stage_{side}/central_mass" in view.node_names


def _until(condition, timeout_s=2.5):
    """Poll ``condition`` every 50 ms until it holds or ``timeout_s`` has passed; its last value."""
    for _ in range(int(timeout_s / 0.05)):
        if condition():
            return True
        time.sleep(0.05)
    return condition()


@contextmanager
def viewer(view):
    """A browser showing the view: viser counts a connection as a client once its first camera pose arrives."""
    with connect(f"ws://127.0.0.1:{view.port}", subprotocols=[Subprotocol(f"viser-v{viser.__version__}")]) as ws:
        ws.send(
            msgspec.msgpack.encode(
                {
                    "type": "ViewerCameraMessage",
                    "wxyz": (1.0, 0.0, 0.0, 0.0),
                    "position": (0.0, -0.85, 0.75),
                    "fov": 1.0,
                    "near": 0.01,
                    "far": 100.0,
                    "image_height": 480,
                    "image_width": 640,
                    "look_at": (0.0, 0.0, 0.0),
                    "up_direction": (0.0, 0.0, 1.0),
                }
            )
        )
        assert _until(view.server.get_clients)
        yield ws


def test_animation_pauses_without_a_viewer(view):
    assert _until(lambda: not view.server.get_clients())  # an earlier test's viewer may still be leaving
    time.sleep(0.3)
    t0, f0 = view.time_s, view.frames
    time.sleep(0.5)
    assert (view.time_s, view.frames) == (t0, f0)
    with viewer(view):
        time.sleep(0.5)
        assert view.frames > f0 + 5  # 30 frames per second while watched


def test_animation_advances_and_follows_the_scenario(view):
    view.gui_speed.value = 0.1
    view.set_design(("pid", "cglp_pi2d"), "sine 10 Hz 1 µm (reference)")
    with viewer(view):
        t0, f0 = view.time_s, view.frames
        time.sleep(0.5)
        assert view.time_s > t0 and view.frames > f0
        _, y_pid = view.traces["a"]
        assert abs(y_pid).max() == pytest.approx(1.0, rel=0.1)  # tracks the 1 µm sine
        x_before = tuple(view.moving["a"].position)
        time.sleep(0.3)
        assert tuple(view.moving["a"].position) != tuple(x_before)  # the controlled mass moves
    view.set_design(("pi2d", "picid"), "step 1 µm (reference)")
    assert view.time_s < 0.05 and view.labels["b"].text == "PI(CI)D (paper defaults)" and view.gui_b.value == "picid"


def test_api_drives_the_view(view):
    client = TestClient(create_app(static_dir=None, stage_view=view))
    state = client.get("/api/viz").json()
    assert state["port"] == view.port and len(state["scenarios"]) == 5
    r = client.post("/api/viz", json={"controllers": ["pid", "c_lpf"], "scenario": "sine 20 Hz 0.05 V (disturbance)"})
    assert r.status_code == 200 and r.json()["controllers"] == ["pid", "c_lpf"]
    assert client.post("/api/viz", json={"scenario": "ramp"}).status_code == 422
    assert TestClient(create_app(static_dir=None)).get("/api/viz").json()["port"] is None


def test_the_view_animates_the_design_it_is_sent(view):
    """The animated trajectory is the design's: another ω_r moves CgLp-PI²D differently, PI²D (no ω_r) the same,
    and each equals /api/simulate of the same design, plant and scenario."""
    client = TestClient(create_app(static_dir=None, stage_view=view))
    plant = {"kind": "tf", "num": [1.0e4], "den": [1.0, 10.0, 0.0], "delay_s": 0.0005}
    design = {"k_p": 3.0, "w_r_rad_s": 900.0, "gamma": 0.2, "normalize": True}
    body = {"controllers": ["pi2d", "cglp_pi2d"], "scenario": "step 1 µm (reference)", "plant": plant}
    state = client.post("/api/viz", json=body | {"params": design}).json()
    assert state["params"] == design and state["names"] == ["PI²D", "CgLp-PI²D"]
    assert state["plant"] == "the design's transfer-function plant"
    assert view.labels["b"].text.startswith("CgLp-PI²D (design on screen)")
    t_a, y_a = (a.copy() for a in view.traces["a"])
    t_b, y_b = (a.copy() for a in view.traces["b"])
    simulated = client.post(
        "/api/simulate",
        json={
            "plant": plant,
            "controllers": [{"preset": c, "params": design} for c in body["controllers"]],
            "scenario": {"kind": "step", "target": "reference", "amplitude": 1.0, "duration_s": 0.1},
            "max_points": 200_000,
            "signals": ["y"],
        },
    ).json()["results"]
    for (t, y), result in zip(((t_a, y_a), (t_b, y_b)), simulated, strict=True):
        assert np.allclose(t, result["t_s"], rtol=0, atol=1e-12) and np.allclose(y, result["y"], rtol=1e-12, atol=0)
    state = client.post("/api/viz", json=body | {"params": design | {"w_r_rad_s": 3000.0}}).json()
    assert state["params"]["w_r_rad_s"] == 3000.0
    assert np.array_equal(view.traces["a"][1], y_a)  # PI²D has no ω_r
    assert np.abs(view.traces["b"][1] - y_b).max() > 0.01  # µm: CgLp-PI²D's step changes with ω_r
    # the GUI's own selectors keep the design: only the controller changes
    view.gui_a.value = "pid"
    assert _until(lambda: view.controllers == ("pid", "cglp_pi2d"))
    assert view.params is not None and view.params["w_r_rad_s"] == 3000.0
    # without params: the paper's defaults on the stage, and it says so
    state = client.post("/api/viz", json={"controllers": ["pi2d", "cglp_pi2d"]}).json()
    assert "params" not in state and state["plant"] == "the stage model"
    assert view.labels["a"].text == "PI²D (paper defaults)"


def test_refused_view_requests_name_their_field(view):
    client = TestClient(create_app(static_dir=None, stage_view=view))
    frd = {"kind": "frd", "freq_hz": [1.0, 10.0], "re": [1.0, 0.5], "im": [0.0, -0.5]}
    for body, loc in (
        ({"plant": frd}, ["body", "plant"]),
        ({"params": {"w_r_rad_s": 1e9}}, ["body", "params", "w_r_rad_s"]),
        ({"params": {"k_q": 1.0}}, ["body", "params", "k_q"]),
        ({"params": {f"p{i}": 1.0 for i in range(33)}}, ["body", "params"]),
    ):
        r = client.post("/api/viz", json=body)
        assert r.status_code == 422 and r.json()["detail"][0]["loc"] == loc, (body, r.json())
