"""CranePlant as FMI 2.0 Model Exchange in fmpy with CVode: the description, the replay of a
closed-loop run's torques against the Co-Simulation plant, and an end-stop event."""
import csv
import subprocess
import sys

import numpy as np
import fmpy
from fmpy.validation import validate_fmu

from conftest import ROOT, dist_fmu

sys.path.insert(0, str(ROOT / "examples"))
import fmpy_me  # noqa: E402

STATES = ["y_T", "phi_R", "b_C", "phi_L", "v_T", "omega_R", "v_C", "omega_L"]


def test_the_plant_describes_model_exchange_beside_co_simulation_and_validates(plant_fmu):
    assert validate_fmu(plant_fmu) == []
    md = fmpy.read_model_description(plant_fmu, validate=True)
    me = md.modelExchange
    assert me is not None and me.modelIdentifier == md.coSimulation.modelIdentifier == "CranePlant"
    assert me.canGetAndSetFMUstate and me.canSerializeFMUstate and not me.needsCompletedIntegratorStep
    assert md.numberOfEventIndicators == 6
    assert [d.variable.name for d in md.derivatives] == [f"der(state.{s})" for s in STATES]
    assert [d.variable.derivative.name for d in md.derivatives] == [f"state.{s}" for s in STATES]
    assert [v.name for v in md.modelVariables if v.name.startswith("state.")] == [f"state.{s}" for s in STATES]
    initial = {u.variable.name for u in md.initialUnknowns}
    assert all(f"state.{s}" in initial and f"der(state.{s})" in initial for s in STATES)
    controller = fmpy.read_model_description(dist_fmu("CraneController"), validate=True)
    assert controller.modelExchange is None and controller.numberOfEventIndicators == 0


def fig8_torques(tmp_path):
    subprocess.run([str(ROOT / "target" / "release" / "cosim"), "fig8", "--out", str(tmp_path)], check=True,
                   capture_output=True)
    return fmpy_me.read_torques(tmp_path / "fig8-nominal.csv")


def test_model_exchange_with_cvode_follows_the_co_simulation_plant_on_the_fig8_torques(tmp_path):
    """The controller's torques of fig8 (nominal) replayed open loop: the load position and
    angle of the ME plant in CVode against the CS plant stepping at 1 ms with the same
    torques, over the first 3 s (the start of the move). The open-loop replay is
    ill-conditioned beyond: the CS plant at 1 ms and at 0.1 ms substeps themselves part by
    1e-6 rad after 3.4 s and by 0.5 rad after 10 s (a disturbance grows about e-fold every
    0.2 s without the controller), so no integrator can follow another there; the 3 s
    window is checked to be well conditioned the same way."""
    t, tau_mt, tau_mc = fig8_torques(tmp_path)
    stop = 3.0
    assert np.ptp(tau_mt[t <= stop]) > 1.0, "the torques of a move"
    start = {"m_L": 930.0, "l_R0": 4.85}
    me = fmpy_me.simulate_me(fmpy_me.torque_signal(t, tau_mt, tau_mc, stop), stop, start, rtol=1e-12)
    cs = fmpy_me.replay_cs(t, tau_mt, tau_mc, stop, start)
    fine = fmpy_me.replay_cs(t, tau_mt, tau_mc, stop, dict(start, max_substep=1e-4))
    assert abs(me["time"][-1] - stop) < 1e-9 and cs.shape[0] == 3001
    assert np.ptp(cs[:, 1]) > 0.05, "the load moved"
    conditioned = max(np.max(np.abs(cs[:, 1] - fine[:, 1])), np.max(np.abs(cs[:, 2] - fine[:, 2])))
    assert conditioned < 1e-7, f"the window is well conditioned: CS at 1 ms vs 0.1 ms {conditioned:.1e}"
    dy, dphi = fmpy_me.compare(me, cs)
    print(f"ME (CVode, rtol 1e-12) vs CS over {stop:g} s: max |dy_L| = {dy:.2e} m, max |dphi_L| = {dphi:.2e} rad")
    assert dy < 1e-6 and dphi < 1e-6


def test_the_model_exchange_plant_in_the_closed_loop_gives_the_co_simulation_run_over_60_s(tmp_path):
    """fig8 (nominal) closed by the controller FMU around the ME plant, integrated by DOP853
    at rtol 1e-12 between the 1 ms ticks, against the runner's run with the CS plant: with
    the controller in the loop the comparison is well conditioned over the whole minute."""
    subprocess.run([str(ROOT / "target" / "release" / "cosim"), "fig8", "--out", str(tmp_path)], check=True,
                   capture_output=True)
    with open(tmp_path / "fig8-nominal.csv") as f:
        rows = list(csv.reader(f))
    names = [h.split(" [")[0] for h in rows[0]]
    cs = np.array(rows[1:60001], dtype=float)
    me = fmpy_me.closed_loop(60.0)
    assert np.max(np.abs(me[:, 0] - cs[:, 0])) < 1e-12
    assert np.ptp(cs[:, names.index("y_L")]) > 1.9, "the 2 m move"
    dy = np.max(np.abs(me[:, 1] - cs[:, names.index("y_L")]))
    dphi = np.max(np.abs(me[:, 2] - cs[:, names.index("phi_L")]))
    print(f"closed loop, ME (DOP853, rtol 1e-12) vs CS over 60 s: max |dy_L| = {dy:.2e} m, max |dphi_L| = {dphi:.2e} rad")
    assert dy < 1e-6 and dphi < 1e-6


def carriage_run(fmu, b_max, **kw):
    start = {"b_C_0": 0.2, "v_C_0": 0.3, "phi_L_0": 0.02, "friction_enabled": False, "b_C_max": b_max}
    return fmpy.simulate_fmu(fmu, start_values=start, output=["state.b_C", "state.v_C", "end_stop_C"], **kw)


def test_an_end_stop_is_an_event_located_within_a_microsecond(plant_fmu):
    """The carriage runs into its upper stop at 0.3 m. Reference: the same motion without the
    stop (b_C_max = 10 m) in the Co-Simulation plant at 10 µs substeps, where b_C crosses
    0.3 m (linear interpolation between steps of 10 µs: far below a microsecond)."""
    free = carriage_run(plant_fmu, 10.0, fmi_type="CoSimulation", stop_time=0.6, step_size=1e-5,
                        output_interval=1e-5)
    k = int(np.argmax(free["state.b_C"] >= 0.3))
    assert k > 0 and free["end_stop_C"].sum() == 0
    b0, b1 = free["state.b_C"][k - 1], free["state.b_C"][k]
    t_ref = free["time"][k - 1] + (0.3 - b0) / (b1 - b0) * (free["time"][k] - free["time"][k - 1])
    me = carriage_run(plant_fmu, 0.3, fmi_type="ModelExchange", solver="CVode", stop_time=0.6,
                      relative_tolerance=1e-10, output_interval=1e-3, record_events=True)
    hit = int(np.argmax(me["end_stop_C"]))
    assert me["end_stop_C"][hit] and hit > 0
    t_event = me["time"][hit]
    print(f"end-stop event at {t_event:.9f} s, reference crossing {t_ref:.9f} s: {abs(t_event - t_ref):.1e} s apart")
    assert abs(t_event - t_ref) < 1e-6
    # On the stop and at rest there after the impact, up to the end of the run.
    assert np.all(me["state.b_C"][hit:] == 0.3) and np.all(me["state.v_C"][hit:] == 0.0)
    assert np.all(me["state.b_C"][:hit] < 0.3 + 1e-9)


def test_the_example_replays_a_run_in_model_exchange(tmp_path):
    result = fmpy_me.main(["--stop", "2", "--out", str(tmp_path), "--no-plots"])
    assert result["y_L"] < 1e-6 and result["phi_L"] < 1e-6
    assert (tmp_path / "fig8-nominal.csv").exists()
