#!/usr/bin/env python3
"""The hoisting crane's closed loop with fmpy's FMU2Slave as the master, from the scenario
files of scenarios/hoist/ (the same ones `cosim --scenarios scenarios/hoist` runs), and its
goals: the tracking errors, the load height's error, the torque peaks.

    python examples/fmpy_hoist.py [SCENARIO ...] [--variant nominal|mismatch] [--out DIR]

Wiring as the runner's when the hoist is on: every step the plant's measurements (the drum
encoder's rope length l_R0_meas and speed dl_R, the load cell's m_L_meas among them) go to
the controller, the controller steps, its torques tau_MT, tau_MC and tau_MH go to the plant,
the plant steps. Rope targets ([[targets]] l_R) go to the controller's l_R_target, load
changes ([[loads]]) to the plant's tunable m_L; the rope target starts at the plant's rope.
Same steps, same numbers as the runner.
"""
import argparse
import csv
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parent))
import fmpy_cosim as cosim  # noqa: E402  (the shared Unit, scenario and mismatch helpers)

ROOT = cosim.ROOT
HOIST_DIR = ROOT / "scenarios" / "hoist"
COLUMNS = ["t", "y_L", "y_L_ref", "phi_L", "phi_L_ref", "phi_R", "l_R", "l_R_ref", "z_L", "tau_MT", "tau_MC", "tau_MH",
           "m_L", "m_L_meas"]


def run(scenario, case, variant, dist, mismatch):
    """One hoisting run: the COLUMNS as an array, one row per communication point."""
    plant = cosim.Unit(str(dist / "CranePlant.fmu"), "plant")
    ctrl = cosim.Unit(str(dist / "CraneController.fmu"), "controller")
    try:
        values = cosim.plant_values(plant, scenario, case, variant, None, mismatch)
        for name, value in values.items():
            plant.set(name, value)
        plant.start()
        controller_values = dict(scenario.get("controller", {}))
        controller_values.update(case.get("controller", {}))
        controller_values.setdefault("l_R_target", plant.fmu.getReal([plant.vr("l_R0")])[0])
        for name, value in controller_values.items():
            ctrl.set(name, value)
        # The measurements: the plant's outputs the controller has as inputs, and the
        # operating point from the drum encoder and the load cell.
        names = [v.name for v in plant.md.modelVariables
                 if v.causality == "output" and ctrl.vars.get(v.name) is not None and ctrl.vars[v.name].causality == "input"]
        meas = [plant.vr(n) for n in names + ["m_L_meas", "l_R0_meas"]]
        ctrl_meas = [ctrl.vr(n) for n in names + ["m_L", "l_R0"]]
        ctrl.fmu.setReal(ctrl_meas, plant.fmu.getReal(meas))
        ctrl.start()
        h = scenario["step"]
        n = int(round(scenario["duration"] / h))
        targets = sorted(scenario.get("targets", []), key=lambda x: x["t"])
        loads = sorted(scenario.get("loads", []), key=lambda x: x["t"])
        nxt = nxt_load = 0
        out = [ctrl.vr(v) for v in ["tau_MT", "tau_MC", "tau_MH", "y_L_ref", "phi_L_ref", "l_R_ref"]]
        torques = [plant.vr(v) for v in ["tau_MT", "tau_MC", "tau_MH"]]
        observed = [plant.vr(v) for v in ["y_L", "phi_L_exact", "phi_R", "l_R", "z_L", "m_L", "m_L_meas"]]
        target_vr = {"y_L": ctrl.vr("y_L_target"), "phi_L_deg": ctrl.vr("phi_L_target"), "l_R": ctrl.vr("l_R_target")}
        rows = np.empty((n, len(COLUMNS)))
        for k in range(n):
            t = k * h
            while nxt < len(targets) and targets[nxt]["t"] <= t + 1e-9:
                for key, vr in target_vr.items():
                    if key in targets[nxt]:
                        x = targets[nxt][key]
                        ctrl.fmu.setReal([vr], [np.radians(x) if key == "phi_L_deg" else x])
                nxt += 1
            while nxt_load < len(loads) and loads[nxt_load]["t"] <= t + 1e-9:
                plant.fmu.setReal([plant.vr("m_L")], [loads[nxt_load]["m_L"]])
                nxt_load += 1
            ctrl.fmu.setReal(ctrl_meas, plant.fmu.getReal(meas))
            ctrl.fmu.doStep(t, h)
            c = ctrl.fmu.getReal(out)
            plant.fmu.setReal(torques, c[:3])
            p = plant.fmu.getReal(observed)
            rows[k] = [t, p[0], c[3], p[1], c[4], p[2], p[3], c[5], p[4], c[0], c[1], c[2], p[5], p[6]]
            plant.fmu.doStep(t, h)
        return rows
    finally:
        plant.free()
        ctrl.free()


def goals(rows, step):
    """The goal figures of a run: max and steady (last 10 s of each hold of at least 60 s of the
    y_L and phi_L references; None without one) errors of y_L (mm), phi_L (deg) and the load
    height (mm: |l_R - l_R,ref| cos phi_R, as the runner's metrics_hoist), the torque peaks."""
    col = {c: rows[:, i] for i, c in enumerate(COLUMNS)}
    refs = np.stack([col["y_L_ref"], col["phi_L_ref"]], axis=1)
    change = np.concatenate([[True], np.any(refs[1:] != refs[:-1], axis=1)])
    starts = list(np.flatnonzero(change)) + [len(rows)]
    hold, window = int(round(cosim.STEADY_HOLD / step)), int(round(cosim.STEADY_WINDOW / step))
    ends = [b for a, b in zip(starts[:-1], starts[1:]) if b - a >= hold]
    amax = lambda x: float(np.max(np.abs(x)))
    steady = lambda x: max(amax(x[b - window:b]) for b in ends) if ends else None
    scale = lambda x, f: None if x is None else x * f
    e_y, e_phi = col["y_L"] - col["y_L_ref"], col["phi_L"] - col["phi_L_ref"]
    e_z = (col["l_R"] - col["l_R_ref"]) * np.cos(col["phi_R"])
    return dict(y_L_max_mm=amax(e_y) * 1e3, y_L_steady_mm=scale(steady(e_y), 1e3),
                phi_L_max_deg=np.degrees(amax(e_phi)), phi_L_steady_deg=scale(steady(e_phi), 180 / np.pi),
                height_max_mm=amax(e_z) * 1e3, height_steady_mm=scale(steady(e_z), 1e3),
                tau_peaks=[amax(col[c]) for c in ["tau_MT", "tau_MC", "tau_MH"]])


def describe(label, g):
    """One line of a run's goal figures (max / steady)."""
    fmt = lambda x, d: "-" if x is None else f"{x:.{d}f}"
    return (f"{label}: y_L {fmt(g['y_L_max_mm'], 3)} / {fmt(g['y_L_steady_mm'], 3)} mm, "
            f"phi_L {fmt(g['phi_L_max_deg'], 4)} / {fmt(g['phi_L_steady_deg'], 4)} deg, "
            f"height {fmt(g['height_max_mm'], 2)} / {fmt(g['height_steady_mm'], 3)} mm (max / steady), "
            f"torque peaks {' / '.join(f'{x:.2f}' for x in g['tau_peaks'])} N.m")


def write_csv(folder, label, rows):
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / f"{label}.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(COLUMNS)
        w.writerows(rows.tolist())


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("scenarios", nargs="*", default=["hoist-work-cycle"])
    ap.add_argument("--variant", choices=["nominal", "mismatch"], action="append")
    ap.add_argument("--out", default=None, help="a CSV per run into this folder")
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    args = ap.parse_args()
    with open(ROOT / "scenarios" / "variants" / "mismatch.toml", "rb") as f:
        mismatch = cosim.tomllib.load(f)
    for name in args.scenarios:
        s = cosim.load_scenario(name, HOIST_DIR)
        for case in s.get("cases", [{}]):
            for variant in args.variant or s["variants"]:
                rows = run(s, case, variant, pathlib.Path(args.dist), mismatch)
                g = goals(rows, s["step"])
                label = "-".join(x for x in [name, case.get("name"), variant] if x)
                print(describe(label, g))
                if args.out:
                    write_csv(pathlib.Path(args.out), label, rows)


if __name__ == "__main__":
    main()
