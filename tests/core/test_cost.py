"""The cost model: what it refuses and admits, its sizes as upper bounds of real answers, the clusters it sees."""

import numpy as np
import pytest

from resetlab.api import compute
from resetlab.api.schemas import AnalyzeRequest, ClosedLoopCheckRequest, ControllerSpec, TableRequest
from resetlab.api.serialize import dumps
from resetlab.core import cost
from resetlab.core.presets import PRESETS

LEAF = {"tf": {"num": [1], "den": [1, 1]}}


def analyze_request(controllers, points, harmonics=9, **flags) -> AnalyzeRequest:
    return AnalyzeRequest.model_validate(
        {
            "controllers": controllers,
            "grid": {"f_min_hz": 1.0, "f_max_hz": 1e4, "points": points},
            "harmonics": harmonics,
            **flags,
        }
    )


def test_the_issues_probe_is_refused_naming_the_limit_the_estimate_and_the_shape():
    req = analyze_request([{"preset": "cglp_pi2d", "params": {"w_r_rad_s": 1400.0 + k}} for k in range(16)], 20_000, 99)
    c = compute.analyze_cost(req)
    assert c.work_s > 3 * cost.WORK_BUDGET_S
    with pytest.raises(cost.OverBudget) as exc:
        cost.check(c)
    msg = str(exc.value)
    assert msg.startswith(f"estimated {c.work_s:.3g} s of work exceeds the 10 s budget: ")
    assert "16 controllers × 20000 frequencies × 99 harmonics with closed_loop" in msg
    assert "fewer frequencies or harmonics" in msg
    assert exc.value.field is None


def test_an_answer_over_200_mb_is_refused_by_its_size():
    # linear controllers without the closed loop: modest work, ~100 MB of JSON each
    req = analyze_request([{"preset": "pid"}] * 3, 20_000, 99, closed_loop=False, margins=False)
    c = compute.analyze_cost(req)
    assert c.work_s < cost.WORK_BUDGET_S and c.answer_bytes > cost.ANSWER_BUDGET_BYTES
    with pytest.raises(cost.OverBudget, match=r"MB answer exceeds the 200 MB budget: 3 controllers × 20000"):
        cost.check(c)


def test_forty_equal_first_order_leaves_with_margins_are_refused():
    # 21-31 s measured: 40 repeated eigenvalues, one cluster, evaluated per frequency
    req = analyze_request([{"blocks": {"series": [LEAF] * 40, "reset": 0}}], 1000)
    c = compute.analyze_cost(req)
    with pytest.raises(cost.OverBudget, match=r"\(40 states, 40 repeated eigenvalues\)"):
        cost.check(c)


def test_the_uis_requests_are_admitted_with_room():
    full = compute.analyze_cost(analyze_request([{"preset": p} for p in PRESETS], 1000))
    drag = compute.analyze_cost(analyze_request([{"preset": "cglp_pi2d"}] * 4, 320, closed_loop=False, margins=False))
    assert cost.check(full) is full and full.work_s < cost.WORK_BUDGET_S / 3
    assert drag.work_s < 0.1 and drag.answer_bytes < 1e6


@pytest.mark.parametrize(
    "body",
    [
        {"controllers": [{"preset": p} for p in PRESETS], "harmonics": 9},
        {"controllers": [{"preset": "c_iblpf"}], "harmonics": 49, "closed_loop": False},
        {"controllers": [{"blocks": {"series": [LEAF] * 6, "reset": 0.2}}], "harmonics": 15},
    ],
)
def test_the_answer_estimate_bounds_the_real_answer_within_a_factor_of_two(body):
    req = AnalyzeRequest.model_validate(body | {"grid": {"f_min_hz": 0.5, "f_max_hz": 2e3, "points": 300}})
    real = len(dumps(compute.Computations().analyze(req).content()))
    est = compute.analyze_cost(req).answer_bytes
    assert real <= est <= 2 * real


def test_cluster_sizes():
    assert cost.system_shape(np.diag([-1.0, -2.0, -3.0])).cluster == 1
    jordan = -np.eye(5) + np.diag(np.ones(4), 1)
    assert cost.system_shape(jordan).cluster == 5
    assert cost.system_shape(np.diag([0.0, 0.0, -1.0, -1.0005, -50.0])).cluster == 2
    s = compute._shape(ControllerSpec.model_validate({"blocks": {"series": [LEAF] * 40, "reset": 0}}).to_core(0))
    assert (s.states, s.cluster) == (40, 40)


def test_a_series_with_a_linear_tail_is_costed_on_its_reset_head():
    s = compute._shape(ControllerSpec(preset="cglp_pi2d").to_core(0))
    assert s.states < 6 and s.tail > 0 and s.states + s.tail == 6


def test_simulation_memory_and_work_grow_with_samples_and_lanes():
    small = cost.simulate([6] * 8, 2, 600_000, 5000, ("e", "y", "u", "cumulative_psd"))
    longer = cost.simulate([6] * 16, 2, 1_200_000, 5000, ("e", "y", "u", "cumulative_psd"))
    at_1_mhz = cost.simulate([6], 2, 10_000_000, 5000, ("e",), 1e6)  # 10 s
    assert cost.check(small) is small
    assert longer.work_s > 3.9 * small.work_s  # twice the lanes, twice the samples
    assert at_1_mhz.work_s < cost.WORK_BUDGET_S and at_1_mhz.memory_bytes == 8 * 10_000_000 * (3 + 8)
    with pytest.raises(cost.OverBudget, match="working memory exceeds the 600 MB budget: 10,000,000 samples") as exc:
        cost.check(at_1_mhz, "scenario.duration_s")
    assert exc.value.field == "scenario.duration_s"


def test_the_check_of_slow_settling_controllers_counts_the_long_phase():
    short = cost.closed_loop_check([7] * 2, 2, [40_000] * 40, False, 9, [5000] * 40)
    long = cost.closed_loop_check([7] * 2, 2, [40_000] * 40, True, 9, [5000] * 40)
    assert long.work_s > short.work_s + 3.0  # LONG_BUDGET: 3e9 operations
    assert long.memory_bytes == 10 * 8 * 2 * 40 * 5000 and short.memory_bytes == 10 * 8 * 2 * 40 * 2000


def test_the_uis_table_and_closed_loop_sweep_are_admitted():
    table = TableRequest.model_validate({})  # the UI's: 60 s, no quantisation
    c = compute.table_cost(table, table.plant.to_core(), {})
    assert cost.check(c) is c and c.work_s < 0.8 * cost.WORK_BUDGET_S
    sweep = ClosedLoopCheckRequest.model_validate(
        {"controllers": [{"preset": "c_iblpf"}], "freq_hz": [round(10 ** (3 * i / 39), 4) for i in range(15)]}
    )  # one slow-settling controller × the UI's 15 frequencies per request
    plant = sweep.plant.to_core()
    c = compute.check_cost(sweep, plant, [compute.controller(sweep.controllers[0], 0)])
    assert "slow-settling" in c.shape and c.work_s < 0.5 * cost.WORK_BUDGET_S
