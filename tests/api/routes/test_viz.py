"""/api/viz without the 3D view, and with a stand-in for it (the view itself: tests/viz/test_stage3d.py)."""

import pytest

from resetlab.api import deps
from resetlab.viz import BackgroundStageView


class FakeView:
    port, node_names = 8123, ["/stage_a/central_mass", "/stage_b/central_mass"]

    def __init__(self):
        self.controllers, self.scenario = ("pi2d", "cglp_pi2d"), "step 1 µm (reference)"
        self.names, self.params, self.plant_text = ("PI²D", "CgLp-PI²D"), None, "the stage model"
        self.plant_kind = "stage"

    def set_design(self, controllers, scenario, params=None, plant=None, plant_kind="stage"):
        if scenario.startswith("ramp"):
            raise ValueError("scenario must be one of ...")
        self.controllers, self.scenario, self.params, self.plant_kind = tuple(controllers), scenario, params, plant_kind


@pytest.fixture
def view(client):
    fake = FakeView()
    client.app.dependency_overrides[deps.stage_view] = lambda: fake
    yield fake
    del client.app.dependency_overrides[deps.stage_view]


def test_without_the_view(client, assert_refused):
    assert client.get("/api/viz").json() == {
        "status": "off",
        "port": None,
        "scenarios": [],
        "controllers": None,
        "scenario": None,
    }
    assert_refused(client.post("/api/viz", json={}), ["body"], "not running")


def test_the_view_is_driven(client, view, assert_refused):
    state = client.get("/api/viz").json()
    assert state["status"] == "running" and state["port"] == 8123 and state["nodes"] == 2
    assert state["controllers"] == ["pi2d", "cglp_pi2d"]
    assert len(state["scenarios"]) == 5
    r = client.post("/api/viz", json={"controllers": ["pid", "c_lpf"], "scenario": "sine 20 Hz 0.05 V (disturbance)"})
    assert r.status_code == 200 and r.json()["controllers"] == ["pid", "c_lpf"] and view.controllers == ("pid", "c_lpf")
    assert_refused(client.post("/api/viz", json={"scenario": "ramp"}), ["body", "scenario"], "one of")
    assert_refused(client.post("/api/viz", json={"controllers": ["pid", "lqr"]}), ["body", "controllers", 1])


def test_the_view_is_sent_the_design(client, view, assert_refused):
    plant = {"kind": "tf", "num": [1.0e4], "den": [1.0, 10.0, 0.0], "delay_s": 0.0005}
    r = client.post("/api/viz", json={"params": {"w_r_rad_s": 900.0}, "plant": plant})
    assert r.status_code == 200 and r.json()["params"] == {"w_r_rad_s": 900.0}
    assert view.params == {"w_r_rad_s": 900.0} and view.plant_kind == "tf"
    frd = {"kind": "frd", "freq_hz": [1.0, 10.0], "re": [1.0, 0.5], "im": [0.0, -0.5]}
    assert_refused(client.post("/api/viz", json={"plant": frd}), ["body", "plant"], "time-domain")


def test_while_the_view_starts_and_once_it_runs(client, assert_refused):
    """The view the server starts in the background: "starting" (GET answers, POST is a 503 with Retry-After),
    then the view's own state once its thread has built it."""
    background = BackgroundStageView(port=8123, build=lambda host, port: FakeView())
    client.app.dependency_overrides[deps.stage_view] = lambda: background
    try:
        assert client.get("/api/viz").json() == {
            "status": "starting",
            "port": None,
            "scenarios": [],
            "controllers": None,
            "scenario": None,
        }
        r = client.post("/api/viz", json={"controllers": ["pid", "c_lpf"]})
        assert r.status_code == 503 and r.headers["retry-after"] == "1"
        assert r.json()["detail"][0]["loc"] == ["body"] and "starting" in r.json()["detail"][0]["msg"]
        assert_refused(client.post("/api/viz", json={"scenario": 3}), ["body", "scenario"])  # the body first
        fake = background.start()
        assert isinstance(fake, FakeView) and background.status == "running"
        state = client.get("/api/viz").json()
        assert (state["status"], state["port"], state["names"]) == ("running", 8123, ["PI²D", "CgLp-PI²D"])
        r = client.post("/api/viz", json={"controllers": ["pid", "c_lpf"]})
        assert r.status_code == 200 and fake.controllers == ("pid", "c_lpf") == tuple(r.json()["controllers"])
    finally:
        del client.app.dependency_overrides[deps.stage_view]


def test_a_view_that_could_not_start(client, assert_refused):
    def broken(host, port):
        raise OSError(98, "Address already in use")

    background = BackgroundStageView(port=8123, build=broken)
    assert background.start() is None
    client.app.dependency_overrides[deps.stage_view] = lambda: background
    try:
        state = client.get("/api/viz").json()
        assert (state["status"], state["port"]) == ("failed", None)
        assert state["error"] == "the 3D view could not start (OSError: [Errno 98] Address already in use)"
        assert_refused(client.post("/api/viz", json={}), ["body"], "could not start")
    finally:
        del client.app.dependency_overrides[deps.stage_view]
