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


def test_fmpy_cosim_runs_a_hoisting_scenario_through_the_hoisting_master(tmp_path, capsys):
    """`examples/fmpy_cosim.py SCENARIO --scenario-dir scenarios/hoist`: a scenario that
    hoists (plant and controller) runs with the hoist wired, as examples/fmpy_hoist.py runs
    it; shortened here to the pick-up and 5 s after it, nominal."""
    import fmpy_cosim

    dist_fmu("CranePlant")
    folder = tmp_path / "scenarios" / "hoist"
    folder.mkdir(parents=True)
    (tmp_path / "scenarios" / "variants").mkdir()
    (tmp_path / "scenarios" / "variants" / "mismatch.toml").write_text(
        (ROOT / "scenarios" / "variants" / "mismatch.toml").read_text())
    text = (ROOT / "scenarios" / "hoist" / "hoist-pick-up.toml").read_text()
    text = text.replace("duration = 70.0", 'duration = 10.0\nvariants = ["nominal"]')
    assert "duration = 10.0" in text
    (folder / "hoist-pick-up.toml").write_text(text)
    out = tmp_path / "out"
    fmpy_cosim.main(["hoist-pick-up", "--scenario-dir", str(folder), "--out", str(out), "--no-plots"])
    printed = capsys.readouterr().out
    assert "hoist-pick-up-nominal: y_L" in printed and "height" in printed, printed
    rows = np.genfromtxt(out / "hoist-pick-up-nominal.csv", delimiter=",", skip_header=1)
    s = fmpy_hoist.cosim.load_scenario("hoist-pick-up", folder)
    direct = fmpy_hoist.run(s, {"name": ""}, "nominal", ROOT / "dist", mismatch())
    assert rows.shape == direct.shape and np.array_equal(rows, direct)
    col = {c: rows[:, i] for i, c in enumerate(fmpy_hoist.COLUMNS)}
    # The hoist holds the picked-up load: 2000 kg, the rope within 5 mm of 4.85 m, lifting.
    assert col["m_L"][-1] == 2000.0 and np.all(np.abs(col["l_R"] - 4.85) < 5e-3), np.abs(col["l_R"] - 4.85).max()
    assert col["tau_MH"][-1] > 90.0, col["tau_MH"][-1]
