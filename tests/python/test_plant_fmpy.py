"""CranePlant through fmpy: schema and consistency validation, simulation, and agreement with
an independent high-accuracy integration of equations derived here from the Lagrangian."""
import numpy as np
import fmpy
from fmpy.validation import validate_fmu
from scipy.integrate import solve_ivp

import crane_reference as ref
from conftest import measurements


def test_fmpy_validate_reports_no_problem(plant_fmu):
    problems = validate_fmu(plant_fmu)
    assert problems == [], problems


def test_model_description_as_fmpy_reads_it(plant_fmu):
    md = fmpy.read_model_description(plant_fmu, validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation.modelIdentifier == "CranePlant"
    cs = md.coSimulation
    assert cs.canHandleVariableCommunicationStepSize and cs.canGetAndSetFMUstate and cs.canSerializeFMUstate
    assert cs.canNotUseMemoryManagementFunctions and not cs.needsExecutionTool
    assert not cs.canBeInstantiatedOnlyOncePerProcess
    by_name = {v.name: v for v in md.modelVariables}
    for name in ["tau_MT", "tau_MC"]:
        assert by_name[name].causality == "input" and by_name[name].unit == "N.m"
    for name in measurements() + ["y_L", "m_L_meas", "l_R0_meas"]:
        assert by_name[name].causality == "output", name
    assert by_name["phi_L"].unit == "rad" and by_name["phi_L"].displayUnit == "deg"
    assert all(v.description for v in md.modelVariables)
    assert all(v.unit for v in md.modelVariables if v.type == "Real")
    for name, value in ref.NOMINAL.items():
        assert float(by_name[name].start) == value, name
    assert md.defaultExperiment.stopTime == "30" and md.defaultExperiment.stepSize == "0.001"
    assert [u.variable.name for u in md.outputs] == [v.name for v in md.modelVariables if v.causality == "output"]


def test_fmpy_simulates_the_default_experiment(plant_fmu):
    result = fmpy.simulate_fmu(plant_fmu, stop_time=5.0, start_values={"phi_R_0": 0.05, "tau_MT": 2.0},
                               output=["y_T", "phi_R", "y_L"])
    assert result["time"][-1] == 5.0 and len(result) > 100
    assert np.all(np.isfinite(result["y_L"]))
    assert result["y_T"][-1] > 0.0, "a positive trolley torque moves the trolley forward"


def test_free_swing_agrees_with_an_independent_high_accuracy_integration(plant_fmu):
    """Frictionless, zero torque, from initial angles, 1 ms communication steps, 1 s."""
    start = {"phi_R_0": 0.1, "phi_L_0": 0.05, "b_C_0": 0.01, "friction_enabled": False}
    result = fmpy.simulate_fmu(plant_fmu, stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                               start_values=start, output=measurements() + ["y_L"])
    par = ref.params()
    x0 = np.array([0.0, 0.1, 0.01, 0.05, 0, 0, 0, 0])
    t = result["time"]
    sol = solve_ivp(lambda _t, x: ref.rhs(x, par), (0.0, 1.0), x0, method="DOP853",
                    rtol=1e-12, atol=1e-14, t_eval=t, dense_output=False)
    assert sol.success
    worst = {}
    # The first four measurements are q, in the order of the reference's state.
    for i, name in enumerate(measurements()[:4]):
        worst[name] = float(np.max(np.abs(result[name] - sol.y[i])))
    print("largest deviation from DOP853 over 1 s:", worst)
    assert max(worst["y_T"], worst["b_C"]) < 1e-6
    assert max(worst["phi_R"], worst["phi_L"]) < 1e-6
    # y_L is the nonlinear load position of the same geometry.
    y_l = sol.y[0] + par["l_R0"] * np.sin(sol.y[1]) + sol.y[2] * np.cos(sol.y[3]) + par["s_L"] * np.sin(sol.y[3])
    assert np.max(np.abs(result["y_L"] - y_l)) < 1e-6
    # The run must be a real swing, not rest.
    assert np.ptp(result["phi_R"]) > 0.05


def test_sympy_derived_mass_matrix_matches_the_paper_at_rest():
    par = ref.params()
    M_paper = ref.paper_linear(par)[0]
    z = np.zeros(4)
    assert np.allclose(ref.mass_matrix(z, z, par), M_paper, rtol=1e-14, atol=1e-9)
