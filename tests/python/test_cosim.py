"""The main job: the Rust runner `cosim` and the fmpy example on the same scenarios."""
import csv
import json
import pathlib
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT

sys.path.insert(0, str(ROOT / "examples"))
import fmpy_cosim  # noqa: E402

COSIM = str(ROOT / "target" / "release" / "cosim")


def cosim(*args, check=True):
    r = subprocess.run([COSIM, *args], capture_output=True, text=True)
    if check:
        assert r.returncode == 0, r.stderr
    return r


def read_csv(path):
    with open(path) as f:
        rows = list(csv.reader(f))
    return rows[0], np.array(rows[1:], dtype=float)


def test_fmpy_master_gives_the_rust_runners_numbers(tmp_path):
    cosim("fig8", "--out", str(tmp_path / "rust"))
    fmpy_cosim.main(["fig8", "--out", str(tmp_path / "py"), "--no-plots"])
    for variant in ["nominal", "mismatch"]:
        h1, a = read_csv(tmp_path / "rust" / f"fig8-{variant}.csv")
        h2, b = read_csv(tmp_path / "py" / f"fig8-{variant}.csv")
        assert h1 == h2 and a.shape == b.shape and a.shape[0] == 129000  # the move and a 120 s hold
        worst = np.max(np.abs(a - b))
        print(f"fig8 {variant}: largest difference fmpy vs Rust runner {worst:.1e}")
        assert worst < 1e-9


def test_every_scenario_runs_from_the_runner(tmp_path):
    r = cosim("fig3", "fig6", "fig7", "fig8", "sweep", "--out", str(tmp_path))
    summary = json.loads((tmp_path / "summary.json").read_text())
    runs = {(s["scenario"], s["case"], s["variant"]) for s in summary}
    assert ("fig6", "observer", "mismatch") in runs and ("fig6", "no-rejection", "nominal") in runs
    assert ("fig7", "", "mismatch") in runs and ("fig8", "", "nominal") in runs
    sweep = [s for s in summary if s["scenario"].startswith("sweep")]
    assert len(sweep) == 20
    for s in sweep:
        # Every operating point stays stable and tracks: the load arrives.
        assert s["metrics"]["y_L_steady_error"] < 0.01, s
        assert s["metrics"]["phi_L_max_error_deg"] < 2.0, s
    for name in ["fig8-nominal.svg", "fig8-mismatch.csv", "fig6-observer-mismatch.svg", "fig3.svg", "fig3.csv"]:
        assert (tmp_path / name).stat().st_size > 1000, name
    svg = (tmp_path / "fig8-mismatch.svg").read_text()
    assert svg.startswith("<svg") and "load angle error" in svg
    assert "paper (real crane)" in r.stdout and "fig7 / fig8" in r.stdout


def test_every_scenario_runs_from_the_python_example(tmp_path):
    results = dict(fmpy_cosim.main(["fig3", "fig6", "fig7", "sweep", "--out", str(tmp_path), "--no-plots"]))
    assert "fig6-observer-mismatch" in results and "fig7-nominal" in results
    assert sum(1 for k in results if k.startswith("sweep")) == 20
    gains = np.loadtxt(tmp_path / "fig3-fmpy.csv", delimiter=",", skiprows=1)
    assert np.all(np.isfinite(gains)) and np.ptp(gains[:, 5]) > 0, "k_b[1] varies with m_L"


def test_runner_errors_are_clear(tmp_path):
    r = cosim("fig99", check=False)
    assert r.returncode == 2 and "unknown scenario 'fig99'" in r.stderr and "fig8" in r.stderr
    scen = tmp_path / "scen"
    (scen / "variants").mkdir(parents=True)
    (scen / "variants" / "mismatch.toml").write_text((ROOT / "scenarios" / "variants" / "mismatch.toml").read_text())
    text = (ROOT / "scenarios" / "fig8.toml").read_text()
    (scen / "typo.toml").write_text(text.replace("duration", "durration"))
    r = cosim("typo", "--scenarios", str(scen), check=False)
    assert r.returncode != 0 and "typo.toml" in r.stderr and "durration" in r.stderr
    (scen / "badparam.toml").write_text(text.replace("m_L = 930.0", "m_LL = 930.0"))
    r = cosim("badparam", "--scenarios", str(scen), "--out", str(tmp_path / "o"), check=False)
    assert r.returncode != 0 and "unknown plant variable 'm_LL'" in r.stderr and "did you mean m_L" in r.stderr
    r = cosim("fig8", "--dist", str(tmp_path / "nowhere"), "--out", str(tmp_path / "o"), check=False)
    assert r.returncode != 0 and "CranePlant.fmu not found" in r.stderr and "package.sh" in r.stderr
    broken = tmp_path / "broken"
    broken.mkdir()
    (broken / "CranePlant.fmu").write_text("not a zip")
    (broken / "CraneController.fmu").write_text("not a zip")
    r = cosim("fig8", "--dist", str(broken), "--out", str(tmp_path / "o"), check=False)
    assert r.returncode != 0 and "not a valid FMI 2.0 FMU" in r.stderr
