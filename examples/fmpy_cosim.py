#!/usr/bin/env python3
"""Co-simulates dist/CranePlant.fmu and dist/CraneController.fmu with fmpy's FMU2Slave as
the master, from the same scenario files as the Rust runner (scenarios/*.toml), and plots
the paper's figures with matplotlib.

    python examples/fmpy_cosim.py [SCENARIO ...] [--out DIR] [--no-plots]
    python examples/fmpy_cosim.py hoist-work-cycle --scenario-dir scenarios/hoist

A hoisting scenario (the hoist on in [plant] and [controller]) runs through
examples/fmpy_hoist.py's master, which also wires the hoist's torque, rope speed and the
operating point every step: its goal figures are printed and its CSV written.

The master is Gauss-Seidel like the runner's default: at each communication point the
measurements go to the controller, the controller steps, its torques go to the plant, the
plant steps. Same steps, same numbers as `cosim`.
"""
import argparse
import csv
import os
import pathlib
import shutil
import sys
import tomllib

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

ROOT = pathlib.Path(__file__).resolve().parents[1]
COLUMNS = ["t", "y_L", "y_L_ref", "e_y", "phi_L", "phi_L_ref", "e_phi", "y_T", "phi_R", "b_C",
           "tau_MT", "tau_MC", "F_FT_hat", "F_FC_hat"]
# SI units of the columns (angles in rad), for the CSV header "name [unit]" as the runner writes it.
UNITS = dict(t="s", y_L="m", y_L_ref="m", e_y="m", phi_L="rad", phi_L_ref="rad", e_phi="rad", y_T="m", phi_R="rad",
             b_C="m", tau_MT="N.m", tau_MC="N.m", F_FT_hat="N", F_FC_hat="N", tau_MT_applied="N.m",
             tau_MC_applied="N.m", planned_duration_y="s", planned_duration_phi="s")
# The runner's envelope columns (runner/src/cosim.rs EXTRA_COLUMNS, group Envelope), recorded for a scenario
# with an [expect]: (column, "plant" or "controller", variable). One the FMU does not declare
# is left out, and a check that needs it fails.
ENVELOPE_COLUMNS = [
    ("end_stop_T", "plant", "end_stop_T"), ("end_stop_C", "plant", "end_stop_C"),
    ("saturated_T", "controller", "saturated_T"), ("saturated_C", "controller", "saturated_C"),
    ("target_limited", "controller", "target_limited"),
    ("planned_duration_y", "controller", "planned_duration_y"),
    ("planned_duration_phi", "controller", "planned_duration_phi"),
    ("recovering", "controller", "recovering"),
    ("tau_MT_applied", "plant", "tau_MT"), ("tau_MC_applied", "plant", "tau_MC"),
]
# Recorded besides them when the controller's standstill drives the plant's brakes
# (runner/src/cosim.rs EXTRA_COLUMNS, group Standstill).
STANDSTILL_COLUMNS = [
    ("brake_closed_T", "plant", "brake_closed_T"), ("brake_closed_C", "plant", "brake_closed_C"),
    ("stuck_T", "plant", "stuck_T"), ("stuck_C", "plant", "stuck_C"),
    ("standstill", "controller", "standstill"), ("brake_slip", "controller", "brake_slip"),
    ("F_load", "plant", "F_load"),
]
# The supervision's outputs (runner/src/cosim.rs EXTRA_COLUMNS, group Fault), recorded besides for a
# scenario whose [expect] checks faults (fault_at or no_fault).
FAULT_COLUMNS = [(c, "controller", c) for c in ["safe_stop", "fault_holding", "fault_y_T", "fault_phi_R", "fault_b_C",
                                                 "fault_phi_L", "fault_v_T", "fault_omega_R", "fault_v_C",
                                                 "fault_omega_L", "fault_m_L"]]
# At rest (runner/src/faults.rs): |dy_L/dt| below this (m/s) and |dphi_R/dt| below that (rad/s).
REST_SPEED, REST_ANGULAR_SPEED = 1e-3, 2.5e-3
ENVELOPE_PREFIX = "envelope-"
FINAL_WINDOW = 1.0
# The window at the end of a run the torques' final swing is taken over (s), as the runner's HOLD_WINDOW.
HOLD_WINDOW = 10.0


class Trace:
    """The fixed columns (rows), the envelope columns present (extra: name -> array) and, for a
    run that stopped, why."""

    def __init__(self, rows, extra=None, missing=(), stopped=None):
        self.rows, self.extra, self.missing, self.stopped = rows, extra or {}, list(missing), stopped


class Unit:
    """One FMU instance addressed by variable names. `unpacked` (folder, model description)
    reuses an FMU extracted once (a Monte Carlo worker's thousands of instances)."""

    def __init__(self, path, name, unpacked=None):
        self.own_dir = unpacked is None
        self.dir, self.md = (extract(path), read_model_description(path)) if unpacked is None else unpacked
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()

    def vr(self, name):
        if name not in self.vars:
            raise KeyError(f"unknown variable '{name}' in {self.md.modelName}")
        return self.vars[name].valueReference

    def set(self, name, value):
        v = self.vars.get(name)
        if v is None:
            raise KeyError(f"unknown variable '{name}' in {self.md.modelName}")
        if v.type == "Boolean":
            self.fmu.setBoolean([v.valueReference], [bool(value)])
        elif v.type in ("Integer", "Enumeration"):
            self.fmu.setInteger([v.valueReference], [int(value)])
        else:
            self.fmu.setReal([v.valueReference], [float(value)])

    def start_value(self, name):
        return float(self.vars[name].start)

    def start(self):
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def free(self):
        try:
            self.fmu.terminate()
        except Exception:  # an instance in the error state cannot terminate; it is freed anyway
            pass
        self.fmu.freeInstance()
        if self.own_dir:
            shutil.rmtree(self.dir, ignore_errors=True)


def load_scenario(name, scenario_dir):
    path = scenario_dir / f"{name}.toml"
    if not path.exists():
        known = sorted(p.stem for p in scenario_dir.glob("*.toml"))
        raise SystemExit(f"unknown scenario '{name}'; available: {', '.join(known)}")
    with open(path, "rb") as f:
        s = tomllib.load(f)
    s.setdefault("kind", "trajectory")
    s.setdefault("duration", 30.0)
    s.setdefault("step", 1e-3)
    s.setdefault("variants", ["nominal", "mismatch"])
    return s


def plant_values(plant, scenario, case, variant, op, mismatch):
    values = dict(scenario.get("plant", {}))
    values.update(case.get("plant", {}))
    if op is not None:
        values["m_L"], values["l_R0"] = op
    if variant == "mismatch":
        for name, factor in mismatch["factors"].items():
            values[name] = float(values.get(name, plant.start_value(name))) * factor
        values.update(mismatch["set"])
    return values


def run(scenario, case, variant, dist, mismatch, op=None):
    """The fixed trace columns as an array (what the paper's figures use)."""
    return run_trace(scenario, case, variant, dist, mismatch, op).rows


def run_trace(scenario, case, variant, dist, mismatch, op=None, unpacked=None):
    """One closed loop as a Trace. A scenario with [expect] also records the envelope columns,
    and a run of it that fails (the load lost beyond the controller's range) keeps its rows so
    far; torque_delay_steps (scenario or case) delays the torques by that many steps.
    `unpacked` maps "plant" and "controller" to FMUs extracted once (see Unit)."""
    unpacked = unpacked or {}
    plant = Unit(str(dist / "CranePlant.fmu"), "plant", unpacked.get("plant"))
    ctrl = Unit(str(dist / "CraneController.fmu"), "controller", unpacked.get("controller"))
    try:
        for name, value in plant_values(plant, scenario, case, variant, op, mismatch).items():
            plant.set(name, value)
        plant.start()
        controller_values = dict(scenario.get("controller", {}))
        controller_values.update(case.get("controller", {}))
        for name, value in controller_values.items():
            ctrl.set(name, value)
        # The measurements: the plant's outputs that the controller has as inputs.
        measurements = [v.name for v in plant.md.modelVariables
                        if v.causality == "output" and ctrl.vars.get(v.name) is not None
                        and ctrl.vars[v.name].causality == "input"]
        meas_vr = [plant.vr(n) for n in measurements]
        ctrl_meas_vr = [ctrl.vr(n) for n in measurements]
        m_l, l_r0 = plant.fmu.getReal([plant.vr("m_L_meas"), plant.vr("l_R0_meas")])
        ctrl.fmu.setReal(ctrl_meas_vr, plant.fmu.getReal(meas_vr))
        ctrl.fmu.setReal([ctrl.vr("m_L"), ctrl.vr("l_R0")], [m_l, l_r0])
        ctrl.start()
        h = scenario["step"]
        n = int(round(scenario["duration"] / h))
        targets = sorted(scenario.get("targets", []), key=lambda x: x["t"])
        nxt = 0
        out_vr = [ctrl.vr(n) for n in ["tau_MT", "tau_MC", "y_L_ref", "phi_L_ref", "F_FT_hat", "F_FC_hat"]]
        tau_vr = [plant.vr("tau_MT"), plant.vr("tau_MC")]
        obs_vr = [plant.vr(n) for n in ["y_L", "phi_L_exact", "y_T", "phi_R", "b_C"]]
        target_vr = {"y_L": ctrl.vr("y_L_target"), "phi_L_deg": ctrl.vr("phi_L_target")}
        rows = np.empty((n, len(COLUMNS)))
        envelope = "expect" in scenario
        faults = envelope and ("fault_at" in scenario["expect"] or scenario["expect"].get("no_fault", False))
        units = {"plant": plant, "controller": ctrl}
        extra_cols, missing = [], []
        # The standstill's brake commands go to the plant's brakes; pushes drive its F_load.
        standstill = controller_values.get("standstill_enabled") is True
        brake_from = [ctrl.vr("brake_T"), ctrl.vr("brake_C")] if standstill else None
        brake_to = [plant.vr("brake_T"), plant.vr("brake_C")] if standstill else None
        pushes = scenario.get("pushes", [])
        push_vr = plant.vr("F_load") if pushes else None
        columns = ENVELOPE_COLUMNS + (FAULT_COLUMNS if faults else []) + (STANDSTILL_COLUMNS if standstill else [])
        for column, who, variable in columns if envelope else []:
            v = units[who].vars.get(variable)
            if v is None or v.type not in ("Real", "Boolean", "Integer"):
                missing.append(f"{column}: the {who} FMU's {variable} is {'not declared' if v is None else 'neither Real nor Boolean'}")
            else:
                extra_cols.append((column, units[who], v.type, v.valueReference))
        extra = np.zeros((n, len(extra_cols)))
        delay = int(case.get("torque_delay_steps", scenario.get("torque_delay_steps", 0)))
        # A ring of the last `delay` torques, from the controller's initial outputs.
        ring = [list(ctrl.fmu.getReal(out_vr[:2])) for _ in range(delay)]
        slot = 0

        def read_extra(k, who):
            for j, (_, unit, kind, vr) in enumerate(extra_cols):
                if unit is who:
                    get = {"Boolean": unit.fmu.getBoolean, "Integer": unit.fmu.getInteger}.get(kind, unit.fmu.getReal)
                    extra[k, j] = float(get([vr])[0])

        # The measurement frames (and the load cell) every step; [fieldbus]: one frame repeated,
        # one a step late, every repeat_period / late_period seconds (runner/src/faults.rs Bus).
        meas_vr, ctrl_meas_vr = meas_vr + [plant.vr("m_L_meas")], ctrl_meas_vr + [ctrl.vr("m_L")]
        bus = scenario.get("fieldbus", {})
        every = {key: max(1, int(round(bus[key] / h))) for key in ("repeat_period", "late_period") if key in bus}
        previous, held, late_due = None, None, None
        stopped = None
        for k in range(n):
            t = k * h
            while nxt < len(targets) and targets[nxt]["t"] <= t + 1e-9:
                if "y_L" in targets[nxt]:
                    ctrl.fmu.setReal([target_vr["y_L"]], [targets[nxt]["y_L"]])
                if "phi_L_deg" in targets[nxt]:
                    ctrl.fmu.setReal([target_vr["phi_L_deg"]], [np.radians(targets[nxt]["phi_L_deg"])])
                nxt += 1
            try:
                fresh = list(plant.fmu.getReal(meas_vr))
                frame = fresh
                hit = lambda key: key in every and k > 0 and k % every[key] == 0
                if previous is not None:
                    if late_due == k:
                        frame, late_due = held, None
                    elif hit("late_period"):
                        frame, held, late_due = previous, fresh, k + 1
                    elif hit("repeat_period"):
                        frame = previous
                previous = fresh
                ctrl.fmu.setReal(ctrl_meas_vr, frame)
                ctrl.fmu.doStep(t, h)
                c = ctrl.fmu.getReal(out_vr)
                tau = list(c[:2])
                if delay:
                    tau, ring[slot] = ring[slot], tau
                    slot = (slot + 1) % delay
                plant.fmu.setReal(tau_vr, tau)
                if standstill:
                    plant.fmu.setBoolean(brake_to, ctrl.fmu.getBoolean(brake_from))
                if pushes:
                    force = sum(p["force"] for p in pushes if p["t"] <= t + 1e-9 < p["t"] + p["duration"])
                    plant.fmu.setReal([push_vr], [float(force)])
                p = plant.fmu.getReal(obs_vr)
                rows[k] = [t, p[0], c[2], p[0] - c[2], p[1], c[3], p[1] - c[3], p[2], p[3], p[4], c[0], c[1], c[4], c[5]]
                read_extra(k, plant)
                read_extra(k, ctrl)
                plant.fmu.doStep(t, h)
            except Exception as e:  # fmpy's FMICallException: an envelope run reports it
                if not envelope or k == 0:
                    raise
                stopped = f"stopped at t = {t} s: {e}"
                rows, extra = rows[:k], extra[:k]
                break
        return Trace(rows, {name: extra[:, j] for j, (name, *_) in enumerate(extra_cols)}, missing, stopped)
    finally:
        plant.free()
        ctrl.free()


# The runner's metrics (runner/src/metrics.rs): steady state only in holds of at least 60 s.
STEADY_HOLD, STEADY_WINDOW, SETTLING_WINDOW = 60.0, 10.0, 30.0


def holds(rows, step, minimum):
    """Index ranges [start, end) of the intervals of constant references of at least `minimum` s."""
    col = {c: rows[:, i] for i, c in enumerate(COLUMNS)}
    refs = np.stack([col["y_L_ref"], col["phi_L_ref"]], axis=1)
    change = np.concatenate([[True], np.any(refs[1:] != refs[:-1], axis=1)])
    starts = list(np.flatnonzero(change)) + [len(rows)]
    n = int(round(minimum / step))
    return [(a, b) for a, b in zip(starts[:-1], starts[1:]) if b - a >= n]


def metrics(rows, step):
    """max errors over the run; steady error = largest error in the last 10 s of each hold of at
    least 60 s; settling = envelope of the last 30 s of a hold over the 30 s before (above 1:
    the error grows). None without such a hold (the paper-shaped runs)."""
    col = {c: rows[:, i] for i, c in enumerate(COLUMNS)}
    long_holds = holds(rows, step, STEADY_HOLD)
    w, n = int(round(STEADY_WINDOW / step)), int(round(SETTLING_WINDOW / step))
    amax = lambda x: float(np.max(np.abs(x))) if len(x) else 0.0
    steady = lambda x: max(amax(x[b - w:b]) for _, b in long_holds) if long_holds else None
    ratio = lambda last, before: 0.0 if last == 0.0 else (last / before if before > 0.0 else float("inf"))
    settling = lambda x: max(ratio(amax(x[b - n:b]), amax(x[b - 2 * n:b - n])) for _, b in long_holds) if long_holds else None
    deg = lambda x: None if x is None else float(np.degrees(x))
    return dict(y_L_max_error=amax(col["e_y"]), y_L_steady_error=steady(col["e_y"]),
                phi_L_max_error_deg=float(np.degrees(amax(col["e_phi"]))),
                phi_L_steady_error_deg=deg(steady(col["e_phi"])),
                y_L_settling=settling(col["e_y"]), phi_L_settling=settling(col["e_phi"]),
                tau_MT_peak=amax(col["tau_MT"]), tau_MC_peak=amax(col["tau_MC"]),
                residual_sway_deg=deg(steady(col["phi_R"])), holds=len(long_holds))


def envelope(trace, step, expect):
    """The runner's envelope quantities (runner/src/metrics.rs `envelope`)."""
    col = {c: trace.rows[:, i] for i, c in enumerate(COLUMNS)}
    n = len(trace.rows)
    last = max(0, n - int(round(FINAL_WINDOW / step)))
    amax = lambda x: float(np.max(np.abs(x))) if len(x) else 0.0

    def set_time(x):
        on = np.asarray(x) != 0.0
        longest = run = 0
        for v in on:
            run = run + 1 if v else 0
            longest = max(longest, run)
        return float(np.count_nonzero(on)) * step, longest * step

    rises = lambda x: int(np.count_nonzero((np.asarray(x) != 0.0) & (np.concatenate([[0.0], x[:-1]]) == 0.0)))
    ex = trace.extra
    stops = ("end_stop_T" in ex and "end_stop_C" in ex)
    sat = lambda name: set_time(ex[name])[1] if name in ex else None
    start = min(n, int(round(expect.get("sway_after", 0.0) / step)))
    hold = max(0, n - int(round(HOLD_WINDOW / step)))
    closed = (ex["brake_closed_T"] != 0.0) & (ex["brake_closed_C"] != 0.0) if "brake_closed_T" in ex else None

    def return_time():
        if closed is None or "F_load" not in ex or not np.any(ex["F_load"] != 0.0):
            return None
        end = int(np.nonzero(ex["F_load"] != 0.0)[0][-1]) + 1
        if not closed[-1]:
            return float("inf")
        still_open = np.nonzero(~closed)[0]
        return 0.0 if len(still_open) == 0 else (max(int(still_open[-1]) + 1, end) - end) * step

    skip = min(n, int(round(2.0 / step)))
    return dict(
        final_torque=[amax(col["tau_MT"][hold:]), amax(col["tau_MC"][hold:])],
        final_brakes_closed=None if closed is None else bool(np.all(closed[hold:])),
        standstill_return_time=return_time(),
        torque_step=[amax(np.diff(col["tau_MT"][skip:])), amax(np.diff(col["tau_MC"][skip:]))],
        end_stop_time=set_time(np.maximum(ex["end_stop_T"], ex["end_stop_C"]))[0] if stops else None,
        end_stop_contacts=rises(ex["end_stop_T"]) + rises(ex["end_stop_C"]) if stops else None,
        saturation_T_longest=sat("saturated_T"), saturation_C_longest=sat("saturated_C"),
        final_y_L_error_mm=amax(col["e_y"][last:]) * 1e3,
        final_phi_L_error_deg=float(np.degrees(amax(col["e_phi"][last:]))),
        sway_deg=float(np.degrees(amax(col["phi_R"][start:]))),
        flags={f: (bool(np.any(ex[f] != 0.0)) if f in ex else None) for f in expect.get("flags", [])},
        torque_noise=[rms_above_20_hz(col["tau_MT"], step), rms_above_20_hz(col["tau_MC"], step)],
        torque_oscillation=[oscillation_3_to_20_hz(col["tau_MT"], step), oscillation_3_to_20_hz(col["tau_MC"], step)],
        final_torque_swing=[final_swing(col["tau_MT"], step), final_swing(col["tau_MC"], step)],
        faults=fault_figures(trace, step, expect))


def fault_figures(trace, step, expect):
    """What the supervision did (runner/src/faults.rs `figures`), for a run that checks faults."""
    if "fault_at" not in expect and not expect.get("no_fault", False):
        return None
    ex = trace.extra
    cols = {c: ex[c] for c, _, _ in FAULT_COLUMNS if c in ex}
    firsts = [int(np.argmax(x != 0.0)) for x in cols.values() if np.any(x != 0.0)]
    detected = min(firsts) if firsts else None
    y, phi_r = trace.rows[:, COLUMNS.index("y_L")], trace.rows[:, COLUMNS.index("phi_R")]
    moving = np.concatenate([[False], (np.abs(np.diff(y)) > REST_SPEED * step)
                             | (np.abs(np.diff(phi_r)) > REST_ANGULAR_SPEED * step)])
    rest = None
    if detected is not None:
        after = np.nonzero(moving[detected:])[0]
        rest = (after[-1] if len(after) else 0) * step
    at = None if detected is None else detected * step
    return dict(detection_time=None if at is None or "fault_at" not in expect else at - expect["fault_at"],
                rest_time=rest, raised=[c for c, x in cols.items() if np.any(x != 0.0)],
                missing=len(cols) < len(FAULT_COLUMNS))


def final_swing(x, step):
    """Peak-to-peak swing of the last HOLD_WINDOW seconds, as the runner's final_swing."""
    late = np.asarray(x)[max(0, len(x) - int(round(HOLD_WINDOW / step))):]
    return float(np.max(late) - np.min(late))


def high_pass(x, f0, q, fs):
    """One biquad high-pass section (bilinear transform, corner prewarped), as the runner's."""
    return biquad(x, f0, q, fs, low=False)


def low_pass(x, f0, q, fs):
    """The same section as a low-pass."""
    return biquad(x, f0, q, fs, low=True)


def biquad(x, f0, q, fs, low):
    w0 = 2.0 * np.pi * f0 / fs
    alpha = np.sin(w0) / (2.0 * q)
    c, a0 = np.cos(w0), 1.0 + alpha
    if low:
        b0, b1, b2 = (1.0 - c) / 2.0 / a0, (1.0 - c) / a0, (1.0 - c) / 2.0 / a0
    else:
        b0, b1, b2 = (1.0 + c) / 2.0 / a0, -(1.0 + c) / a0, (1.0 + c) / 2.0 / a0
    a1, a2 = -2.0 * c / a0, (1.0 - alpha) / a0
    y = np.empty(len(x))
    x1 = x2 = y1 = y2 = 0.0
    for k, x0 in enumerate(x):
        y0 = b0 * x0 + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2
        x2, x1, y2, y1 = x1, x0, y1, y0
        y[k] = y0
    return y


def filtered_twice(x, step, apply):
    """The trace after its first 2 s through `apply` forwards and backwards, without the
    filtered signal's first and last 0.5 s; None for a trace shorter than 3 s (as the runner)."""
    skip, edge = int(2.0 / step), int(0.5 / step)
    if len(x) <= skip + 2 * edge:
        return None
    y = np.asarray(x[skip:], dtype=float)
    for _ in range(2):
        y = apply(y)[::-1]
    return y[edge:len(y) - edge]


BUTTERWORTH_4 = (0.5411961, 1.30656296)


def rms_above_20_hz(x, step):
    """rms above 20 Hz: a 4th-order Butterworth high-pass forwards and backwards, after the
    first 2 s, without the filtered signal's first and last 0.5 s (as the runner)."""
    def high(y):
        for q in BUTTERWORTH_4:
            y = high_pass(y, 20.0, q, 1.0 / step)
        return y
    mid = filtered_twice(x, step, high)
    return 0.0 if mid is None else float(np.sqrt(np.mean(mid * mid)))


def oscillation_3_to_20_hz(x, step):
    """The largest 2 s rms in 3-20 Hz: 4th-order Butterworth high-pass at 3 Hz and low-pass at
    20 Hz forwards and backwards, after the first 2 s, without the filtered signal's first and
    last 0.5 s, windows every 0.5 s (as the runner)."""
    def band(y):
        for q in BUTTERWORTH_4:
            y = low_pass(high_pass(y, 3.0, q, 1.0 / step), 20.0, q, 1.0 / step)
        return y
    mid = filtered_twice(x, step, band)
    if mid is None:
        return 0.0
    window, stride = min(int(2.0 / step), len(mid)), max(int(0.5 / step), 1)
    return max(float(np.sqrt(np.mean(mid[a:a + window] ** 2))) for a in range(0, len(mid) - window + 1, stride))


def check(e, expect, stopped=None):
    """The [expect] checks as (what, measured, pass), as the runner's `check`."""
    out = []
    if stopped:
        out.append(("runs to the end", stopped, False))

    def limit(what, value, maximum, unit):
        out.append((what, "not in the trace", False) if value is None else (what, f"{value:.4f} {unit}", value <= maximum))

    if "max_end_stop_time" in expect:
        limit(f"end-stop time <= {expect['max_end_stop_time']} s", e["end_stop_time"], expect["max_end_stop_time"], "s")
    if "max_end_stop_contacts" in expect:
        limit(f"end-stop contacts <= {expect['max_end_stop_contacts']}", e["end_stop_contacts"], expect["max_end_stop_contacts"], "")
    if "max_saturation_time" in expect:
        t, c = e["saturation_T_longest"], e["saturation_C_longest"]
        limit(f"longest saturation <= {expect['max_saturation_time']} s", None if t is None or c is None else max(t, c),
              expect["max_saturation_time"], "s")
    if "final_y_L_error_mm" in expect:
        limit(f"final |y_L error| <= {expect['final_y_L_error_mm']} mm", e["final_y_L_error_mm"], expect["final_y_L_error_mm"], "mm")
    if "final_phi_L_error_deg" in expect:
        limit(f"final |phi_L error| <= {expect['final_phi_L_error_deg']} deg", e["final_phi_L_error_deg"],
              expect["final_phi_L_error_deg"], "deg")
    if "max_sway_deg" in expect:
        limit(f"|phi_R| after {expect.get('sway_after', 0.0)} s <= {expect['max_sway_deg']} deg", e["sway_deg"],
              expect["max_sway_deg"], "deg")
    def torques(what, limit, measured):
        (t, c), (mt, mc) = limit, measured
        out.append((f"{what} <= {t} / {c} N.m (trolley / carriage)", f"{mt:.4f} / {mc:.4f} N.m", mt <= t and mc <= c))

    if "max_torque_noise" in expect:
        torques("torque noise > 20 Hz", expect["max_torque_noise"], e["torque_noise"])
    if "max_torque_oscillation" in expect:
        torques("torque oscillation 3-20 Hz (largest 2 s rms)", expect["max_torque_oscillation"], e["torque_oscillation"])
    if "max_final_torque_swing" in expect:
        torques(f"torque swing at rest (last {HOLD_WINDOW:g} s, peak to peak)", expect["max_final_torque_swing"],
                e["final_torque_swing"])
    if "max_final_torque" in expect:
        torques(f"|torque| at rest (last {HOLD_WINDOW:g} s)", expect["max_final_torque"], e["final_torque"])
    if "max_torque_step" in expect:
        torques("torque step per communication step", expect["max_torque_step"], e["torque_step"])
    if "final_brakes_closed" in expect:
        want, got = expect["final_brakes_closed"], e["final_brakes_closed"]
        out.append((f"brakes closed over the last {HOLD_WINDOW:g} s: {str(want).lower()}",
                    "not in the trace (no standstill)" if got is None else str(got).lower(), got == want))
    if "max_standstill_return_time" in expect:
        limit(f"back in standstill after the push <= {expect['max_standstill_return_time']} s",
              e["standstill_return_time"], expect["max_standstill_return_time"], "s")
    for flag, raised in e["flags"].items():
        out.append((f"{flag} raised", {True: "raised", False: "never raised", None: "not in the trace"}[raised], raised is True))
    f = e.get("faults")
    if f is not None:
        seconds = lambda x: "never" if x is None else f"{x:.4f} s"
        if "max_detection_time" in expect:
            m = expect["max_detection_time"]
            d = f["detection_time"]
            out.append((f"fault detected within {m} s of t = {expect.get('fault_at', 0.0)} s", seconds(d),
                        d is not None and -1e-9 <= d <= m + 1e-9))
        if "max_rest_time" in expect:
            r = f["rest_time"]
            out.append((f"load at rest within {expect['max_rest_time']} s of the detection", seconds(r),
                        r is not None and r <= expect["max_rest_time"] + 1e-9))
        if expect.get("no_fault", False):
            out.append(("no fault raised", ", ".join(f["raised"]) or "none", not f["raised"] and not f["missing"]))
        if f["missing"]:
            out.append(("the supervision outputs are in the trace", "the controller FMU does not declare them", False))
    return out


def write_csv(path, rows, extra=None):
    extra = extra or {}
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow([f"{c} [{UNITS[c]}]" for c in COLUMNS] + [f"{c} [{UNITS.get(c, '1')}]" for c in extra])
        cols = list(extra.values())
        w.writerows([[f"{v:.9e}" for v in r] + [f"{c[k]:.9e}" for c in cols] for k, r in enumerate(rows)])


def torque_limits(scenario, case, dist):
    """The controller's torque limits (N.m): the scenario's values, else the FMU's start values."""
    values = {v.name: v.start for v in read_model_description(str(dist / "CraneController.fmu")).modelVariables}
    values.update(scenario.get("controller", {}))
    values.update(case.get("controller", {}))
    return float(values["tau_MT_max"]), float(values["tau_MC_max"])


def _figure(title, n_rows):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(n_rows, 2, figsize=(12, 2.6 * n_rows + 0.8), layout="constrained")
    import textwrap
    fig.suptitle("\n".join(textwrap.wrap(title, 110)), fontsize=11)
    return plt, fig, ax.ravel()


def _finish(plt, fig, axes, path, limits):
    for a in axes:
        a.set_title(a.get_title(), loc="left", fontsize=10)
        a.set_title("")
        a.grid(True, alpha=0.3)
        a.set_xlabel("t (s)")
        if a.get_legend_handles_labels()[0]:
            # Above the axes, never over the curves.
            a.legend(loc="lower right", bbox_to_anchor=(1.0, 1.0), ncol=3, fontsize=8, frameon=False, borderaxespad=0.2)
    for a, lim in zip(axes[4:6], limits):
        for sign in (1, -1):
            a.axhline(sign * lim, color="k", linestyle=":", linewidth=1)
        a.annotate(f"limit ±{lim:g} N.m", xy=(1.0, lim), xycoords=("axes fraction", "data"), xytext=(-3, -3),
                   textcoords="offset points", ha="right", va="top", fontsize=8)
    fig.savefig(path)
    plt.close(fig)


def plot_run(path, title, rows, limits):
    """The runner's figure: positions, errors, angles, torques with limits, b_C, observer estimates."""
    col = {c: rows[:, i] for i, c in enumerate(COLUMNS)}
    t = col["t"]
    plt, fig, ax = _figure(title, 4)
    ax[0].plot(t, col["y_L_ref"], "--", color="0.45", label="$y_{L,ref}$")
    ax[0].plot(t, col["y_L"], label="$y_L$")
    ax[0].plot(t, col["y_T"], label="$y_T$ (trolley)")
    ax[0].set(title="load and trolley position", ylabel="position (m)")
    ax[1].plot(t, 1e3 * col["e_y"], "C3", label="$y_L - y_{L,ref}$")
    ax[1].set(title="load position error", ylabel="error (mm)")
    ax[2].plot(t, np.degrees(col["phi_L_ref"]), "--", color="0.45", label=r"$\varphi_{L,ref}$")
    ax[2].plot(t, np.degrees(col["phi_L"]), "C2", label=r"$\varphi_L$")
    ax[2].plot(t, np.degrees(col["phi_R"]), "C1", label=r"$\varphi_R$ (rope)")
    ax[2].set(title="load angle and rope angle", ylabel="angle (deg)")
    ax[3].plot(t, np.degrees(col["e_phi"]), "C3", label=r"$\varphi_L - \varphi_{L,ref}$")
    ax[3].set(title="load angle error", ylabel="error (deg)")
    ax[4].plot(t, col["tau_MT"], "C4", label=r"$\tau_{MT}$")
    ax[4].set(title="trolley motor torque", ylabel="torque (N.m)")
    ax[5].plot(t, col["tau_MC"], "C1", label=r"$\tau_{MC}$")
    ax[5].set(title="carriage motor torque", ylabel="torque (N.m)")
    ax[6].plot(t, 1e3 * col["b_C"], "C0", label="$b_C$")
    ax[6].set(title="carriage displacement", ylabel="$b_C$ (mm)")
    ax[7].plot(t, col["F_FT_hat"], "C4", label=r"$\hat F_{FT}$ (trolley)")
    ax[7].plot(t, col["F_FC_hat"], "C1", label=r"$\hat F_{FC}$ (carriage)")
    ax[7].set(title="observer estimates of the friction", ylabel="force (N)")
    _finish(plt, fig, ax, path, limits)


def plot_comparison(path, title, runs, limits):
    """Several runs in the same axes (observer on/off, nominal/mismatch, central/decentralised)."""
    plt, fig, ax = _figure(title, 4)
    first = {c: runs[0][1][:, i] for i, c in enumerate(COLUMNS)}
    ax[0].plot(first["t"], first["y_L_ref"], "--", color="0.45", label="$y_{L,ref}$")
    ax[2].plot(first["t"], np.degrees(first["phi_L_ref"]), "--", color="0.45", label=r"$\varphi_{L,ref}$")
    for k, (label, rows) in enumerate(runs):
        col = {c: rows[:, i] for i, c in enumerate(COLUMNS)}
        t, c = col["t"], f"C{[0, 3, 2, 4][k % 4]}"
        ax[0].plot(t, col["y_L"], c, label=label)
        ax[1].plot(t, 1e3 * col["e_y"], c, label=label)
        ax[2].plot(t, np.degrees(col["phi_L"]), c, label=label)
        ax[3].plot(t, np.degrees(col["e_phi"]), c, label=label)
        ax[4].plot(t, col["tau_MT"], c, label=label)
        ax[5].plot(t, col["tau_MC"], c, label=label)
        ax[6].plot(t, 1e3 * col["b_C"], c, label=label)
        ax[7].plot(t, col["F_FC_hat"], c, label=label)
    for a, (name, unit) in zip(ax, [("load position $y_L$", "m"), ("load position error", "mm"), (r"load angle $\varphi_L$", "deg"),
                                    ("load angle error", "deg"), (r"trolley torque $\tau_{MT}$", "N.m"),
                                    (r"carriage torque $\tau_{MC}$", "N.m"), ("carriage displacement $b_C$", "mm"),
                                    (r"observer estimate $\hat F_{FC}$", "N")]):
        a.set(title=name, ylabel=unit)
    _finish(plt, fig, ax, path, limits)


def run_gains(scenario, dist, out, plots):
    gains = [f"k_y[{i}]" for i in range(1, 5)] + [f"k_b[{i}]" for i in range(1, 5)]
    l0 = scenario.get("plant", {}).get("l_R0", 4.85)
    masses = np.arange(300.0, 2101.0, 100.0)
    table = []
    for m in masses:
        c = Unit(str(dist / "CraneController.fmu"), "gains")
        for name, value in scenario.get("controller", {}).items():
            c.set(name, value)
        c.set("m_L", m)
        c.set("l_R0", l0)
        c.start()
        c.fmu.doStep(0.0, scenario["step"])
        table.append(c.fmu.getReal([c.vr(g) for g in gains]))
        c.free()
    table = np.array(table)
    with open(out / f"{scenario['name']}-fmpy.csv", "w", newline="") as f:
        w = csv.writer(f)
        units = ["N/m", "N/m", "N.s/m", "N.s/m", "N/m", "N/rad", "N.s/m", "N.s/rad"]
        w.writerow(["m_L [kg]"] + [f"{g} [{u}]" for g, u in zip(gains, units)])
        for m, row in zip(masses, table):
            w.writerow([m] + list(row))
    if plots:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(figsize=(8, 4))
        ax.plot(masses, table[:, 4], "o-")
        ax.set_xlabel("$m_L$ (kg)")
        ax.set_ylabel("$k_{b}[1]$ (N/m)")
        ax.set_title(f"scheduled gain on $b_C$ (the paper's Fig. 3), $l_{{R0}}$ = {l0} m", fontsize=11)
        ax.grid(True, alpha=0.3)
        fig.tight_layout()
        fig.savefig(out / f"{scenario['name']}-fmpy.png")
        plt.close(fig)
    return table


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("scenarios", nargs="*", default=["fig8"])
    ap.add_argument("--out", default="out-fmpy")
    ap.add_argument("--dist", default=str(ROOT / "dist"))
    ap.add_argument("--scenario-dir", default=str(ROOT / "scenarios"))
    ap.add_argument("--no-plots", action="store_true")
    ap.add_argument("--strict", action="store_true", help="exit status 1 if an [expect] check fails")
    args = ap.parse_args(argv)
    out, dist, sdir = pathlib.Path(args.out), pathlib.Path(args.dist), pathlib.Path(args.scenario_dir)
    for fmu in ["CranePlant.fmu", "CraneController.fmu"]:
        if not (dist / fmu).exists():
            raise SystemExit(f"{dist / fmu} not found: build it with ./package.sh")
    out.mkdir(parents=True, exist_ok=True)
    # A subfolder of scenarios (scenarios/hoist/) shares its parent's mismatch variant.
    variants = sdir / "variants" if (sdir / "variants").exists() else sdir.parent / "variants"
    with open(variants / "mismatch.toml", "rb") as f:
        mismatch = tomllib.load(f)
    results = []
    traces = {}
    verdicts = []
    names = []
    for name in args.scenarios:
        names += sorted(p.stem for p in sdir.glob(f"{ENVELOPE_PREFIX}*.toml")) if name == "envelope" else [name]
    for name in names:
        s = load_scenario(name, sdir)
        if s["kind"] == "gains":
            run_gains(s, dist, out, not args.no_plots)
            continue
        if s["kind"] == "sweep":
            base = load_scenario(s["base"], sdir)
            points = [(m, l) for m in s["sweep_m_L"] for l in s["sweep_l_R0"]]
            for i, op in enumerate(points):
                for variant in s["variants"]:
                    rows = run(base, {}, variant, dist, mismatch, op)
                    results.append((f"{name} m={op[0]:.0f} l={op[1]:.1f} {variant}", metrics(rows, base["step"])))
                print(f"sweep: {i + 1}/{len(points)}", file=sys.stderr)
            continue
        cases = s.get("cases") or [{"name": ""}]
        if s["plant"].get("hoist") and s["controller"].get("hoist"):
            import fmpy_hoist  # the hoisting master (built on this file's helpers)
            for case in cases:
                for variant in s["variants"]:
                    rows = fmpy_hoist.run(s, case, variant, dist, mismatch)
                    label = "-".join(x for x in [s["name"], case["name"], variant] if x)
                    print(fmpy_hoist.describe(label, fmpy_hoist.goals(rows, s["step"])))
                    fmpy_hoist.write_csv(out, label, rows)
            continue
        for case in cases:
            limits = torque_limits(s, case, dist)
            for variant in s["variants"]:
                label = "-".join(x for x in [s["name"], case["name"], variant] if x)
                trace = run_trace(s, case, variant, dist, mismatch)
                rows = trace.rows
                write_csv(out / f"{label}.csv", rows, trace.extra)
                if "expect" in s:
                    e = envelope(trace, s["step"], s["expect"])
                    checks = check(e, s["expect"], trace.stopped)
                    verdicts.append((label, e, checks, trace.missing))
                if not args.no_plots:
                    plot_run(out / f"{label}.png", f"{label}: {s['description']}", rows, limits)
                traces[(s["name"], case["name"], variant)] = rows
                results.append((label, metrics(rows, s["step"])))
        if not args.no_plots:
            limits = torque_limits(s, cases[0], dist)
            for variant in s["variants"] if len(cases) > 1 else []:
                runs = [(c["name"], traces[(s["name"], c["name"], variant)]) for c in cases]
                plot_comparison(out / f"{s['name']}-{variant}-cases.png",
                                f"{s['name']}, {variant} variant: {' vs '.join(r[0] for r in runs)} — {s['description']}", runs, limits)
            for case in cases if len(s["variants"]) > 1 else []:
                stem = "-".join(x for x in [s["name"], case["name"]] if x)
                runs = [(v, traces[(s["name"], case["name"], v)]) for v in s["variants"]]
                plot_comparison(out / f"{stem}-variants.png", f"{stem}: nominal plant vs mismatch — {s['description']}", runs,
                                torque_limits(s, case, dist))
    if not args.no_plots:
        for variant in ["nominal", "mismatch"]:
            if ("fig8", "", variant) in traces and ("fig7", "", variant) in traces:
                plot_comparison(out / f"feedforward-{variant}.png",
                                f"central (fig8) vs decentralised (fig7) feedforward, {variant} variant: 2 m move, phi_L,ref = 0",
                                [("central", traces[("fig8", "", variant)]), ("decentralised", traces[("fig7", "", variant)])],
                                torque_limits(load_scenario("fig8", sdir), {}, dist))
    fmt = lambda x, k, d: "-" if x is None else f"{x * k:.{d}f}"
    print(f"{'run':<34} {'yL max mm':>10} {'yL ss mm':>9} {'phiL max deg':>13} {'phiL ss deg':>12} "
          f"{'tauT pk':>8} {'tauC pk':>8} {'settl y':>8} {'settl p':>8}")
    for label, m in results:
        print(f"{label:<34} {1e3 * m['y_L_max_error']:>10.3f} {fmt(m['y_L_steady_error'], 1e3, 3):>9} "
              f"{m['phi_L_max_error_deg']:>13.4f} {fmt(m['phi_L_steady_error_deg'], 1, 4):>12} "
              f"{m['tau_MT_peak']:>8.2f} {m['tau_MC_peak']:>8.2f} "
              f"{fmt(m['y_L_settling'], 1, 2):>8} {fmt(m['phi_L_settling'], 1, 2):>8}")
    failed = print_envelope(verdicts)
    if failed and args.strict:
        raise SystemExit(1)
    return results


def print_envelope(verdicts):
    """The envelope table with PASS/FAIL per run and the failed checks; True if any failed."""
    if not verdicts:
        return False
    opt = lambda x: "-" if x is None else f"{x:.3f}"
    print(f"\n{'envelope run':<44} {'stop s':>8} {'contacts':>8} {'sat T s':>8} {'sat C s':>8} {'final yL mm':>11} "
          f"{'final phi deg':>13} {'sway deg':>8} {'noise T':>8} {'noise C':>8} {'osc T':>8} {'osc C':>8}  verdict")
    for label, e, checks, _ in verdicts:
        verdict = "PASS" if all(c[2] for c in checks) else "FAIL"
        contacts = "-" if e["end_stop_contacts"] is None else str(e["end_stop_contacts"])
        print(f"{label:<44} {opt(e['end_stop_time']):>8} {contacts:>8} {opt(e['saturation_T_longest']):>8} "
              f"{opt(e['saturation_C_longest']):>8} {e['final_y_L_error_mm']:>11.3f} {e['final_phi_L_error_deg']:>13.4f} "
              f"{e['sway_deg']:>8.4f} {e['torque_noise'][0]:>8.3f} {e['torque_noise'][1]:>8.3f} "
              f"{e['torque_oscillation'][0]:>8.3f} {e['torque_oscillation'][1]:>8.3f}  {verdict}")
    for label, _, checks, _ in verdicts:
        for what, measured, ok in checks:
            if not ok:
                print(f"  FAIL {label}: {what} (measured {measured})")
    for m in sorted({m for *_, missing in verdicts for m in missing}):
        print(f"  note: column left out: {m}")
    return any(not all(c[2] for c in checks) for _, _, checks, _ in verdicts)


if __name__ == "__main__":
    main()
