"""The main job: the Rust runner `cosim` and the fmpy example on the same scenarios."""
import csv
import hashlib
import json
import pathlib
import re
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


def sweep_bands():
    """Twice the sweep's worst figures as the README's results table quotes them (y_L max and
    steady in m, phi_L max and steady in degrees): read from the README, so that the test and
    the published figures cannot drift apart."""
    text = (ROOT / "README.md").read_text()
    row = re.search(r"^\| `sweep:fig8 mismatch`[^|]*\|(.*)\|\s*$", text, re.M)
    assert row, "the README's results table has no sweep row"
    y_max, y_steady, phi_max, phi_steady = (float(x) for x in row.group(1).split("|"))
    return {
        "y_L_max_error": 2 * y_max * 1e-3,
        "y_L_steady_error": 2 * y_steady * 1e-3,
        "phi_L_max_error_deg": 2 * phi_max,
        "phi_L_steady_error_deg": 2 * phi_steady,
    }


def sweep_points(summary):
    sweep = [s for s in summary if s["scenario"].startswith("sweep")]
    assert len(sweep) == 20  # 5 loads x 4 rope lengths (scenarios/sweep.toml), mismatch only
    return sweep


def test_every_scenario_runs_from_the_runner(tmp_path):
    r = cosim("fig3", "fig6", "fig7", "fig8", "sweep", "--out", str(tmp_path))
    summary = json.loads((tmp_path / "summary.json").read_text())
    runs = {(s["scenario"], s["case"], s["variant"]) for s in summary}
    assert ("fig6", "observer", "mismatch") in runs and ("fig6", "no-rejection", "nominal") in runs
    assert ("fig7", "", "mismatch") in runs and ("fig8", "", "nominal") in runs
    bands = sweep_bands()
    for s in sweep_points(summary):
        # Every operating point within twice the README's worst figure (measured 0.68 mm,
        # 0.046 mm, 0.0389 deg, 0.0021 deg); the paper's scheme fails these bands (next test).
        for metric, band in bands.items():
            assert s["metrics"][metric] < band, (metric, band, s)
    for name in ["fig8-nominal.svg", "fig8-mismatch.csv", "fig6-observer-mismatch.svg", "fig3.svg", "fig3.csv"]:
        assert (tmp_path / name).stat().st_size > 1000, name
    svg = (tmp_path / "fig8-mismatch.svg").read_text()
    assert svg.startswith("<svg") and "load angle error" in svg
    assert "paper (real crane)" in r.stdout and "fig7 / fig8" in r.stdout


PAPER_SCHEME = """design = 0
integral_action = false
encoder_filter_time = 0.0
certificate_friction = 0.0
friction_aware_observer = false
exact_static_feedforward = false
load_moment_observer = false
"""


def test_the_papers_scheme_fails_the_sweeps_bands(tmp_path):
    # The README: the default beats the paper's scheme over the sweep (5.65 mm, 0.372 deg,
    # 0.354 deg steady against 0.68 mm, 0.0389 deg, 0.0021 deg). The same sweep on a copy of
    # fig8 with the paper's settings (as scenarios/paper-fig8.toml has them) must fail the
    # default's bands at every point (not y_L max: 1.39 mm at the lightest, shortest points,
    # too near its 1.36 mm band to separate the two).
    scen = tmp_path / "scen"
    (scen / "variants").mkdir(parents=True)
    (scen / "variants" / "mismatch.toml").write_text((ROOT / "scenarios" / "variants" / "mismatch.toml").read_text())
    (scen / "sweep.toml").write_text((ROOT / "scenarios" / "sweep.toml").read_text())
    fig8 = (ROOT / "scenarios" / "fig8.toml").read_text()
    assert "[controller]\n" in fig8
    (scen / "fig8.toml").write_text(fig8.replace("[controller]\n", "[controller]\n" + PAPER_SCHEME))
    cosim("sweep", "--scenarios", str(scen), "--out", str(tmp_path / "out"))
    summary = json.loads((tmp_path / "out" / "summary.json").read_text())
    bands = sweep_bands()
    for s in sweep_points(summary):
        for metric in ["y_L_steady_error", "phi_L_max_error_deg", "phi_L_steady_error_deg"]:
            assert s["metrics"][metric] > bands[metric], (metric, bands[metric], s)


# md5 of the paper-shaped runs' CSVs (`cosim paper-fig6 paper-fig7 paper-fig8`), which
# docs/validation.md says reproduce the paper's scheme bit for bit.
# The CSV holds the trace only (no timings), so equal behaviour gives equal bytes. These sums
# change only with a deliberate change of the paper's scheme's behaviour or of the CSV format;
# then regenerate them with
#   target/release/cosim paper-fig6 paper-fig7 paper-fig8 --out /tmp/paper && md5sum /tmp/paper/*.csv
# and say in CHANGELOG.md why they changed.
PAPER_CSV_MD5 = {
    "paper-fig6-no-observer-mismatch.csv": "fac391ffc8857beb78e72965da686d5b",
    "paper-fig6-no-observer-nominal.csv": "945764fa5ae892d7ffd93088bf641330",
    "paper-fig6-observer-mismatch.csv": "02860615104a661ea9a9b67f33e8226d",
    "paper-fig6-observer-nominal.csv": "3087409978d3d1e4a9437eec69b9feba",
    "paper-fig7-mismatch.csv": "ae800403123a500142e45c2ce63e0e3e",
    "paper-fig7-nominal.csv": "37d216bb15582b251c75920342ac3847",
    "paper-fig8-mismatch.csv": "6d7645c92d3a5485bd179a841fbf822e",
    "paper-fig8-nominal.csv": "1c87386a00a8f445730854e323e1c570",
}


def test_the_paper_shaped_csvs_are_bit_identical_to_the_baseline(tmp_path):
    cosim("paper-fig6", "paper-fig7", "paper-fig8", "--out", str(tmp_path))
    got = {p.name: hashlib.md5(p.read_bytes()).hexdigest() for p in tmp_path.glob("*.csv")}
    assert got == PAPER_CSV_MD5
    # The sum docs/validation.md quotes is this one.
    quoted = re.search(r"`paper-fig8-mismatch\.csv` md5\s+([0-9a-f]{8})", (ROOT / "docs" / "validation.md").read_text())
    assert quoted and PAPER_CSV_MD5["paper-fig8-mismatch.csv"].startswith(quoted.group(1))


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
