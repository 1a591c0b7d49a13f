"""The Monte Carlo study from fmpy (examples/fmpy_montecarlo.py) against `cosim montecarlo`:
the same draws for the same seed and run index, the same distributions."""
import csv
import json
import math
import shutil
import subprocess
import sys

import pytest
from fmpy import read_model_description

from conftest import ROOT, dist_fmu

sys.path.insert(0, str(ROOT / "examples"))
import fmpy_cosim  # noqa: E402
import fmpy_montecarlo  # noqa: E402

COSIM = str(ROOT / "target" / "release" / "cosim")

SHORT = """name = "short"
description = "1 m move under drawn mismatch"
duration = 3.0
[plant]
m_L = 930.0
l_R0 = 4.85
[[targets]]
t = 0.5
y_L = 1.0
[montecarlo]
[[montecarlo.sample]]
names = ["F_coulomb_C", "F_static_C"]
scale = "factor"
dist = "uniform"
min = 0.5
max = 2.0
[[montecarlo.sample]]
names = ["s_L"]
scale = "factor"
dist = "normal"
mean = 1.0
sd = 0.03
min = 0.91
max = 1.09
[[montecarlo.sample]]
names = ["l_R0_meas_error"]
dist = "uniform"
min = -0.02
max = 0.02
[[montecarlo.sample]]
names = ["encoder_resolution_position"]
dist = "choice"
values = [0.0, 1e-5, 1e-4]
[[montecarlo.sample]]
names = ["torque_delay_steps"]
dist = "integer"
min = 0
max = 3
"""


@pytest.fixture
def scenarios(tmp_path):
    d = tmp_path / "scenarios"
    (d / "variants").mkdir(parents=True)
    shutil.copy(ROOT / "scenarios" / "variants" / "mismatch.toml", d / "variants" / "mismatch.toml")
    (d / "short.toml").write_text(SHORT)
    return d


def rust_study(scenarios, out, runs, seed):
    r = subprocess.run([COSIM, "montecarlo", "short", "--runs", str(runs), "--seed", str(seed), "--scenarios",
                        str(scenarios), "--dist", str(ROOT / "dist"), "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    with open(out / "montecarlo-short-runs.csv") as f:
        rows = list(csv.reader(f))
    return json.loads((out / "montecarlo-short.json").read_text()), rows


def test_the_python_draws_are_the_runners(scenarios, tmp_path):
    summary, rows = rust_study(scenarios, tmp_path / "rust", 12, 3)
    s = fmpy_cosim.load_scenario("short", scenarios)
    base = fmpy_montecarlo.nominal_base(s, read_model_description(dist_fmu("CranePlant")))
    labels = rows[0][1:6]
    assert labels == ["F_coulomb_C+F_static_C", "s_L", "l_R0_meas_error", "encoder_resolution_position",
                      "torque_delay_steps"]
    delays = set()
    for row in rows[1:]:
        p = fmpy_montecarlo.run_params(s, base, 3, int(row[0]))
        assert [d[0] for d in p["draws"]] == labels
        for (_, x), y in zip(p["draws"], row[1:6]):
            assert math.isclose(x, float(y), rel_tol=1e-8, abs_tol=1e-15), (row[0], x, y)
        delays.add(p["torque_delay_steps"])
    assert len(delays) > 1, "the delay is drawn"
    # Full precision where the runner writes it: each metric's worst run.
    worst = [d["worst"] for d in summary["distributions"] if d["worst"] is not None]
    assert len(worst) == 4, "the max errors and torque peaks have a worst run (the steady ones need a long hold)"
    for w in worst:
        assert w["rerun"].endswith(f"--seed 3 --run {w['params']['index']}")
        p = fmpy_montecarlo.run_params(s, base, 3, w["params"]["index"])
        assert p["draws"] == w["params"]["draws"]
        assert p["plant"] == w["params"]["plant"]
        assert p["torque_delay_steps"] == w["params"]["torque_delay_steps"]


def test_the_fmpy_study_gives_the_runners_distributions(scenarios, tmp_path):
    rust, _ = rust_study(scenarios, tmp_path / "rust", 4, 9)
    py = fmpy_montecarlo.main(["short", "--runs", "4", "--seed", "9", "--processes", "2", "--scenario-dir",
                               str(scenarios), "--out", str(tmp_path / "py")])
    assert (tmp_path / "py" / "montecarlo-short-fmpy.json").exists()
    assert py["runs"] == rust["runs"] == 4 and not py["failed"] and not rust["failed"]
    for a, b in zip(rust["distributions"], py["distributions"]):
        assert a["metric"] == b["metric"] and a["count"] == b["count"]
        for key in ["p50", "p90", "max"]:
            if a[key] is None:
                assert b[key] is None
            else:
                assert math.isclose(a[key], b[key], rel_tol=1e-9, abs_tol=1e-15), (a["metric"], key, a[key], b[key])
        if a["worst"] is not None:
            assert a["worst"]["params"]["index"] == b["worst"]["params"]["index"]
    y = rust["distributions"][0]
    assert y["metric"] == "y_L_max_error" and y["p50"] < y["max"], "the drawn plants differ"
