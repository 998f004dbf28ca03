"""What a plan writes (issue 27): plan.csv holds only what the robot does, one documented column set
per task, legible figures, solvers silent unless asked."""

from __future__ import annotations

import dataclasses
import os
import re
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from commaware.channel import ChannelParams, read_campaign
from commaware.channel.maps import predict_map
from commaware.clustering import plan_collect, sensor_layout
from commaware.clustering.plan import COLLECT_COLUMNS
from commaware.fixed_path import plan_drive
from commaware.fixed_path.plan import DRIVE_COLUMNS
from commaware.router import plan_relay
from commaware.router.plan import RELAY_COLUMNS
from commaware.site_visit import plan_visit
from commaware.site_visit.plan import VISIT_COLUMNS
from conftest import EXAMPLE_CSV, EXAMPLE_TASK_SPECS, EXAMPLE_YAML, REPO, example_plan_inputs

PARAMS_MW = ChannelParams(alpha_db=22.0, n_pl=2.5, xi2_db=16.0, beta_m=3.0, rho2_db=2.0)
COLUMNS = {"relay": RELAY_COLUMNS, "drive": DRIVE_COLUMNS, "visit": VISIT_COLUMNS, "collect": COLLECT_COLUMNS}
EXTENT = (0.0, 40.0, 0.0, 30.0)


@pytest.fixture(scope="module")
def maps():
    links = read_campaign(EXAMPLE_CSV, EXAMPLE_YAML).links()
    return {tx: predict_map(s, PARAMS_MW, EXTENT, 1.0, unit="1/mW", campaign="example", tx_id=tx, tx_power_dbm=20.0)
            for tx, s in links.items()}


def assert_legs_join(t: pd.DataFrame, start, end, tol: float = 1e-9) -> None:
    """Rows are legs the robot executes: the first starts at ``start``, each starts where the previous
    ended, the last ends at ``end``; a leg's length is the distance between its ends (so a zero-length
    row starts and ends at one point); times run on without gaps. ``tol``: m and s (a CSV read back
    carries 10 significant digits)."""
    a = t[["x0_m", "y0_m"]].to_numpy()
    b = t[["x1_m", "y1_m"]].to_numpy()
    np.testing.assert_allclose(a[0], start, atol=tol)
    np.testing.assert_allclose(a[1:], b[:-1], atol=tol)
    np.testing.assert_allclose(b[-1], end, atol=tol)
    np.testing.assert_allclose(t["length_m"], np.linalg.norm(b - a, axis=1), rtol=tol, atol=tol)
    assert np.all(t["duration_s"] >= 0)
    np.testing.assert_allclose(t["t_start_s"].iloc[1:], np.cumsum(t["duration_s"])[:-1], rtol=tol, atol=tol)
    assert list(t["leg"]) == list(range(1, len(t) + 1))


# ----------------------------------------------------------------------------- visit
VISITS = {
    "three POIs": ([38.0, 28.0], [[30.0, 20.0], [20.0, 25.0], [10.0, 28.0]], 50.0, 200.0, {}),
    "go or not, no POI": ([38.0, 28.0], [], 0.0, 300.0, {"q_start_bits_per_hz": 600.0}),
    "data at the start": ([8.0, 8.0], [[30.0, 25.0], [36.0, 10.0]], 20.0, 150.0, {"q_start_bits_per_hz": 300.0}),
}


@pytest.mark.parametrize("case", VISITS)
def test_visit_table_has_no_row_towards_a_point_the_robot_does_not_reach(maps, case):
    start, pois, q, t_tot, kw = VISITS[case]
    plan = plan_visit(maps["ap1"], start, pois, q, t_tot, **kw)
    t = plan.table()
    assert list(t.columns) == list(VISIT_COLUMNS)
    assert_legs_join(t, start, plan.end_m)
    # the robot ends at the start of the solver's last sub-route (reached, not driven), not at its far end
    r = plan.route
    np.testing.assert_allclose(plan.end_m, [r["x0_m"][-1], r["y0_m"][-1]])
    stops, moves = t[t["action"] == "stop"], t[t["action"] == "move"]
    assert set(t["action"]) <= {"stop", "move"}
    assert np.all(stops["length_m"] == 0) and np.all(moves["length_m"] > 0)
    np.testing.assert_allclose(stops[["x0_m", "y0_m"]].to_numpy(), plan.stop_points_m)
    # what is written is what was planned: the same time, bits and energies
    assert t["duration_s"].sum() == pytest.approx(plan.times_s["moving_s"] + plan.times_s["stopped_s"], rel=1e-12)
    assert moves["duration_s"].sum() == pytest.approx(plan.times_s["moving_s"], rel=1e-12)
    assert t["t_transmit_s"].sum() == pytest.approx(plan.times_s["transmitting_s"], rel=1e-9)
    assert t["t_wait_s"].sum() == pytest.approx(plan.times_s["waiting_s"], rel=1e-9, abs=1e-9)
    assert t["bits_per_hz"].sum() == pytest.approx(float(np.sum(r["bits_per_hz"])), rel=1e-9)
    assert t["e_comm_j"].sum() == pytest.approx(plan.comm_energy_j, rel=1e-9)
    assert t["e_motion_j"].sum() == pytest.approx(plan.motion_energy_j, rel=1e-9)
    assert np.all(t["t_transmit_s"] <= t["duration_s"] * (1 + 1e-9) + 1e-12)


def test_a_stop_on_a_driven_sub_route_comes_first_and_splits_its_transmission(maps):
    """A sub-route with a stop and a drive becomes two legs: the stop at its start, then the drive; the
    transmission the route assigns to the stop is the stop leg's, the rest is the drive's."""
    start, pois, q, t_tot, kw = VISITS["three POIs"]
    plan = plan_visit(maps["ap1"], start, pois, q, t_tot, **kw)
    r = {k: np.array(v, dtype=float) for k, v in plan.route.items()}
    h = 3  # a driven sub-route: give it a 5 s stop, 2 s of it transmitting (from the final stop's time)
    tau = r["t_move_s"][h]
    r["t_stop_s"][h], r["t_transmit_s"][h], r["t_transmit_stopped_s"][h], r["t_wait_s"][h] = 5.0, tau + 2.0, 2.0, 3.0
    r["bits_per_hz"][h], r["e_comm_j"][h] = 10.0, 1.0
    r["t_stop_s"][-1] -= 5.0
    r["t_wait_s"][-1] -= 5.0
    t = dataclasses.replace(plan, route=r).table()
    assert_legs_join(t, start, plan.end_m)
    legs = t[t["sub_route"] == h + 1]
    assert list(legs["action"]) == ["stop", "move"]
    stop, move = legs.iloc[0], legs.iloc[1]
    assert (stop["x0_m"], stop["y0_m"]) == (stop["x1_m"], stop["y1_m"]) == (r["x0_m"][h], r["y0_m"][h])
    assert (stop["duration_s"], stop["t_transmit_s"], stop["t_wait_s"]) == (5.0, 2.0, 3.0)
    assert move["duration_s"] == pytest.approx(tau) and move["t_transmit_s"] == pytest.approx(tau)
    share = 2.0 / (tau + 2.0)
    assert stop["bits_per_hz"] == pytest.approx(10.0 * share) and move["bits_per_hz"] == pytest.approx(10.0 * (1 - share))
    assert stop["e_comm_j"] + move["e_comm_j"] == pytest.approx(1.0)
    assert stop["e_motion_j"] == 0.0 and move["e_motion_j"] == pytest.approx(r["e_motion_j"][h])
    assert t["duration_s"].sum() == pytest.approx(t_tot)


# ----------------------------------------------------------------------------- drive, collect, relay
def test_drive_table_stops_at_the_start_of_its_sub_trajectory_then_drives_it(maps):
    path = [[2.0, 28.0], [38.0, 28.0], [38.0, 2.0]]
    plan = plan_drive(maps["ap1"], path, 500.0, 120.0)
    t = plan.table()
    assert list(t.columns) == list(DRIVE_COLUMNS)
    assert_legs_join(t, path[0], path[-1])
    s = plan.solution
    stopped = np.flatnonzero(s.t_st_s > 1e-9)
    assert stopped.size >= 1  # this instance stops (Theorem 2: once, on the best sub-trajectory)
    stops = t[t["action"] == "stop"]
    assert list(stops["sub_trajectory"]) == list(stopped + 1)
    np.testing.assert_allclose(stops[["x0_m", "y0_m"]].to_numpy(), plan.starts_m[stopped])
    assert np.all(stops["length_m"] == 0) and np.all(stops["speed_mps"] == 0) and np.all(stops["e_motion_j"] == 0)
    moves = t[t["action"] == "move"]
    assert list(moves["sub_trajectory"]) == list(range(1, plan.problem.n + 1))
    np.testing.assert_allclose(moves["speed_mps"], moves["length_m"] / moves["duration_s"], rtol=1e-9)
    e = plan.energies()
    assert t["e_comm_j"].sum() == pytest.approx(e["comm_j"], rel=1e-9)
    assert t["e_motion_j"].sum() == pytest.approx(e["motion_j"], rel=1e-9)
    assert t["bits_per_hz"].sum() == pytest.approx(500.0, rel=1e-6)
    assert t["duration_s"].sum() == pytest.approx(float(np.sum(s.t_mo_s + s.t_st_s)), rel=1e-12)
    np.testing.assert_allclose(t["bits_per_hz"], t["rate_bits_per_s_hz"] * t["duration_s"], rtol=1e-6, atol=1e-9)


@pytest.mark.parametrize("varpi", [0.1, 0.01])
def test_collect_table_is_one_period_of_the_tour(maps, varpi):
    sensors = sensor_layout(EXTENT, 50, seed=1)
    plan = plan_collect(maps["ap1"], sensors, extent_m=EXTENT, varpi=varpi)
    t = plan.table()
    assert list(t.columns) == list(COLLECT_COLUMNS)
    first = plan.plan.stops_m[0]
    assert_legs_join(t, first, first)  # the tour closes: the last drive returns to the first stop
    assert set(t["action"]) <= {"collect", "move"}
    collects, moves = t[t["action"] == "collect"], t[t["action"] == "move"]
    assert np.all(collects["length_m"] == 0) and np.all(collects["n_sensors"] >= 1)
    assert collects["n_sensors"].sum() == 50
    prm = plan.params
    assert collects["duration_s"].sum() == pytest.approx(prm.t_tot_s - prm.motion_budget_s, rel=1e-12)
    assert t["e_comm_j"].sum() == pytest.approx(plan.plan.comm_j, rel=1e-9)
    assert t["e_motion_j"].sum() == pytest.approx(plan.plan.motion_j, rel=1e-9)
    assert moves["duration_s"].sum() == pytest.approx(float(np.sum(plan.plan.times_s)), rel=1e-9)
    if plan.plan.n_stops == 1:
        assert len(moves) == 0  # nowhere to drive


def test_relay_table_has_one_row_per_router(maps):
    plan = plan_relay(maps["ap1"], maps["ap2"], 2)
    t = plan.table()
    assert list(t.columns) == list(RELAY_COLUMNS)
    assert list(t["router"]) == [1, 2]
    np.testing.assert_allclose(t[["x_m", "y_m"]].to_numpy(), plan.routers_m)
    np.testing.assert_allclose(np.r_[t["ber_link_in"], t["ber_link_out"].iloc[-1]], plan.link_ber)


# ----------------------------------------------------------------------------- the written CSV, the README
SPECS = EXAMPLE_TASK_SPECS


@pytest.fixture(scope="module")
def written(tmp_path_factory):
    """run_plan of each task on the example campaign: (spec, plan.json, plan.csv frame, captured figure)."""
    from commaware import io
    from commaware.plans import pipeline

    tmp = tmp_path_factory.mktemp("plans")
    _, _, inputs = example_plan_inputs(tmp)
    figures = {}
    save = io.save_figure
    out = {}
    mp = pytest.MonkeyPatch()
    try:
        for task, extra in SPECS.items():
            def keep(fig, path, _task=task, **kw):
                figures[_task] = fig
                save(fig, path, **kw)

            mp.setattr(io, "save_figure", keep)
            spec = {"task": task, "tx": {"campaign": "example", "tx_id": "ap1"}, **extra}
            d = tmp / task
            pipeline.run_plan(d / "plan.json", d / "plan.csv", d / "plan.png", f"p_{task}", spec, inputs)
            out[task] = (spec, io.read_json(d / "plan.json"), pd.read_csv(d / "plan.csv"), figures[task])
    finally:
        mp.undo()
    return out


@pytest.mark.parametrize("task", list(SPECS))
def test_plan_csv_has_exactly_the_documented_columns(written, task):
    _, _, csv, _ = written[task]
    assert list(csv.columns) == list(COLUMNS[task])
    assert len(csv) >= 1 and not csv.isna().any().any()


def test_written_visit_csv_ends_where_plan_json_says_the_robot_ends(written):
    spec, doc, csv, _ = written["visit"]
    assert_legs_join(csv, spec["start_m"], doc["plan_result"]["end_m"], tol=1e-6)
    zero = csv[csv["length_m"] == 0]
    np.testing.assert_array_equal(zero[["x0_m", "y0_m"]].to_numpy(), zero[["x1_m", "y1_m"]].to_numpy())


def test_readme_lists_each_tasks_columns():
    text = (REPO / "data" / "README.md").read_text(encoding="utf-8")
    section = text[text.index("## 7. Plans on your campaign"):]
    for task, cols in COLUMNS.items():
        const = f"{task.upper()}_COLUMNS"
        i = section.index(f"`{task}` (`")
        assert const in section[i:i + 200], const
        block = section[i:].split("\n\n")[1]  # the caption, a blank line, the table
        names = re.findall(r"^\| `([a-z0-9_]+)` \|", block, flags=re.M)
        assert names == list(cols), (task, names)


@pytest.mark.parametrize("task", list(SPECS))
def test_figure_axes_and_colour_bars_do_not_overlap(written, task):
    """Every colour scale has its own bar: no two bars (with their ticks and labels) overlap each
    other or the map."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = written[task][3]
    canvas = FigureCanvasAgg(fig)  # the saved figure was closed: draw it again as it was saved
    canvas.draw()
    renderer = canvas.get_renderer()
    main = fig.axes[0]
    bars = fig.axes[1:]
    assert len(bars) == (2 if task == "drive" else 1)
    boxes = [b.get_tightbbox(renderer) for b in bars]
    for k, box in enumerate(boxes):
        assert not box.overlaps(main.get_window_extent(renderer)), (task, k)
        for other in boxes[k + 1:]:
            assert not box.overlaps(other), task


# ----------------------------------------------------------------------------- solvers silent unless asked
_MAP = """
import numpy as np
from commaware.channel import ChannelParams
from commaware.channel.maps import ChannelMap
p = ChannelParams(alpha_db=22.0, n_pl=2.5, xi2_db=16.0, beta_m=3.0, rho2_db=2.0)
x, y = np.arange(0, 40.01, 1.0), np.arange(0, 30.01, 1.0)
X, Y = np.meshgrid(x, y)
mean = p.alpha_db - 10 * p.n_pl * np.log10(np.maximum(np.hypot(X - 5, Y - 5), 0.5))
m = ChannelMap.from_db(x, y, mean, np.full_like(mean, 1.0), (5.0, 5.0), p, unit="1/W")
"""
CALLS = {
    "plan_visit": ("from commaware.site_visit import plan_visit\n"
                   "plan_visit(m, [38.0, 28.0], [[30.0, 20.0], [20.0, 25.0]], 50.0, 200.0{v})",
                   r"Running HiGHS|HiGHS v"),
    "plan_drive": ("from commaware.fixed_path import plan_drive\n"
                   "plan_drive(m, [[2.0, 28.0], [38.0, 28.0]], 100.0, 60.0{v})", r"Clarabel"),
}


@pytest.mark.parametrize("call", list(CALLS))
@pytest.mark.parametrize("verbose", [False, True])
def test_solvers_are_silent_unless_asked(capfd, call, verbose):
    """A fresh process (no HiGHS instance built yet): no solver banner or log by default, the log with
    verbose=True."""
    code, banner = CALLS[call]
    src = _MAP + code.format(v=", verbose=True" if verbose else "") + "\nprint('done')\n"
    env = {**os.environ, "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")])}
    subprocess.run([sys.executable, "-c", src], check=True, env=env)
    out, err = capfd.readouterr()
    assert "done" in out
    found = re.search(banner, out + err)
    assert bool(found) == verbose, (out + err)[:2000]
    if not verbose:
        assert out.strip() == "done" and "HiGHS" not in err
