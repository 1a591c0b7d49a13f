"""The hoisting loop with fmpy as the master (examples/fmpy_hoist.py): the pick-up at rest and
the lowering meet the goals of their scenario files' [expect.hoist] tables, as in the Rust
runner, and a scenario without the hoist axis switched on would drop the load (the goals
can fail)."""
import pathlib
import sys
import tomllib

import numpy as np

from conftest import ROOT, dist_fmu

sys.path.insert(0, str(ROOT / "examples"))
import fmpy_hoist  # noqa: E402


def mismatch():
    with open(ROOT / "scenarios" / "variants" / "mismatch.toml", "rb") as f:
        return tomllib.load(f)


def goals_of(name, variant, scenario=None):
    dist_fmu("CranePlant")
    s = scenario or fmpy_hoist.cosim.load_scenario(name, fmpy_hoist.HOIST_DIR)
    rows = fmpy_hoist.run(s, {}, variant, ROOT / "dist", mismatch())
    return s, rows, fmpy_hoist.goals(rows, s["step"])


def test_a_pick_up_at_rest_meets_its_goals_through_fmpy():
    s, rows, g = goals_of("hoist-pick-up", "mismatch")
    expect = s["expect"]["hoist"]
    assert g["height_max_mm"] <= expect["max_height_error_mm"], g
    assert g["height_steady_mm"] <= expect["steady_height_error_mm"], g
    assert g["y_L_max_mm"] <= expect["max_y_L_error_mm"] and g["phi_L_max_deg"] <= expect["max_phi_L_error_deg"], g
    assert all(p <= m for p, m in zip(g["tau_peaks"], expect["max_torques"])), g
    # The load was picked up: the plant carries 2000 kg and the load cell reads it (+3 %).
    col = {c: rows[:, i] for i, c in enumerate(fmpy_hoist.COLUMNS)}
    assert col["m_L"][-1] == 2000.0 and abs(col["m_L_meas"][-1] / 2060.0 - 1.0) < 1e-3
    # The sag is the feedback's (the load cell lags): a few mm, not nothing.
    assert g["height_max_mm"] > 1.0, g


def test_lowering_2_to_8_m_keeps_the_load_still_through_fmpy():
    s, rows, g = goals_of("hoist-lowering", "nominal")
    expect = s["expect"]["hoist"]
    assert g["y_L_max_mm"] <= expect["max_y_L_error_mm"] and g["phi_L_max_deg"] <= expect["max_phi_L_error_deg"], g
    assert g["height_max_mm"] <= expect["max_height_error_mm"], g
    col = {c: rows[:, i] for i, c in enumerate(fmpy_hoist.COLUMNS)}
    assert abs(col["l_R"][-1] - 8.0) < 1e-3 and abs(col["l_R"][0] - 2.0) < 1e-9


def test_without_the_hoist_axis_the_controller_drops_the_load():
    s = fmpy_hoist.cosim.load_scenario("hoist-pick-up", fmpy_hoist.HOIST_DIR)
    s = dict(s, duration=3.0, controller=dict(s["controller"], hoist=False))
    _, rows, g = goals_of(None, "nominal", s)
    col = {c: rows[:, i] for i, c in enumerate(fmpy_hoist.COLUMNS)}
    assert np.all(col["tau_MH"] == 0.0)
    assert col["l_R"][-1] > 5.0, col["l_R"][-1]
