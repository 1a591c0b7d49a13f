"""Envelope scenarios: the fmpy example and the Rust runner agree on the torque delay,
the initial state, the envelope columns and the [expect] verdicts; --strict turns a FAIL into
exit status 1."""
import json

import numpy as np
import pytest

from conftest import ROOT
from test_cosim import cosim, fmpy_cosim, read_csv

SCENARIO = """
name = "envelope-short"
description = "0.2 m move in 3 s from a 1 deg rope angle, torque delay per case"
duration = 4.0
variants = ["nominal"]

[plant]
m_L = 930.0
l_R0 = 4.85
phi_R_0 = 0.0174533

[controller]
transition_time_y = 3.0

[[targets]]
t = 0.2
y_L = 0.2

[[cases]]
name = "no-delay"

[[cases]]
name = "delay"
torque_delay_steps = 5

[expect]
max_end_stop_contacts = 0
final_y_L_error_mm = 1e-6
flags = ["saturated_T", "no_such_flag"]
"""


@pytest.fixture
def scenarios(tmp_path):
    d = tmp_path / "scenarios"
    (d / "variants").mkdir(parents=True)
    (d / "variants" / "mismatch.toml").write_text((ROOT / "scenarios" / "variants" / "mismatch.toml").read_text())
    (d / "envelope-short.toml").write_text(SCENARIO)
    return d


def test_fmpy_and_the_runner_agree_on_an_envelope_scenario(tmp_path, scenarios):
    r = cosim("envelope", "--scenarios", str(scenarios), "--out", str(tmp_path / "rust"))
    assert "FAIL" in r.stdout and "no_such_flag raised" in r.stdout
    strict = cosim("envelope-short", "--strict", "--scenarios", str(scenarios), "--out", str(tmp_path / "r2"), check=False)
    assert strict.returncode == 1
    summary = json.loads((tmp_path / "rust" / "summary.json").read_text())
    assert {s["case"] for s in summary} == {"no-delay", "delay"}
    assert all(s["verdict"] == "FAIL" for s in summary)
    fmpy_cosim.main(["envelope", "--scenario-dir", str(scenarios), "--out", str(tmp_path / "py"), "--no-plots"])
    with pytest.raises(SystemExit):
        fmpy_cosim.main(["envelope-short", "--strict", "--scenario-dir", str(scenarios), "--out", str(tmp_path / "p2"),
                         "--no-plots"])
    for case in ["no-delay", "delay"]:
        h1, a = read_csv(tmp_path / "rust" / f"envelope-short-{case}-nominal.csv")
        h2, b = read_csv(tmp_path / "py" / f"envelope-short-{case}-nominal.csv")
        assert h1 == h2 and "end_stop_T [1]" in h1 and "tau_MT_applied [N.m]" in h1
        assert a.shape == b.shape and np.max(np.abs(a - b)) < 1e-9
        tau, applied = a[:, h1.index("tau_MT [N.m]")], a[:, h1.index("tau_MT_applied [N.m]")]
        if case == "delay":
            assert np.array_equal(applied[5:], tau[:-5])
        else:
            assert np.array_equal(applied, tau)
        # The initial rope angle reaches the plant.
        assert abs(a[0, h1.index("phi_R [rad]")] - 0.0174533) < 1e-12
    trace = fmpy_cosim.run_trace(fmpy_cosim.load_scenario("envelope-short", scenarios), {"name": "delay", "torque_delay_steps": 5},
                                 "nominal", ROOT / "dist", {"factors": {}, "set": {}})
    expect = {"max_end_stop_contacts": 0, "flags": ["saturated_T", "no_such_flag"]}
    e = fmpy_cosim.envelope(trace, 1e-3, expect)
    checks = fmpy_cosim.check(e, expect)
    # The start from a swinging rope saturates the trolley; the unknown flag fails.
    assert [c[2] for c in checks] == [True, True, False] and e["end_stop_contacts"] == 0
    # The torque noise above 20 Hz: the same filter and figure as the runner's.
    rust = next(x for x in summary if x["case"] == "delay" and x["variant"] == "nominal")
    assert min(e["torque_noise"]) > 0 and np.allclose(e["torque_noise"], rust["envelope"]["torque_noise"], rtol=1e-6, atol=0), (
        e["torque_noise"], rust["envelope"]["torque_noise"])
    # And the oscillation in 3-20 Hz.
    assert min(e["torque_oscillation"]) > 0 and np.allclose(e["torque_oscillation"], rust["envelope"]["torque_oscillation"],
                                                            rtol=1e-6, atol=0), (e["torque_oscillation"], rust["envelope"]["torque_oscillation"])
    # And the torques' swing at rest over the last 10 s.
    assert np.allclose(e["final_torque_swing"], rust["envelope"]["final_torque_swing"], rtol=1e-6, atol=1e-12), (
        e["final_torque_swing"], rust["envelope"]["final_torque_swing"])
