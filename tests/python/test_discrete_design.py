"""feedback_design = discrete: the gains the controller FMU reports for the paper's per-axis
design at T_s = 10 ms are those of an independent sampled-data LQR built here: the design
models of crane_reference discretised for a held input (scipy's expm), the continuous
time-weighted cost integrated over each period by Van Loan's block exponential, and
scipy's discrete-time Riccati solver with the cross weight."""
import numpy as np
import pytest
import scipy.linalg as sl

import crane_reference as ref
from test_controller_fmpy import controller_fmu, description, reported_gains, start  # noqa: F401

PERIOD = 0.01


def sampled_lqr(A, B, maxima, force, alpha, period):
    n = A.shape[0]
    Q = np.diag(1.0 / np.asarray(maxima) ** 2)
    R = np.array([[1.0 / force ** 2]])
    # z = [x; u], u held: dz/dt = F z; the cost weight e^{2 alpha t} enters as F + alpha I.
    F = np.zeros((n + 1, n + 1))
    F[:n, :n] = A
    F[:n, n] = B
    F += alpha * np.eye(n + 1)
    W = sl.block_diag(Q, R)
    C = np.block([[-F.T, W], [np.zeros_like(F), F]])
    E = sl.expm(C * period)
    E22, E12 = E[n + 1:, n + 1:], E[:n + 1, n + 1:]
    WT = E22.T @ E12
    WT = 0.5 * (WT + WT.T)
    Phi, Gamma = E22[:n, :n], E22[:n, n:]
    Qd, Nd, Rd = WT[:n, :n], WT[:n, n:], WT[n:, n:]
    P = sl.solve_discrete_are(Phi, Gamma, Qd, Rd, s=Nd)
    K = np.linalg.solve(Rd + Gamma.T @ P @ Gamma, Gamma.T @ P @ Phi + Nd.T)
    return K.ravel(), Phi, Gamma


@pytest.mark.parametrize("m_L,l_R0", [(400.0, 2.0), (1000.0, 5.0), (2000.0, 8.0)])
def test_sampled_gains_equal_scipys_discrete_riccati_solution(controller_fmu, description, m_L, l_R0):
    _, v = description
    par = ref.params(m_L=m_L, l_R0=l_R0)
    (Ay, By), (Ab, Bb) = ref.design_models(par)
    ky, Phi_y, Gamma_y = sampled_lqr(
        Ay, By, [start(v, n) for n in ["bryson_y_T", "bryson_y_L", "bryson_v_T", "bryson_v_L"]],
        start(v, "bryson_F_MT"), start(v, "alpha_y"), PERIOD)
    kb, Phi_b, Gamma_b = sampled_lqr(
        Ab, Bb, [start(v, n) for n in ["bryson_b_C", "bryson_phi_L", "bryson_v_C", "bryson_omega_L"]],
        start(v, "bryson_F_MC"), start(v, "alpha_b"), PERIOD)
    fy, fb = reported_gains(controller_fmu, m_L, l_R0, feedback_design=1, T_s=PERIOD)
    np.testing.assert_allclose(fy, ky, rtol=1e-7)
    np.testing.assert_allclose(fb, kb, rtol=1e-7)
    # Not the continuous design's (the sampled one is softer at 10 ms) ...
    fy_continuous, _ = reported_gains(controller_fmu, m_L, l_R0, feedback_design=0, T_s=PERIOD)
    assert np.abs(fy - fy_continuous).max() > 1e-3 * np.abs(fy_continuous).max()
    # ... and its sampled design loop has every eigenvalue inside e^{-alpha T_s} (the
    # time-weighted Phi, Gamma carry e^{alpha T_s}: inside the unit circle).
    for Phi, Gamma, k in [(Phi_y, Gamma_y, fy), (Phi_b, Gamma_b, fb)]:
        assert np.abs(np.linalg.eigvals(Phi - Gamma @ k[None, :])).max() < 1.0
