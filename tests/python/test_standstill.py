"""The standstill with the holding brakes (scenarios/standstill-*.toml) through the Rust runner
and the fmpy example: their [expect] checks pass, the two masters agree, the move itself is
the brakes-off move, a new target while the brakes close starts the move without a torque
step, and a slipping brake is reported and caught."""
import csv
import json
import subprocess
import sys

import numpy as np

from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples"))
import fmpy_cosim  # noqa: E402

COSIM = str(ROOT / "target" / "release" / "cosim")


def cosim(*args):
    r = subprocess.run([COSIM, *args], capture_output=True, text=True)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    return r


def read(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    data = np.array(rows[1:], dtype=float)
    return {n: data[:, i] for i, n in enumerate(names)}


def test_every_standstill_scenario_passes_its_expectations_in_the_runner(tmp_path):
    names = [line.split()[0] for line in cosim("--list").stdout.splitlines() if line.startswith("standstill-")]
    assert len(names) == 5, names
    cosim(*names, "--strict", "--out", str(tmp_path))
    summary = json.loads((tmp_path / "summary.json").read_text())
    runs = summary["runs"] if isinstance(summary, dict) else summary
    assert len(runs) == 12 and all(r["verdict"] == "PASS" for r in runs), [(r["scenario"], r["verdict"]) for r in runs]
    by = {(r["scenario"], r["case"], r["variant"]): r for r in runs}
    # At rest on encoders: brakes closed, torques exactly 0 over the last 10 s.
    for case in ["brakes", "stick-slip"]:
        e = by[("standstill-fig8-encoders", case, "mismatch")]["envelope"]
        assert e["final_brakes_closed"] is True and e["final_torque"] == [0.0, 0.0], e
    # The push is detected and the brakes close again: within the goal of 10 s with measured
    # velocities.
    for case in ["measured", "encoders"]:
        e = by[("standstill-push", case, "mismatch")]["envelope"]
        assert 0.0 < e["standstill_return_time"] <= {"measured": 10.0, "encoders": 14.0}[case], e


def test_the_move_with_brakes_is_the_move_without_and_the_hold_is_still(tmp_path):
    cosim("fig8", "fig8-encoders", "standstill-fig8", "standstill-fig8-encoders", "--out", str(tmp_path))
    for off, on in [("fig8-nominal", "standstill-fig8-brakes-nominal"),
                    ("fig8-mismatch", "standstill-fig8-brakes-mismatch"),
                    ("fig8-encoders-mismatch", "standstill-fig8-encoders-brakes-mismatch")]:
        a, b = read(tmp_path / f"{off}.csv"), read(tmp_path / f"{on}.csv")
        closes = b["t"][np.argmax(b["standstill"] > 0)]
        assert 9.0 < closes < 30.0, (on, closes)
        move = a["t"] < closes
        for column in ["e_y", "e_phi"]:
            # Until the brakes close the two runs are the same run (the standstill only
            # watches): the maxima of the move agree within 5 %, here exactly.
            off_max, on_max = np.max(np.abs(a[column][move])), np.max(np.abs(b[column][move]))
            assert abs(on_max - off_max) <= 0.05 * off_max, (on, column, off_max, on_max)
        # Without the brakes the encoders' hold hunts; with them the torques are 0 and still.
        late = a["t"] >= a["t"][-1] - 10.0
        if "encoders" in off:
            assert np.ptp(a["tau_MT"][late]) > 1.0, "the brakes-off hold hunts"
        assert np.all(b["tau_MT"][late] == 0.0) and np.all(b["tau_MC"][late] == 0.0)
        assert np.all(b["brake_closed_T"][late] == 1.0) and np.all(b["stuck_T"][late] == 1.0)


def test_a_new_target_while_the_brakes_close_and_a_slipping_brake(tmp_path):
    cosim("standstill-retarget", "standstill-slip", "--out", str(tmp_path))
    for variant in ["nominal", "mismatch"]:
        r = read(tmp_path / f"standstill-retarget-{variant}.csv")
        t = r["t"]
        # The brakes were closing (10.0 s) when the target came (10.1 s); they open again, the
        # move starts (the reference leaves its rest) within the opening time of 0.15 s, and
        # no torque step beyond 5 % of the limits (20 and 5 N.m) on the way.
        assert r["standstill"][np.searchsorted(t, 10.05)] == 1.0
        released = t[(t > 10.1) & (r["standstill"] == 0.0)][0]
        assert released - 10.1 <= 0.15, released
        ref = r["y_L_ref"]
        moving = t[(t > 10.1) & (np.abs(ref - ref[np.searchsorted(t, 10.1)]) > 1e-9)][0]
        assert moving - 10.1 <= 0.15 + 0.01, moving
        after = (t > 9.9) & (t < 12.0)
        for tau, limit in [("tau_MT", 20.0), ("tau_MC", 5.0)]:
            assert np.max(np.abs(np.diff(r[tau][after]))) <= 0.05 * limit
        s = read(tmp_path / f"standstill-slip-{variant}.csv")
        # The carriage brake (31 N) cannot hold the 2 deg tilt (about 320 N): the slip is
        # reported, the brakes stay open, and the feedback holds the tilt.
        assert np.any(s["brake_slip"] == 1.0)
        first = np.argmax(s["brake_slip"] == 1.0)
        assert np.all(s["brake_closed_C"][first + 200:] == 0.0)
        assert np.max(np.abs(s["e_phi"][-1000:])) < np.radians(0.002)


def test_the_fmpy_example_gives_the_runners_standstill(tmp_path):
    cosim("standstill-retarget", "--out", str(tmp_path / "rust"))
    fmpy_cosim.main(["standstill-retarget", "--out", str(tmp_path / "py"), "--no-plots"])
    for variant in ["nominal", "mismatch"]:
        a = read(tmp_path / "rust" / f"standstill-retarget-{variant}.csv")
        b = read(tmp_path / "py" / f"standstill-retarget-{variant}.csv")
        assert a.keys() == b.keys() and "brake_closed_T" in a
        worst = max(float(np.max(np.abs(a[k] - b[k]))) for k in a)
        assert worst < 1e-9, worst
