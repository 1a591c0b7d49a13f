"""The plant's stick-slip friction (stick_slip = true) against an independent hybrid
integration: the equations of motion derived with sympy (crane_reference), integrated by
scipy's DOP853 with event detection of every stick and slip transition. Sliding, a drive
feels the Stribeck level against its direction; stuck, it is held by a constraint whose force
follows from the equations, until that force reaches the breakaway force F_s. The plant
switches the phases between its 1 ms Runge-Kutta substeps instead (plant/src/hold.rs)."""
import shutil

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave
from scipy.integrate import solve_ivp

import crane_reference as ref

# The nominal friction of the plant (crane_interface::DriveFriction).
FRICTION = [dict(F_c=250.0, F_s=350.0, v_s=0.02), dict(F_c=150.0, F_s=250.0, v_s=0.005)]
DRIVES = [0, 2]  # y_T and b_C in q
H = 1e-3


def torques(t):
    """Forces at the drives (N), held over each communication step: F_MT = 450 sin(pi t)
    breaks the trolley away, lets it stick and breaks it away again; the carriage has none
    and its closed brake (3140 N) and stiction hold it (free, the b-axis of a load hanging
    from a carriage without stiffness runs away)."""
    return np.array([450.0 * np.sin(np.pi * t), 0.0])


def level(k, v):
    f = FRICTION[k]
    return f["F_c"] + (f["F_s"] - f["F_c"]) * np.exp(-(v / f["v_s"]) ** 2)


def accelerations(x, par, force, stuck, direction):
    """q'' and the holds' forces: [M E; E^T 0] [q''; lam] = [Q; 0] over the stuck drives."""
    q, qd = x[:4], x[4:]
    m = ref.mass_matrix(q, qd, par)
    rhs = -ref.bias(q, qd, par)
    for k, j in enumerate(DRIVES):
        damping = par["d_T"] if k == 0 else par["d_C"]
        rhs[j] += force[k] - damping * qd[j]
        if not stuck[k]:
            rhs[j] -= level(k, qd[j]) * direction[k]
    held = [j for k, j in enumerate(DRIVES) if stuck[k]]
    n = len(held)
    a = np.zeros((4 + n, 4 + n))
    a[:4, :4] = m
    for i, j in enumerate(held):
        a[j, 4 + i] = a[4 + i, j] = -1.0
    sol = np.linalg.solve(a, np.concatenate([rhs, np.zeros(n)]))
    lam = np.zeros(2)
    for i, k in enumerate([k for k in range(2) if stuck[k]]):
        lam[k] = sol[4 + i]
    return sol[:4], lam


def reference(times, par):
    """The hybrid integration: phases held between events, located by DOP853."""
    x = np.zeros(8)
    stuck, direction = [True, True], [0.0, 0.0]
    capacity = [FRICTION[0]["F_s"], FRICTION[1]["F_s"] + 628.0 * 5.0]
    out = [x.copy()]
    transitions = 0
    for t0 in times[:-1]:
        force = torques(t0)
        t, t_end = t0, t0 + H
        while t < t_end - 1e-15:
            # Breakaway: a held drive whose hold would exceed F_s slides against the hold's
            # force lam (the force the hold adds).
            _, lam = accelerations(x, par, force, stuck, direction)
            for k in range(2):
                if stuck[k] and abs(lam[k]) > capacity[k]:
                    stuck[k], direction[k] = False, -float(np.sign(lam[k]))
                    transitions += 1

            def rhs(_t, y):
                qdd, _ = accelerations(y, par, force, stuck, direction)
                qdd = qdd.copy()
                for k, j in enumerate(DRIVES):
                    if stuck[k]:
                        qdd[j] = 0.0
                return np.concatenate([y[4:], qdd])

            events = []
            for k, j in enumerate(DRIVES):
                if stuck[k]:
                    def breakaway(_t, y, k=k):
                        return abs(accelerations(y, par, force, stuck, direction)[1][k]) - capacity[k]
                    breakaway.terminal = True
                    breakaway.direction = 1
                    events.append(breakaway)
                else:
                    def stop(_t, y, j=j, k=k):
                        return y[4 + j] * direction[k]
                    stop.terminal = True
                    stop.direction = -1
                    events.append(stop)
            sol = solve_ivp(rhs, (t, t_end), x, method="DOP853", rtol=1e-10, atol=1e-12, events=events)
            assert sol.status >= 0, sol.message
            x = sol.y[:, -1].copy()
            t = sol.t[-1]
            if sol.status == 1:
                for k, j in enumerate(DRIVES):
                    if len(sol.t_events[k]) == 0:
                        continue
                    if stuck[k]:
                        lam = accelerations(x, par, force, stuck, direction)[1]
                        stuck[k], direction[k] = False, -float(np.sign(lam[k]))
                    else:
                        # The drive stops: its velocity is removed by an impulse through M
                        # (it is zero to the event's tolerance already).
                        stuck[k] = True
                        x[4 + j] = 0.0
                    transitions += 1
        out.append(x.copy())
    return np.array(out), transitions


def plant_run(path, times):
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unpacked = extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unpacked, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="plant")
    try:
        fmu.instantiate()
        fmu.setupExperiment(startTime=0.0)
        fmu.setBoolean([vr["stick_slip"], vr["brake_C"]], [True, True])
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        names = ["state.y_T", "state.phi_R", "state.b_C", "state.phi_L", "state.v_T", "state.omega_R",
                 "state.v_C", "state.omega_L"]
        rows = [fmu.getReal([vr[n] for n in names])]
        stuck = [fmu.getBoolean([vr["stuck_T"], vr["stuck_C"]])]
        k_g = np.array([150.0, 628.0])
        for t in times[:-1]:
            fmu.setReal([vr["tau_MT"], vr["tau_MC"]], list(torques(t) / k_g))
            fmu.doStep(t, H)
            rows.append(fmu.getReal([vr[n] for n in names]))
            stuck.append(fmu.getBoolean([vr["stuck_T"], vr["stuck_C"]]))
        fmu.terminate()
        fmu.freeInstance()
    finally:
        shutil.rmtree(unpacked, ignore_errors=True)
    return np.array(rows), np.array(stuck)


def test_stick_slip_agrees_with_a_hybrid_integration_with_event_detection(plant_fmu):
    times = np.arange(0, 4001) * H
    plant, stuck = plant_run(plant_fmu, times)
    par = ref.params()
    expected, transitions = reference(times, par)
    # The trolley sticks and slips several times: the test exercises the switching. The
    # plant's phases switch at the reference's events, to within a communication step (its
    # first step reports the drives stuck: the phases start there).
    changes = [times[1:][np.diff(stuck[:, k].astype(int)) != 0] for k in range(2)]
    print("transitions: reference", transitions, "plant", changes)
    assert transitions >= 6, transitions
    assert len(changes[0]) == transitions + 1 and changes[0][0] == H, changes
    assert list(changes[1]) == [H], "the carriage stays held"
    worst = {name: float(np.max(np.abs(plant[:, i] - expected[:, i])))
             for i, name in enumerate(["y_T", "phi_R", "b_C", "phi_L"])}
    scale = {name: float(np.ptp(expected[:, i])) for i, name in enumerate(["y_T", "phi_R", "b_C", "phi_L"])}
    print("stick-slip: largest deviation from the hybrid DOP853 run over 4 s:", worst, "ranges:", scale)
    # The plant switches between its 1 ms substeps where the reference locates the event,
    # where the drive is slow or held: measured 5.9e-8 m, 1.3e-8 rad and 2.2e-8 rad over
    # ranges of 9.8 mm, 2.7 mrad and 5.1 mrad.
    for name in ["y_T", "phi_R", "phi_L"]:
        assert scale[name] > 1e-3
        assert worst[name] <= 1e-6, (name, worst[name], scale[name])
    assert worst["b_C"] == 0.0 and scale["b_C"] == 0.0
    # A stuck drive does not creep: the plant's stuck stretches hold the position to the bit.
    for k, j in enumerate(DRIVES):
        held = stuck[1:, k] & stuck[:-1, k]
        assert np.all(plant[1:, j][held] == plant[:-1, j][held])
