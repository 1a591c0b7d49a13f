#!/usr/bin/env python3
"""Writes the FMUs of dist/ in the layout of the FMI cross-check repository
(modelica/fmi-cross-check) under dist/cross-check/:

    fmus/<FMI version>/<cs|me>/linux64/crane-fmu/<version>/<model>/
        <model>.fmu  <model>_in.csv  <model>_ref.csv  <model>_ref.opt  ReadMe.txt

one folder per FMU and interface: Co-Simulation of both models and Model Exchange of the
plant, each in FMI 2.0 (dist/) and FMI 3.0 (dist/fmi3/).

The inputs and references come from the FMUs themselves, over the first 2.5 s of fig8 (the
start of the 2 m move): the runner's closed loop gives the torques the controller commanded;
the Co-Simulation plant driven by them at 1 ms gives the plant's reference and the
measurements the controller saw, which drive the controller for its reference. The
references are computed from the values as written to the _in.csv files (read back), so an
importer that applies the file as the cross-check rules say gets the same inputs. The Model
Exchange reference is the Co-Simulation plant's: CVode at a relative tolerance of 1e-12 follows
it within 1e-7 m and 1e-7 rad over these 2.5 s.

    python scripts/cross_check.py [--dist DIR] [--out DIR] [--import]

--import also runs fmpy's cross-check importer on the tree and writes its results/ beside
fmus/ (`import_results`); tests/python/test_cross_check.py does this on a fresh tree.
"""
import argparse
import csv
import os
import pathlib
import shutil
import subprocess
import sys
import tempfile

import numpy as np
import fmpy
from fmpy.util import read_csv, read_ref_opt_file, validate_result

ROOT = pathlib.Path(__file__).resolve().parents[1]
TOOL = "crane-fmu"
PLATFORM = "linux64"
# The open-loop replay is well conditioned only for a short while: without the controller a
# disturbance of the swing grows about e-fold every 0.2 s. The load angle hardly moves in
# fig8 (about 1 microradian by 2.5 s), and the cross-check's band is a tenth of a signal's
# range: the Model Exchange plant meets it from a relative tolerance of 1e-12 (at 1e-10
# CVode's error in phi_L is 14 times the signal's range, at 1e-11 1.2 times); the
# Co-Simulation plant's 1 ms RK4 steps part from the exact solution by 1e-7 rad at 2.5 s
# and by 4e-7 rad at 3 s.
STOP = 2.5
STEP = 1e-3
REL_TOL = {"cs": 1e-6, "me": 1e-12}
PLANT_REF = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "v_C", "y_L", "phi_L_exact"]
MEASUREMENTS = {"y_T": "y_T", "phi_R": "phi_R", "b_C": "b_C", "phi_L": "phi_L", "v_T": "v_T",
                "omega_R": "omega_R", "v_C": "v_C", "omega_L": "omega_L", "m_L": "m_L_meas",
                "l_R0": "l_R0_meas"}
CONTROLLER_REF = ["tau_MT", "tau_MC", "y_L_ref", "phi_L_ref", "y_T_ref", "b_C_ref", "F_FT_hat", "F_FC_hat"]
FIG8_TARGET = (1.0, 2.0)  # fig8: y_L target 2 m from t = 1 s


def tool_version():
    for line in (ROOT / "Cargo.toml").read_text().splitlines():
        if line.startswith("version"):
            return line.split('"')[1]
    raise RuntimeError("no version in Cargo.toml")


def fig8_torques(cosim):
    """Time and torques (tau_MT, tau_MC) of the runner's fig8 (nominal) up to STOP."""
    with tempfile.TemporaryDirectory() as out:
        subprocess.run([str(cosim), "fig8", "--out", out], check=True, capture_output=True)
        with open(pathlib.Path(out) / "fig8-nominal.csv") as f:
            rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    data = np.array(rows[1:], dtype=float)
    keep = data[:, 0] <= STOP + 1e-9
    return data[keep, 0], data[keep, names.index("tau_MT")], data[keep, names.index("tau_MC")]


def write_csv(path, names, columns, hold=False):
    """A cross-check CSV: quoted names, time first. hold: the values of row k are held up to
    row k+1 (the signal of a communication step), written as a step, two rows at one time
    where a value changes, because readers interpolate linearly between rows."""
    t = columns[0]
    rows = [[c[0] for c in columns]]
    for k in range(1, len(t)):
        if hold and any(c[k] != c[k - 1] for c in columns[1:]):
            rows.append([t[k]] + [c[k - 1] for c in columns[1:]])
        rows.append([c[k] for c in columns])
    with open(path, "w") as f:
        f.write(",".join(f'"{n}"' for n in names) + "\n")
        for row in rows:
            f.write(",".join(f"{v:.12g}" for v in row) + "\n")


def write_opt(path, rel_tol):
    with open(path, "w") as f:
        f.write(f"StartTime, 0.0\nStopTime, {STOP}\nStepSize, {STEP}\nRelTol, {rel_tol}\n")


def simulate(fmu, fmi_type, input_csv=None, output=None, rel_tol=1e-6, stop=STOP, step=STEP):
    """fmpy with the FMU's default start values, as an importer runs it: Co-Simulation at
    `step`, Model Exchange with CVode, output every `step`."""
    kind = {"cs": "CoSimulation", "me": "ModelExchange"}[fmi_type]
    extra = {"solver": "CVode"} if fmi_type == "me" else {}
    return fmpy.simulate_fmu(str(fmu), fmi_type=kind, validate=False, stop_time=stop, step_size=step,
                             output_interval=step, relative_tolerance=rel_tol,
                             input=read_csv(input_csv) if input_csv else None, output=output, **extra)


def model_dir(out, fmi_version, fmi_type, model):
    d = out / "fmus" / fmi_version / fmi_type / PLATFORM / TOOL / tool_version() / model
    d.mkdir(parents=True, exist_ok=True)
    return d


def readme(model, fmi_version, fmi_type):
    interface = {"cs": "Co-Simulation", "me": "Model Exchange"}[fmi_type]
    what = {
        "CranePlant": "the bridge crane (trolley, rope, carriage, tiltable load): its inputs are "
                      "the two motor torques the controller commanded",
        "CraneController": "the gain-scheduled trajectory controller of the load position and "
                           "inclination: its inputs are the plant's measurements and the targets",
    }[model]
    return (f"{model}, FMI {fmi_version} {interface}, exported by {TOOL} {tool_version()} (Rust).\n\n"
            f"The model is {what}. Inputs and reference: the first {STOP:g} s of the fig8 scenario "
            f"(a 2 m trolley move from t = 1 s, central feedforward, m_L = 930 kg, l_R0 = 4.85 m, "
            f"the FMU's defaults), computed by the FMUs themselves at {STEP * 1e3:g} ms steps"
            + (" (the Model Exchange reference is the Co-Simulation plant's)" if fmi_type == "me" else "")
            + ".\nInputs are held over each step: _in.csv writes each change as a step.\n"
            "The FMU needs no licence and no other file; its documentation/index.html lists every "
            "variable. Licence: MIT OR Apache-2.0 (LICENSE-MIT, LICENSE-APACHE at the top of this tree).\n")


def build(dist, out, cosim):
    """Writes the tree; returns {(fmi_version, fmi_type, model): model folder}."""
    if out.exists():
        shutil.rmtree(out)
    out.mkdir(parents=True)
    t, tau_mt, tau_mc = fig8_torques(cosim)
    archives = {"2.0": dist, "3.0": dist / "fmi3"}
    written = {}

    # The plant: the runner's torques, held over each step.
    for fmi_version, fmi_type in [("2.0", "cs"), ("2.0", "me"), ("3.0", "cs"), ("3.0", "me")]:
        d = model_dir(out, fmi_version, fmi_type, "CranePlant")
        shutil.copyfile(archives[fmi_version] / "CranePlant.fmu", d / "CranePlant.fmu")
        write_csv(d / "CranePlant_in.csv", ["time", "tau_MT", "tau_MC"], [t, tau_mt, tau_mc], hold=True)
        write_opt(d / "CranePlant_ref.opt", REL_TOL[fmi_type])
        (d / "ReadMe.txt").write_text(readme("CranePlant", fmi_version, fmi_type))
        written[(fmi_version, fmi_type, "CranePlant")] = d
    plant_runs = {}
    for fmi_version in ["2.0", "3.0"]:
        d = written[(fmi_version, "cs", "CranePlant")]
        run = simulate(d / "CranePlant.fmu", "cs", d / "CranePlant_in.csv",
                       output=PLANT_REF + [v for v in MEASUREMENTS.values() if v not in PLANT_REF])
        write_csv(d / "CranePlant_ref.csv", ["time"] + PLANT_REF, [run["time"]] + [run[n] for n in PLANT_REF])
        plant_runs[fmi_version] = run
    for fmi_version in ["2.0", "3.0"]:
        me = written[(fmi_version, "me", "CranePlant")]
        shutil.copyfile(written[(fmi_version, "cs", "CranePlant")] / "CranePlant_ref.csv", me / "CranePlant_ref.csv")

    # The controller: the measurements of the plant at each step and fig8's targets.
    for fmi_version in ["2.0", "3.0"]:
        d = model_dir(out, fmi_version, "cs", "CraneController")
        shutil.copyfile(archives[fmi_version] / "CraneController.fmu", d / "CraneController.fmu")
        run = plant_runs[fmi_version]
        time = run["time"]
        target = np.where(time >= FIG8_TARGET[0] - 1e-9, FIG8_TARGET[1], 0.0)
        names = ["time"] + list(MEASUREMENTS) + ["y_L_target", "phi_L_target"]
        columns = [time] + [run[v] for v in MEASUREMENTS.values()] + [target, np.zeros_like(time)]
        write_csv(d / "CraneController_in.csv", names, columns, hold=True)
        write_opt(d / "CraneController_ref.opt", REL_TOL["cs"])
        ref = simulate(d / "CraneController.fmu", "cs", d / "CraneController_in.csv", output=CONTROLLER_REF)
        write_csv(d / "CraneController_ref.csv", ["time"] + CONTROLLER_REF,
                  [ref["time"]] + [ref[n] for n in CONTROLLER_REF])
        (d / "ReadMe.txt").write_text(readme("CraneController", fmi_version, "cs"))
        written[(fmi_version, "cs", "CraneController")] = d

    for name in ["LICENSE-MIT", "LICENSE-APACHE"]:
        shutil.copyfile(ROOT / name, out / name)
    (out / "README.md").write_text(
        f"# FMI cross-check submission of {TOOL} {tool_version()}\n\n"
        "The FMUs of this project in the layout of the FMI cross-check repository "
        "(modelica/fmi-cross-check): `fmus/<FMI version>/<cs|me>/<platform>/<tool>/<version>/<model>/` "
        "with the FMU, its inputs (`_in.csv`), reference results (`_ref.csv`) and options "
        "(`_ref.opt`) and a ReadMe.txt. Written by `scripts/cross_check.py` (run by `package.sh`).\n\n"
        "Check it with fmpy: `python -m fmpy.cross_check.validate_vendor_repo .` (FMI 1.0 and 2.0), "
        "and `python scripts/cross_check.py --import` runs fmpy's importer on it (results/).\n")
    return written


def importer_simulate(options):
    """fmpy's cross-check importer calls this for each FMU: the interface of the folder
    (fmpy's own default would run a Co-Simulation interface where both exist), the opt
    file's tolerance."""
    opts = read_ref_opt_file(os.path.join(os.path.dirname(options["fmu_filename"]),
                                          options["model_name"] + "_ref.opt"))
    return simulate(options["fmu_filename"], options["fmi_type"], options.get("input_filename"),
                    output=list(options["output_variable_names"]), rel_tol=opts["RelTol"],
                    stop=options["stop_time"], step=options["step_size"] or STEP)


def importer_readme():
    return f"Simulated with FMPy {fmpy.__version__} through fmpy.cross_check (scripts/cross_check.py --import).\n"


def import_results(repo):
    """fmpy's cross-check importer on repo/fmus, results in repo/results. fmpy's importer
    takes FMI 1.0 and 2.0 folders only; the FMI 3.0 folders get the same steps here: the
    simulation, fmpy's comparison with _ref.csv and its rule (passed below 10 % outliers),
    the same result folder and files (without the plot). Returns {result folder: passed}."""
    from fmpy.cross_check import cross_check as importer
    # The importer draws result.png with plotly, which the project's environment does not
    # carry; the plot is an illustration beside the files the rules ask for.
    importer.plot_result = lambda *args, **kwargs: None
    results = repo / "results"
    version = fmpy.__version__
    importer.cross_check(fmus_dir=str(repo / "fmus"), report=str(repo / "report.html"), result_dir=str(results),
                simulate=importer_simulate, tool_name="FMPy", tool_version=version,
                skip=lambda options: False, readme=importer_readme)
    for d in sorted((repo / "fmus" / "3.0").glob(f"*/*/*/*/*")):
        fmi_type, platform, tool, tool_ver, model = d.parts[-5:]
        opts = read_ref_opt_file(d / f"{model}_ref.opt")
        reference = read_csv(d / f"{model}_ref.csv")
        in_csv = d / f"{model}_in.csv"
        result = simulate(d / f"{model}.fmu", fmi_type, in_csv if in_csv.exists() else None,
                          output=list(reference.dtype.names[1:]), rel_tol=opts["RelTol"],
                          stop=opts["StopTime"], step=opts["StepSize"])
        rel_out = validate_result(result=result, reference=reference)
        r = results / "3.0" / fmi_type / platform / "FMPy" / version / tool / tool_ver / model
        r.mkdir(parents=True, exist_ok=True)
        (r / ("passed" if rel_out < 0.1 else "failed")).touch()
        (r / "ReadMe.txt").write_text(importer_readme())
        header = ",".join(f'"{n}"' for n in result.dtype.names)
        np.savetxt(r / f"{model}_out.csv", result, delimiter=",", header=header, comments="", fmt="%g")
    return {r: (r / "passed").exists() for r in sorted(results.glob("*/*/*/*/*/*/*/*"))}


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--dist", type=pathlib.Path, default=ROOT / "dist")
    parser.add_argument("--out", type=pathlib.Path, default=None, help="default: DIST/cross-check")
    parser.add_argument("--cosim", type=pathlib.Path, default=ROOT / "target" / "release" / "cosim")
    parser.add_argument("--import", dest="run_import", action="store_true")
    args = parser.parse_args(argv)
    out = args.out or args.dist / "cross-check"
    written = build(args.dist, out, args.cosim)
    print(f"cross_check.py: wrote {len(written)} models into {out}")
    if args.run_import:
        passed = import_results(out)
        for r, ok in passed.items():
            print(("passed " if ok else "FAILED ") + str(r.relative_to(out)))
        return 0 if passed and all(passed.values()) else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
