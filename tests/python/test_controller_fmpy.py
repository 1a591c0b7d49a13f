"""CraneController through fmpy: validation, and the gains it reports against scipy's
Riccati solver on design models built here from the paper."""
import numpy as np
import pytest
import fmpy
import scipy.linalg as sl
from fmpy.validation import validate_fmu

import crane_reference as ref
from conftest import dist_fmu, measurements

GAINS = [f"k_y[{i}]" for i in range(1, 5)] + [f"k_b[{i}]" for i in range(1, 5)]


@pytest.fixture(scope="module")
def controller_fmu():
    return dist_fmu("CraneController")


@pytest.fixture(scope="module")
def description(controller_fmu):
    md = fmpy.read_model_description(controller_fmu)
    return md, {v.name: v for v in md.modelVariables}


def start(md_vars, name):
    return float(md_vars[name].start)


def reported_gains(fmu, m_L, l_R0, **start_values):
    # The paper's per-axis design reports these gains (the coupled default reports 0).
    start_values.setdefault("design", 0)
    res = fmpy.simulate_fmu(fmu, stop_time=0.002, step_size=1e-3, output_interval=1e-3,
                            start_values=dict(m_L=m_L, l_R0=l_R0, **start_values), output=GAINS)
    row = res[-1]
    return np.array([row[g] for g in GAINS[:4]]), np.array([row[g] for g in GAINS[4:]])


def scipy_lqr(A, B, maxima, force, alpha):
    Q = np.diag(1.0 / np.asarray(maxima) ** 2)
    R = np.array([[1.0 / force ** 2]])
    P = sl.solve_continuous_are(A + alpha * np.eye(4), B[:, None], Q, R)
    return (np.linalg.solve(R, B[None, :] @ P)).ravel()


def test_fmpy_validate_reports_no_problem(controller_fmu):
    assert validate_fmu(controller_fmu) == []


def test_interface_names_and_units(description):
    md, v = description
    for name in measurements() + ["m_L", "l_R0", "y_L_target", "phi_L_target"]:
        assert v[name].causality == "input", name
    for name in ["tau_MT", "tau_MC", "y_L_ref", "phi_L_ref", "F_FT_hat", "F_FC_hat"] + GAINS:
        assert v[name].causality == "output", name
    assert v["tau_MT"].unit == "N.m" and v["k_b[2]"].unit == "N/rad" and v["k_y[3]"].unit == "N.s/m"
    ff = v["feedforward"]
    assert ff.type == "Enumeration" and int(ff.start) == 2
    assert [(i.name, int(i.value)) for i in ff.declaredType.items] == [("none", 0), ("decentralised", 1), ("central", 2)]
    assert v["tau_MT"].max == "10000" and v["tau_MT"].min == "-10000" and v["tau_MC"].max == v["tau_MT_max"].max
    assert v["observer"].type == "Boolean" and v["friction_feedforward"].type == "Boolean"
    assert all(x.description for x in md.modelVariables)


@pytest.mark.parametrize("m_L,l_R0", [(400.0, 2.0), (1000.0, 5.0), (2000.0, 8.0), (1800.0, 3.0)])
def test_gains_at_grid_points_equal_scipys_riccati_solution(controller_fmu, description, m_L, l_R0):
    _, v = description
    par = ref.params(m_L=m_L, l_R0=l_R0)
    (Ay, By), (Ab, Bb) = ref.design_models(par)
    ky = scipy_lqr(Ay, By, [start(v, n) for n in ["bryson_y_T", "bryson_y_L", "bryson_v_T", "bryson_v_L"]],
                   start(v, "bryson_F_MT"), start(v, "alpha_y"))
    kb = scipy_lqr(Ab, Bb, [start(v, n) for n in ["bryson_b_C", "bryson_phi_L", "bryson_v_C", "bryson_omega_L"]],
                   start(v, "bryson_F_MC"), start(v, "alpha_b"))
    fy, fb = reported_gains(controller_fmu, m_L, l_R0)
    np.testing.assert_allclose(fy, ky, rtol=1e-8)
    np.testing.assert_allclose(fb, kb, rtol=1e-8)


@pytest.mark.parametrize("m_L", [400.0, 930.0, 2000.0])
def test_reported_gains_stabilise_the_design_models_and_the_full_model(controller_fmu, description, m_L):
    _, v = description
    for l_R0 in [2.0, 4.85, 8.0]:
        par = ref.params(m_L=m_L, l_R0=l_R0)
        ky, kb = reported_gains(controller_fmu, m_L, l_R0)
        (Ay, By), (Ab, Bb) = ref.design_models(par)
        pole_y = np.linalg.eigvals(Ay - np.outer(By, ky)).real.max()
        pole_b = np.linalg.eigvals(Ab - np.outer(Bb, kb)).real.max()
        assert pole_y < -start(v, "alpha_y"), (m_L, l_R0, pole_y)
        assert pole_b < -start(v, "alpha_b"), (m_L, l_R0, pole_b)
        A, B = ref.paper_state_space(par)
        full = np.linalg.eigvals(A - B @ ref.full_feedback(par, ky, kb)).real.max()
        assert full < 0.0, (m_L, l_R0, full)
