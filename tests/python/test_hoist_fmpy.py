"""The hoisting plant (hoist = true) through fmpy, against the independent sympy derivation
of hoist_reference: the equations themselves, a free swing while the rope is paid out, the
rope force, and the fixed-rope model as the limit of a held rope."""
import fmpy
import numpy as np
from scipy.integrate import solve_ivp

import crane_reference as fixed
import hoist_reference as ref


def test_with_the_rope_held_the_5_dof_equations_reduce_to_the_fixed_rope_ones():
    par = ref.params(l_R0=4.0)
    four = [0, 2, 3, 4]
    q4, qd4 = np.array([0.3, 0.2, 0.1, -0.15]), np.array([0.5, -0.3, 0.05, 0.4])
    q = np.array([q4[0], 4.0, *q4[1:]])
    qd = np.array([qd4[0], 0.0, *qd4[1:]])
    M, h = ref.mass_matrix(q, qd, par), ref.bias(q, qd, par)
    fixed_par = fixed.params(l_R0=4.0)
    assert np.allclose(M[np.ix_(four, four)], fixed.mass_matrix(q4, qd4, fixed_par), rtol=1e-13, atol=1e-9)
    assert np.allclose(h[four], fixed.bias(q4, qd4, fixed_par), rtol=1e-12, atol=1e-9)
    # The rope's own row: its inertia is the load's plus the drum's, and its Coriolis
    # term 2 m_L l_R l_R' phi_R' appears in the rope angle's row once the rope moves.
    assert np.isclose(M[1, 1], par["m_L"] + par["J_MH"] * par["k_GH"] ** 2)
    qd_moving = qd.copy()
    qd_moving[1] = 0.5
    extra = ref.bias(q, qd_moving, par)[2] - ref.bias(q, qd, par)[2]
    assert np.isclose(extra, 2 * par["m_L"] * 4.0 * 0.5 * qd[2], rtol=1e-12)


def _hoist_run(plant_fmu, start, stop_time, outputs):
    start = dict(start, hoist=True, friction_enabled=False)
    return fmpy.simulate_fmu(plant_fmu, stop_time=stop_time, step_size=1e-3, output_interval=1e-3,
                             start_values=start, output=outputs)


def test_a_swing_while_lowering_agrees_with_an_independent_high_accuracy_integration(plant_fmu):
    """Frictionless, a constant hoist torque below the static one (the load is lowered
    while it swings), 1 ms communication steps, 1 s."""
    par = ref.params(l_R0=4.0)
    tau = 0.8 * par["m_L"] * par["g"] / par["k_GH"]
    start = {"l_R0": 4.0, "phi_R_0": 0.1, "phi_L_0": 0.05, "b_C_0": 0.01, "tau_MH": tau}
    outputs = ["y_T", "phi_R", "b_C", "phi_L", "l_R", "dl_R", "z_L", "F_R"]
    result = _hoist_run(plant_fmu, start, 1.0, outputs)
    x0 = np.array([0.0, 4.0, 0.1, 0.01, 0.05, 0, 0, 0, 0, 0])
    t = result["time"]
    sol = solve_ivp(lambda _t, x: ref.rhs(x, par, tau_MH=tau), (0.0, 1.0), x0, method="DOP853",
                    rtol=1e-12, atol=1e-14, t_eval=t)
    assert sol.success
    worst = {name: float(np.max(np.abs(result[name] - sol.y[i])))
             for i, name in [(0, "y_T"), (1, "l_R"), (2, "phi_R"), (3, "b_C"), (4, "phi_L"), (6, "dl_R")]}
    z = np.array([ref.load_height(sol.y[:5, k], par) for k in range(len(t))])
    worst["z_L"] = float(np.max(np.abs(result["z_L"] - z)))
    print("largest deviation from DOP853 over 1 s:", worst)
    assert max(worst.values()) < 1e-6, worst
    # The rope was paid out by a real amount, and the load swung.
    assert result["l_R"][-1] - 4.0 > 0.3 and np.ptp(result["phi_R"]) > 0.05
    # The rope force: the drum's equation on the reference's accelerations.
    f_ref = np.array([ref.rope_force(sol.y[:, k], par, tau_MH=tau) for k in range(len(t))])
    assert np.max(np.abs(result["F_R"][1:] - f_ref[1:])) < 1e-6 * np.max(np.abs(f_ref)), "rope force"
    assert np.all(f_ref > 0)


def test_energy_of_the_reference_is_what_the_plant_conserves(plant_fmu):
    """Undamped and frictionless, held by the static hoist torque: the reference's energy
    plus the drive's work k_GH tau_MH l_R stays put along the plant's trajectory."""
    par = ref.params(l_R0=4.0, d_T=0.0, d_C=0.0, d_H=0.0)
    tau = par["m_L"] * par["g"] / par["k_GH"]
    start = {"l_R0": 4.0, "phi_R_0": 0.2, "b_C_0": 0.02, "phi_L_0": 0.05, "tau_MH": tau,
             "d_T": 0.0, "d_C": 0.0, "d_H": 0.0}
    names = ["y_T", "l_R", "phi_R", "b_C", "phi_L", "v_T", "dl_R", "omega_R", "v_C", "omega_L"]
    result = _hoist_run(plant_fmu, start, 0.6, names)
    e = [ref.energy(np.array([result[n][k] for n in names[:5]]), np.array([result[n][k] for n in names[5:]]), par)
         + par["k_GH"] * tau * result["l_R"][k] for k in range(len(result))]
    assert np.ptp(result["l_R"]) > 0.02, "the rope moved"
    assert np.ptp(e) < 1e-6 * abs(e[0]), np.ptp(e)
