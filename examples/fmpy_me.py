#!/usr/bin/env python3
"""Runs dist/CranePlant.fmu as Model Exchange in fmpy with CVode, driven by the torques the
controller commanded in a co-simulation run, and compares the load with the Co-Simulation
plant replaying the same torques; `closed_loop` closes the loop with the controller FMU
instead (the plant integrated by scipy between the controller's ticks).

    python examples/fmpy_me.py [CSV] [--stop T] [--rtol R] [--out DIR] [--no-plots]

CSV is a run of the Rust runner (default: `target/release/cosim fig8` is run into --out and
its fig8-nominal.csv used). The torques of row k act from t_k to t_k+1, as in the
co-simulation (held over each communication step): fmpy gets them as a piecewise-constant
input with a step at every change, so CVode restarts there. The plant parameters are the
scenario's (the CSV's first line does not carry them: m_L and l_R0 are given with --m-L,
--l-R0; fig8's are the defaults).

The replay is open loop, and without the controller a disturbance of the swing grows about
e-fold every 0.2 s: the Co-Simulation plant at 1 ms and at 0.1 ms substeps part by 1e-6 rad
after 3.4 s of fig8. Hence the default --stop of 3 s; a longer replay compares two
trajectories that no integrator keeps together.
"""
import argparse
import csv
import ctypes
import pathlib
import subprocess
import sys
import time

import numpy as np
import fmpy
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[1]
PLANT = ROOT / "dist" / "CranePlant.fmu"


def read_torques(path):
    """Time and the commanded torques (tau_MT, tau_MC) of a runner CSV."""
    with open(path) as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    data = np.array(rows[1:], dtype=float)
    return data[:, names.index("t")], data[:, names.index("tau_MT")], data[:, names.index("tau_MC")]


def torque_signal(t, tau_mt, tau_mc, stop):
    """fmpy's input: the torques held from each row's time to the next, a step (two rows at
    one time) wherever they change."""
    keep = t <= stop + 1e-12
    t, tau_mt, tau_mc = t[keep], tau_mt[keep], tau_mc[keep]
    rows = [(t[0], tau_mt[0], tau_mc[0])]
    for k in range(1, len(t)):
        if tau_mt[k] != tau_mt[k - 1] or tau_mc[k] != tau_mc[k - 1]:
            rows.append((t[k], tau_mt[k - 1], tau_mc[k - 1]))
        rows.append((t[k], tau_mt[k], tau_mc[k]))
    return np.array(rows, dtype=[("time", np.float64), ("tau_MT", np.float64), ("tau_MC", np.float64)])


def simulate_me(signal, stop, start_values=None, rtol=1e-12, output_interval=1e-3, fmu=PLANT):
    """The Model Exchange plant in fmpy with CVode (relative tolerance rtol; the absolute
    tolerances are rtol times the states' nominal values)."""
    return fmpy.simulate_fmu(str(fmu), fmi_type="ModelExchange", solver="CVode", stop_time=stop,
                             relative_tolerance=rtol, output_interval=output_interval, input=signal,
                             start_values=start_values or {},
                             output=["y_L", "phi_L_exact", "state.y_T", "state.b_C", "end_stop_T", "end_stop_C"])


def replay_cs(t, tau_mt, tau_mc, stop, start_values=None, step=1e-3, fmu=PLANT):
    """The Co-Simulation plant stepped by `step` with the torques of row k over step k;
    returns time, y_L, phi_L_exact."""
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = extract(str(fmu))
    slave = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="cs")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    for name, value in (start_values or {}).items():
        if isinstance(value, bool):
            slave.setBoolean([vr[name]], [value])
        else:
            slave.setReal([vr[name]], [float(value)])
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    n = int(round(stop / step))
    out = np.zeros((n + 1, 3))
    out[0] = [0.0, *slave.getReal([vr["y_L"], vr["phi_L_exact"]])]
    for k in range(n):
        slave.setReal([vr["tau_MT"], vr["tau_MC"]], [tau_mt[k], tau_mc[k]])
        slave.doStep(currentCommunicationPoint=k * step, communicationStepSize=step)
        out[k + 1] = [(k + 1) * step, *slave.getReal([vr["y_L"], vr["phi_L_exact"]])]
    slave.terminate()
    slave.freeInstance()
    return out


def closed_loop(stop, rtol=1e-12, scenario="fig8", fmu=PLANT):
    """The controller FMU (Co-Simulation, 1 ms ticks) closing the loop around the Model
    Exchange plant, which scipy's DOP853 integrates between the ticks through
    fmi2SetContinuousStates and fmi2GetDerivatives (the torques held over each tick). Rows
    as the runner's CSV: t, y_L, phi_L_exact at each tick before the step."""
    from fmpy.fmi2 import FMU2Model
    from scipy.integrate import solve_ivp
    sys.path.insert(0, str(ROOT / "examples"))
    import fmpy_cosim
    s = fmpy_cosim.load_scenario(scenario, ROOT / "scenarios")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    plant = FMU2Model(guid=md.guid, unzipDirectory=extract(str(fmu)), modelIdentifier=md.modelExchange.modelIdentifier,
                      instanceName="plant")
    plant.instantiate()
    plant.setupExperiment(startTime=0.0)
    for name, value in s.get("plant", {}).items():
        plant.setReal([vr[name]], [float(value)])
    plant.enterInitializationMode()
    plant.exitInitializationMode()
    info = plant.newDiscreteStates()
    assert not info[0], "the event iteration settles in one pass"
    plant.enterContinuousTimeMode()
    ctrl = fmpy_cosim.Unit(str(ROOT / "dist" / "CraneController.fmu"), "controller")
    for name, value in s.get("controller", {}).items():
        ctrl.set(name, value)
    measurements = [v.name for v in md.modelVariables
                    if v.causality == "output" and ctrl.vars.get(v.name) is not None and ctrl.vars[v.name].causality == "input"]
    meas_vr = [vr[n] for n in measurements]
    ctrl_meas_vr = [ctrl.vr(n) for n in measurements]
    ctrl.fmu.setReal(ctrl_meas_vr, plant.getReal(meas_vr))
    ctrl.fmu.setReal([ctrl.vr("m_L"), ctrl.vr("l_R0")], plant.getReal([vr["m_L_meas"], vr["l_R0_meas"]]))
    ctrl.start()
    nx = len(md.derivatives)
    x = np.zeros(nx)
    dx = np.zeros(nx)
    px, pdx = x.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), dx.ctypes.data_as(ctypes.POINTER(ctypes.c_double))
    plant.getContinuousStates(px, nx)
    nominal = np.zeros(nx)
    plant.getNominalsOfContinuousStates(nominal.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), nx)

    def rhs(t, y):
        plant.setTime(t)
        x[:] = y
        plant.setContinuousStates(px, nx)
        plant.getDerivatives(pdx, nx)
        return dx.copy()

    h = s["step"]
    n = int(round(stop / h))
    targets = sorted(s.get("targets", []), key=lambda g: g["t"])
    nxt = 0
    rows = np.zeros((n, 3))
    state = x.copy()
    for k in range(n):
        t = k * h
        while nxt < len(targets) and targets[nxt]["t"] <= t + 1e-9:
            if "y_L" in targets[nxt]:
                ctrl.fmu.setReal([ctrl.vr("y_L_target")], [targets[nxt]["y_L"]])
            nxt += 1
        x[:] = state
        plant.setTime(t)
        plant.setContinuousStates(px, nx)
        ctrl.fmu.setReal(ctrl_meas_vr, plant.getReal(meas_vr))
        ctrl.fmu.doStep(t, h)
        plant.setReal([vr["tau_MT"], vr["tau_MC"]], ctrl.fmu.getReal([ctrl.vr("tau_MT"), ctrl.vr("tau_MC")]))
        rows[k] = [t, *plant.getReal([vr["y_L"], vr["phi_L_exact"]])]
        sol = solve_ivp(rhs, (t, t + h), state, method="DOP853", rtol=rtol, atol=rtol * nominal)
        state = sol.y[:, -1]
    ctrl.free()
    plant.terminate()
    plant.freeInstance()
    return rows


def compare(me, cs):
    """Largest differences |y_L|, |phi_L| of the ME run against the CS replay on the CS grid."""
    y = np.interp(cs[:, 0], me["time"], me["y_L"])
    phi = np.interp(cs[:, 0], me["time"], me["phi_L_exact"])
    return float(np.max(np.abs(y - cs[:, 1]))), float(np.max(np.abs(phi - cs[:, 2])))


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv", nargs="?", help="runner CSV with tau_MT, tau_MC (default: a fresh fig8 run)")
    ap.add_argument("--stop", type=float, default=3.0)
    ap.add_argument("--rtol", type=float, default=1e-12)
    ap.add_argument("--m-L", dest="m_L", type=float, default=930.0)
    ap.add_argument("--l-R0", dest="l_R0", type=float, default=4.85)
    ap.add_argument("--out", default="out-me")
    ap.add_argument("--no-plots", action="store_true")
    args = ap.parse_args(argv)
    out = pathlib.Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = args.csv
    if path is None:
        subprocess.run([str(ROOT / "target" / "release" / "cosim"), "fig8", "--out", str(out)], check=True,
                       capture_output=True)
        path = out / "fig8-nominal.csv"
    t, tau_mt, tau_mc = read_torques(path)
    start = {"m_L": args.m_L, "l_R0": args.l_R0}
    began = time.perf_counter()
    me = simulate_me(torque_signal(t, tau_mt, tau_mc, args.stop), args.stop, start, rtol=args.rtol)
    me_seconds = time.perf_counter() - began
    cs = replay_cs(t, tau_mt, tau_mc, args.stop, start)
    dy, dphi = compare(me, cs)
    print(f"Model Exchange (CVode, rtol {args.rtol:g}) vs Co-Simulation over {args.stop:g} s: "
          f"max |dy_L| = {dy:.2e} m, max |dphi_L| = {dphi:.2e} rad ({me_seconds:.1f} s in fmpy)")
    if not args.no_plots:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(8, 5))
        ax[0].plot(cs[:, 0], cs[:, 1], label="Co-Simulation")
        ax[0].plot(me["time"], me["y_L"], "--", label="Model Exchange (CVode)")
        ax[0].set_ylabel("y_L [m]")
        ax[0].legend()
        ax[1].plot(cs[:, 0], np.degrees(cs[:, 2]))
        ax[1].plot(me["time"], np.degrees(me["phi_L_exact"]), "--")
        ax[1].set_ylabel("phi_L [deg]")
        ax[1].set_xlabel("t [s]")
        fig.suptitle("CranePlant, the controller's torques replayed: Model Exchange and Co-Simulation")
        fig.savefig(out / "fmpy-me.svg")
    return {"y_L": dy, "phi_L": dphi, "seconds": me_seconds}


if __name__ == "__main__":
    main(sys.argv[1:])
