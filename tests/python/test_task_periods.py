"""scenarios/fig8-periods.toml: fig8's move and hold on the mismatched plant with the
controller at T_s = 1 to 20 ms (feedback_design = auto) is certified at every period, passes
its [expect] checks, and the load keeps within 0.5 mm of the planned trajectory; the runner's
own e_y, against the reference output held over a period, grows with T_s."""
import json

import numpy as np

from test_cosim import cosim, read_csv

PERIODS_MS = [1, 2, 4, 5, 8, 10, 20]


def error_to_the_planned_trajectory(header, rows):
    # The reference output changes at the ticks; between them the planned trajectory is
    # its linear interpolation.
    t, y, ref = (rows[:, header.index(name)] for name in ["t [s]", "y_L [m]", "y_L_ref [m]"])
    ticks = np.r_[0, np.nonzero(np.diff(ref))[0] + 1]
    return np.abs(y - np.interp(t, t[ticks], ref[ticks])).max()


def test_every_task_period_from_1_to_20_ms_runs_certified_and_tracks(tmp_path):
    r = cosim("fig8-periods", "--strict", "--out", str(tmp_path))
    assert r.returncode == 0 and "FAIL" not in r.stdout, r.stdout
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert sorted(s["case"] for s in summary) == sorted(f"T_s-{p}ms" for p in PERIODS_MS)
    held = {}
    for p in PERIODS_MS:
        header, rows = read_csv(tmp_path / f"fig8-periods-T_s-{p}ms-mismatch.csv")
        planned = error_to_the_planned_trajectory(header, rows)
        assert planned < 0.5e-3, (p, planned)
        held[p] = np.abs(rows[:, header.index("e_y [m]")]).max()
        for torque, limit in [("tau_MT [N.m]", 20.0), ("tau_MC [N.m]", 5.0)]:
            assert np.abs(rows[:, header.index(torque)]).max() < 0.9 * limit, (p, torque)
    # The held reference lags the moving load by up to a period: the traced error grows.
    assert held[20] > 10 * held[1] and held[1] < 0.5e-3
