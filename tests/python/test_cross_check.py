"""The FMI cross-check tree (scripts/cross_check.py, written by package.sh into
dist/cross-check/): fmpy's vendor-repository validation finds no problem, fmpy's cross-check
importer passes every FMU and interface against its reference, and the inputs and
references are the runner's closed loop, not numbers that only agree with themselves."""
import csv
import subprocess
import sys

import numpy as np
import pytest
from fmpy.cross_check.validate_vendor_repo import validate_cross_check_result, validate_repo, validate_test_fmu
from fmpy.util import read_csv, validate_result

from conftest import ROOT, dist_fmu

sys.path.insert(0, str(ROOT / "scripts"))
import cross_check  # noqa: E402

VERSION = cross_check.tool_version()
MODELS = [("2.0", "cs", "CranePlant"), ("2.0", "me", "CranePlant"), ("2.0", "cs", "CraneController"),
          ("3.0", "cs", "CranePlant"), ("3.0", "me", "CranePlant"), ("3.0", "cs", "CraneController")]


@pytest.fixture(scope="module")
def tree(tmp_path_factory):
    for name in ["CranePlant", "CraneController", "fmi3/CranePlant", "fmi3/CraneController"]:
        dist_fmu(name)
    repo = tmp_path_factory.mktemp("xc") / "cross-check"
    cross_check.build(ROOT / "dist", repo, ROOT / "target" / "release" / "cosim")
    return repo


def folder(repo, fmi_version, fmi_type, model):
    return repo / "fmus" / fmi_version / fmi_type / "linux64" / "crane-fmu" / VERSION / model


def test_every_fmu_and_interface_has_its_folder_with_the_files_the_rules_ask_for(tree):
    found = sorted(tuple(p.parts[-6:-4]) + (p.parts[-1],) for p in tree.glob("fmus/*/*/*/*/*/*"))
    assert found == sorted(MODELS)
    for key in MODELS:
        d = folder(tree, *key)
        model = key[2]
        files = {p.name for p in d.iterdir()}
        assert files == {f"{model}.fmu", f"{model}_in.csv", f"{model}_ref.csv", f"{model}_ref.opt", "ReadMe.txt"}
        archive = ROOT / "dist" / ("fmi3" if key[0] == "3.0" else "") / f"{model}.fmu"
        assert (d / f"{model}.fmu").read_bytes() == archive.read_bytes(), "the shipped FMU, unchanged"
        assert all(p.stat().st_size < 1e6 for p in d.glob("*.csv")), "the rules' 1 MB per CSV"
    assert (tree / "README.md").exists() and (tree / "LICENSE-MIT").exists() and (tree / "LICENSE-APACHE").exists()


def test_fmpy_validates_the_vendor_tree_without_problems(tree):
    fmu_count, _, problems = validate_repo(str(tree))
    assert problems == [] and fmu_count == len(MODELS)
    # fmpy's repository walk knows FMI 1.0 and 2.0 only: its check of one FMU folder on the
    # FMI 3.0 ones (the FMI 3.0 schema, the interface, the opt file, the CSVs' names).
    for key in MODELS:
        assert validate_test_fmu(str(folder(tree, *key))) == [], key


def test_the_inputs_and_references_are_the_runners_fig8_closed_loop(tree):
    t, tau_mt, tau_mc = cross_check.fig8_torques(ROOT / "target" / "release" / "cosim")
    out = tree.parent / "fig8"
    subprocess.run([str(ROOT / "target" / "release" / "cosim"), "fig8", "--out", str(out)], check=True,
                   capture_output=True)
    with open(out / "fig8-nominal.csv") as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    run = np.array(rows[1:len(t) + 1], dtype=float)
    for fmi_version in ["2.0", "3.0"]:
        plant = read_csv(folder(tree, fmi_version, "cs", "CranePlant") / "CranePlant_ref.csv")
        assert len(plant) == len(t) and np.ptp(plant["y_L"]) > 0.02, "the start of the move"
        for name in ["y_L", "y_T", "b_C", "phi_L"]:
            assert np.max(np.abs(plant[name] - run[:, names.index(name)])) < 1e-8, (fmi_version, name)
        # The controller's torque after the step from t_k is the one the runner applied from t_k.
        controller = read_csv(folder(tree, fmi_version, "cs", "CraneController") / "CraneController_ref.csv")
        assert np.ptp(tau_mt) > 1.0
        assert np.max(np.abs(controller["tau_MT"][1:] - tau_mt[:-1])) < 1e-4
        assert np.max(np.abs(controller["tau_MC"][1:] - tau_mc[:-1])) < 1e-4
    for fmi_version in ["2.0", "3.0"]:
        me = read_csv(folder(tree, fmi_version, "me", "CranePlant") / "CranePlant_ref.csv")
        assert np.array_equal(me, read_csv(folder(tree, fmi_version, "cs", "CranePlant") / "CranePlant_ref.csv"))


def test_fmpys_cross_check_importer_passes_every_model(tree):
    results = cross_check.import_results(tree)
    expected = sorted(tree / "results" / v / i / "linux64" / "FMPy" / cross_check.fmpy.__version__ / "crane-fmu"
                      / VERSION / m for v, i, m in MODELS)
    assert sorted(results) == expected
    for r, passed in results.items():
        assert passed and not (r / "failed").exists(), r
        assert validate_cross_check_result(str(r)) == [], r
    _, result_count, problems = validate_repo(str(tree))
    assert problems == [] and result_count == len(MODELS)


@pytest.mark.parametrize("fmi_version", ["2.0", "3.0"])
def test_the_model_exchange_plant_in_cvode_meets_the_co_simulation_reference_closely(tree, fmi_version):
    """What the importer's band hides: CVode at the opt file's tolerance against the
    Co-Simulation reference, and the band refusing a load angle off by a fifth of its range."""
    d = folder(tree, fmi_version, "me", "CranePlant")
    reference = read_csv(d / "CranePlant_ref.csv")
    result = cross_check.simulate(d / "CranePlant.fmu", "me", d / "CranePlant_in.csv",
                                  output=list(reference.dtype.names[1:]), rel_tol=cross_check.REL_TOL["me"])
    t = reference["time"]
    dy = np.max(np.abs(np.interp(t, result["time"], result["y_L"]) - reference["y_L"]))
    dphi = np.max(np.abs(np.interp(t, result["time"], result["phi_L_exact"]) - reference["phi_L_exact"]))
    print(f"ME (CVode, rtol {cross_check.REL_TOL['me']:g}) vs the CS reference over {t[-1]:g} s: "
          f"max |dy_L| = {dy:.1e} m, max |dphi_L| = {dphi:.1e} rad")
    assert dy < 1e-7 and dphi < 1e-7
    assert validate_result(result, reference) == 0
    off = reference.copy()
    off["phi_L_exact"] += 0.2 * np.ptp(reference["phi_L_exact"])
    assert validate_result(result, off) >= 0.1
