"""The controller's supervision through FMI (fmpy as the master): a sensor fault is flagged,
warned about and stopped on while every call returns fmi2OK; fault_reset and fmi2Reset clear
it; the plant's fault injection freezes a reading."""
import fmpy
from fmpy.fmi2 import FMU2Slave

from conftest import dist_fmu, measurements


def instance(name):
    path = dist_fmu(name)
    md = fmpy.read_model_description(path)
    unzipped = fmpy.extract(path)
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=name)
    fmu.instantiate(callbacks=None, loggingOn=True)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    return fmu, vr


def test_a_jump_is_a_fault_not_an_fmi_error_and_both_resets_clear_it():
    fmu, vr = instance("CraneController")
    meas = [vr[n] for n in measurements()]
    codes = [vr[f"fault_{n}"] for n in measurements()] + [vr["fault_m_L"]]

    def start():
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()

    def steps(t, n, y_T):
        for k in range(n):
            fmu.setReal(meas, [y_T, 0, 0, 0, 0, 0, 0, 0])
            # fmpy raises on a status beyond fmi2Warning; the warnings are log messages.
            fmu.doStep(t + k * 1e-3, 1e-3)
        return t + n * 1e-3

    def state():
        return fmu.getBoolean([vr["safe_stop"]])[0], fmu.getInteger(codes)

    start()
    t = steps(0.0, 20, 0.0)
    assert state() == (False, [0] * 9)
    t = steps(t, 5, 1.0)
    safe_stop, c = state()
    assert safe_stop and c == [3] + [0] * 8, c
    # Latched: a plausible reading again does not clear it.
    t = steps(t, 20, 0.0)
    assert state()[0]
    fmu.setBoolean([vr["fault_reset"]], [True])
    t = steps(t, 1, 0.0)
    fmu.setBoolean([vr["fault_reset"]], [False])
    t = steps(t, 20, 0.0)
    assert state() == (False, [0] * 9)
    # Again, and fmi2Reset.
    t = steps(t, 5, 1.0)
    assert state()[0]
    fmu.reset()
    start()
    steps(0.0, 20, 0.0)
    assert state() == (False, [0] * 9)
    fmu.terminate()
    fmu.freeInstance()


def test_the_plant_freezes_the_reading_it_is_told_to():
    res = fmpy.simulate_fmu(dist_fmu("CranePlant"), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                            start_values=dict(tau_MT=5.0, sensor_fault_signal=1, sensor_fault_kind=1,
                                              sensor_fault_time=0.5),
                            output=["y_T", "state.y_T"])
    frozen = res[res["time"] >= 0.5]["y_T"]
    assert (frozen == frozen[0]).all()
    assert res["state.y_T"][-1] > frozen[0] + 1e-3, "the trolley moves on, its reading does not"


def test_a_dead_load_cell_reads_0_a_mass_fault_with_the_gains_kept(capfd):
    """m_L = 0 is inside the input's declared range: fmi2SetReal takes it, the supervision
    flags the mass (code 2, out of range) once, no safe stop, and the torques are those of an
    instance whose load cell kept reading 930 kg."""
    pair = [instance("CraneController") for _ in range(2)]
    for fmu, vr in pair:
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        fmu.setReal([vr["y_L_target"]], [1.0])
        fmu.exitInitializationMode()
    vr = pair[0][1]
    torques = [vr["tau_MT"], vr["tau_MC"]]
    for k in range(1500):
        masses = [0.0 if k >= 500 else 930.0, 930.0]
        for (fmu, _), m_L in zip(pair, masses):
            fmu.setReal([vr["m_L"]], [m_L])
            fmu.doStep(k * 1e-3, 1e-3)
        dead, good = (fmu.getReal(torques) for fmu, _ in pair)
        assert dead == good, (k, dead, good)
    assert max(abs(x) for x in good) > 0.1, "the move drives the torques"
    dead, good = pair[0][0], pair[1][0]
    assert dead.getInteger([vr["fault_m_L"]]) == [2]
    assert dead.getBoolean([vr["safe_stop"]]) == [False]
    assert good.getInteger([vr["fault_m_L"]]) == [0]
    out, err = capfd.readouterr()
    assert (out + err).count("m_L = 0 kg is out of range") == 1, out + err
    for fmu, _ in pair:
        fmu.terminate()
        fmu.freeInstance()


def test_the_hoisting_plant_freezes_its_drum_encoder_while_the_rope_runs():
    """sensor_fault_signal = 10 (l_R0_meas) with the hoist on: the reading stays from the
    fault time on while the rope (l_R, exact) pays out under a hoist torque short of the
    load's weight."""
    res = fmpy.simulate_fmu(dist_fmu("CranePlant"), stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                            start_values=dict(hoist=True, tau_MH=30.0, sensor_fault_signal=10, sensor_fault_kind=1,
                                              sensor_fault_time=0.5),
                            output=["l_R0_meas", "l_R"])
    before, after = res[res["time"] < 0.5], res[res["time"] >= 0.5]
    assert (after["l_R0_meas"] == after["l_R0_meas"][0]).all()
    assert after["l_R"][-1] > after["l_R"][0] + 1e-3, "the rope pays out, its reading does not"
    assert (abs(before["l_R0_meas"] - before["l_R"]) < 1e-9).all(), "exact before the fault"
