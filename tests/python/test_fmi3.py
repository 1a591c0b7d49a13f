"""The FMI 3.0 archives (dist/fmi3/): valid for fmpy's FMI 3.0 schema and rules, the same
variables and value references as the FMI 2.0 units, and the same numbers: each alone under
fmpy's simulate_fmu, and the closed loop of both run by fmpy's FMU3Slave against the same loop
of the FMI 2.0 units (FMU2Slave); the plant's FMI 3.0 Model Exchange gives its FMI 2.0 Model
Exchange results and follows its Co-Simulation."""
import shutil

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.fmi3 import FMU3Slave
from fmpy.validation import validate_fmu

from conftest import ROOT, dist_fmu, measurements

MODELS = ["CranePlant", "CraneController"]


def fmi3_fmu(name):
    path = ROOT / "dist" / "fmi3" / f"{name}.fmu"
    if not path.exists():
        raise FileNotFoundError(f"{path} is missing: run ./package.sh (the test command does) first")
    return str(path)


@pytest.mark.parametrize("name", MODELS)
def test_the_fmi3_archive_is_valid_and_declares_the_fmi2_variables(name):
    assert validate_fmu(fmi3_fmu(name)) == []
    md3, md2 = read_model_description(fmi3_fmu(name)), read_model_description(dist_fmu(name))
    assert md3.fmiVersion == "3.0" and md3.coSimulation is not None
    assert (md3.modelExchange is not None) == (md2.modelExchange is not None) == (name == "CranePlant")
    kinds = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "Enumeration": "Enumeration"}
    v2 = [(v.name, v.valueReference, kinds[v.type], v.causality, v.variability, v.start, v.unit) for v in md2.modelVariables]
    v3 = [(v.name, v.valueReference, v.type, v.causality, v.variability, v.start, v.unit) for v in md3.modelVariables
          if v.causality != "independent" and v.type != "Clock" and not v.name.startswith("eventIndicator[")]
    assert v3 == v2
    # FMI 3.0's one independent variable and the controller's Scheduled Execution clock have
    # value references of their own, published once: a new variable moves neither.
    (time,) = [v for v in md3.modelVariables if v.causality == "independent"]
    assert (time.name, time.valueReference) == ("time", 1_000_000)
    clocks = [(v.name, v.valueReference, v.causality) for v in md3.modelVariables if v.type == "Clock"]
    assert clocks == ([("tick", 1_000_001, "input")] if name == "CraneController" else [])
    assert (md3.scheduledExecution is not None) == (name == "CraneController")
    assert md3.instantiationToken == md2.guid


def test_the_plant_declares_model_exchange_with_the_fmi2_states_and_event_indicators():
    md3, md2 = read_model_description(fmi3_fmu("CranePlant")), read_model_description(dist_fmu("CranePlant"))
    me = md3.modelExchange
    assert me.modelIdentifier == md3.coSimulation.modelIdentifier == md2.modelExchange.modelIdentifier
    # providesDirectionalDerivatives (which fmpy does not read for FMI 3.0): test_directional_derivatives.py.
    assert me.canGetAndSetFMUstate and me.canSerializeFMUstate
    assert not me.needsCompletedIntegratorStep and not me.providesEvaluateDiscreteStates
    # The same states, named by value reference in FMI 3.0 as by index in FMI 2.0.
    pairs = lambda md: [(d.variable.name, d.variable.derivative.name) for d in md.derivatives]
    assert pairs(md3) == pairs(md2) and len(pairs(md3)) == 8
    # One variable per event indicator, after time's: as many as FMI 2.0's numberOfEventIndicators.
    n = md2.numberOfEventIndicators
    indicators = [v for v in md3.modelVariables if v.name.startswith("eventIndicator[")]
    assert n == 6 and [v.valueReference for v in indicators] == list(range(1_000_001, 1_000_001 + n))
    assert [e.variable.name for e in md3.eventIndicators] == [v.name for v in indicators]
    assert all(v.causality == "local" and v.variability == "continuous" for v in indicators)


def test_the_co_simulation_plant_reads_its_state_derivatives_as_in_fmi2():
    md = read_model_description(fmi3_fmu("CranePlant"))
    ders = [d.variable.name for d in md.derivatives]
    kw = dict(stop_time=0.1, step_size=1e-3, start_values={"tau_MT": 5.0}, output=ders)
    r3 = simulate_fmu(fmi3_fmu("CranePlant"), fmi_type="CoSimulation", **kw)
    r2 = simulate_fmu(dist_fmu("CranePlant"), fmi_type="CoSimulation", **kw)
    for column in ders:
        assert np.array_equal(r3[column], r2[column]), column
    assert np.any(r3[ders[0]] != 0.0), "the trolley accelerates"


def plant_me(fmu, **kw):
    return simulate_fmu(fmu, fmi_type="ModelExchange", solver="CVode", output_interval=1e-3, **kw)


def test_model_exchange_gives_the_fmi2_model_exchange_results_through_an_end_stop():
    """The carriage runs into its upper stop: the same CVode settings on both archives give the
    same numbers to the bit, events included (the same instance code and model behind both)."""
    start = {"b_C_0": 0.2, "v_C_0": 0.3, "phi_L_0": 0.02, "friction_enabled": False, "b_C_max": 0.3}
    kw = dict(stop_time=0.6, relative_tolerance=1e-10, record_events=True, start_values=start,
              output=["state.b_C", "state.v_C", "end_stop_C", "y_L", "phi_L"])
    r3, r2 = plant_me(fmi3_fmu("CranePlant"), **kw), plant_me(dist_fmu("CranePlant"), **kw)
    assert r3.dtype.names == r2.dtype.names and len(r3) == len(r2) > 600
    for column in r2.dtype.names:
        assert np.array_equal(r3[column], r2[column]), column
    assert r3["end_stop_C"].any() and r3["state.b_C"][-1] == 0.3, "the event happened"


def test_model_exchange_follows_co_simulation_over_a_short_window():
    """A held trolley torque (no end stop reached) for 2 s: CVode at rtol 1e-12 against the
    Co-Simulation plant's 1 ms steps (measured: 2.9e-9 m in y_L, 3.6e-10 rad in phi_L)."""
    fmu = fmi3_fmu("CranePlant")
    kw = dict(stop_time=2.0, start_values={"tau_MT": 5.0}, output=["y_L", "phi_L", "end_stop_T"])
    me = plant_me(fmu, relative_tolerance=1e-12, **kw)
    cs = simulate_fmu(fmu, fmi_type="CoSimulation", output_interval=1e-3, step_size=1e-3, **kw)
    assert len(me) == len(cs) == 2001 and np.array_equal(me["time"], cs["time"])
    assert not cs["end_stop_T"].any() and np.ptp(cs["y_L"]) > 0.1, "it moves, freely"
    dy, dphi = np.max(np.abs(me["y_L"] - cs["y_L"])), np.max(np.abs(me["phi_L"] - cs["phi_L"]))
    print(f"FMI 3.0 ME (CVode, rtol 1e-12) vs CS over 2 s: max |dy_L| = {dy:.2e} m, max |dphi_L| = {dphi:.2e} rad")
    assert dy < 1e-7 and dphi < 1e-7


@pytest.mark.parametrize("name", MODELS)
def test_simulate_fmu_gives_the_fmi2_results(name):
    # Each alone, its inputs held: a trolley torque for the plant, a new target for the controller.
    inputs = {"CranePlant": {"tau_MT": 100.0}, "CraneController": {"y_L_target": 1.0}}[name]
    kwargs = dict(stop_time=2.0, output_interval=1e-3, step_size=1e-3, start_values=inputs)
    r2 = simulate_fmu(dist_fmu(name), **kwargs)
    r3 = simulate_fmu(fmi3_fmu(name), **kwargs)
    assert r3.dtype.names == r2.dtype.names and len(r3) == len(r2) > 1000
    for column in r2.dtype.names:
        assert np.array_equal(r3[column], r2[column]), column
    assert any(np.any(r2[c] != r2[c][0]) for c in r2.dtype.names[1:]), "something moves"


class Unit:
    """One instance of an FMI 2.0 or 3.0 archive addressed by variable names."""

    def __init__(self, path, name, version):
        self.md = read_model_description(path)
        self.vars = {v.name: v.valueReference for v in self.md.modelVariables}
        self.dir = extract(path)
        self.version = version
        ident = self.md.coSimulation.modelIdentifier
        if version == 3:
            self.fmu = FMU3Slave(guid=self.md.instantiationToken, unzipDirectory=self.dir, modelIdentifier=ident,
                                 instanceName=name)
        else:
            self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir, modelIdentifier=ident,
                                 instanceName=name)
        self.fmu.instantiate()

    def get(self, names):
        vrs = [self.vars[n] for n in names]
        return list(self.fmu.getFloat64(vrs) if self.version == 3 else self.fmu.getReal(vrs))

    def set(self, names, values):
        vrs = [self.vars[n] for n in names]
        if self.version == 3:
            self.fmu.setFloat64(vrs, list(values))
        else:
            self.fmu.setReal(vrs, list(values))

    def start(self):
        if self.version == 3:
            self.fmu.enterInitializationMode(startTime=0.0)
        else:
            self.fmu.setupExperiment(startTime=0.0)
            self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def step(self, t, h):
        if self.version == 3:
            event, terminate, early, reached = self.fmu.doStep(t, h)
            assert not (event or terminate or early) and reached == t + h
        else:
            self.fmu.doStep(t, h)

    def free(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def closed_loop(version, duration=8.0, h=1e-3):
    """fig8's move (y_L 0 -> 2 m at t = 1 s), Gauss-Seidel as the runner: measurements to the
    controller, controller step, torques to the plant, plant step."""
    path = fmi3_fmu if version == 3 else dist_fmu
    plant, ctrl = Unit(path("CranePlant"), "plant", version), Unit(path("CraneController"), "controller", version)
    try:
        plant.set(["m_L", "l_R0"], [930.0, 4.85])
        plant.start()
        meas = measurements()
        ctrl.set(meas, plant.get(meas))
        ctrl.set(["m_L", "l_R0"], plant.get(["m_L_meas", "l_R0_meas"]))
        ctrl.start()
        rows = []
        for k in range(int(round(duration / h))):
            t = k * h
            if k == 1000:
                ctrl.set(["y_L_target"], [2.0])
            ctrl.set(meas, plant.get(meas))
            ctrl.step(t, h)
            tau = ctrl.get(["tau_MT", "tau_MC"])
            plant.set(["tau_MT", "tau_MC"], tau)
            rows.append(tau + plant.get(["y_L", "phi_L_exact"]))
            plant.step(t, h)
        return np.array(rows)
    finally:
        plant.free()
        ctrl.free()


def test_the_fmi3_closed_loop_is_the_fmi2_closed_loop_bit_for_bit():
    r2, r3 = closed_loop(2), closed_loop(3)
    assert r3.shape == r2.shape and np.array_equal(r3, r2)
    assert r2[-1, 2] > 1.0, "the load moved towards its target"


def test_the_runner_gives_the_same_csvs_with_the_fmi3_pair(tmp_path):
    """`cosim --fmi 3` (the runner's FMI 3.0 importer on dist/fmi3/) and `--fmi 3se` (the
    controller under Scheduled Execution, the runner its scheduler) against the FMI 2.0 pair:
    fig8 (a move and a hold) and the envelope case with a torque delay, byte for byte."""
    import subprocess

    cosim = str(ROOT / "target" / "release" / "cosim")
    scenarios = ["fig8", "envelope-torque-delay"]
    for version in ("2", "3", "3se"):
        subprocess.run([cosim, *scenarios, "--fmi", version, "--out", str(tmp_path / version)], check=True,
                       capture_output=True, timeout=600)
    csvs = sorted(p.name for p in (tmp_path / "2").glob("*.csv"))
    assert len(csvs) >= 4
    for version in ("3", "3se"):
        assert csvs == sorted(p.name for p in (tmp_path / version).glob("*.csv")), version
        for name in csvs:
            assert (tmp_path / version / name).read_bytes() == (tmp_path / "2" / name).read_bytes(), (version, name)
