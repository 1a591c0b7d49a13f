"""An independent reference for the crane plant: the equations of motion derived here with
sympy from the kinetic and potential energy of the crane's geometry (docs/model-and-control.md, section 1), not
from the Rust code's hand-written M(q) and h(q, q'), and the paper's linear matrices (2)-(5).
"""
import functools

import numpy as np
import sympy as sp

NOMINAL = dict(m_T=1500.0, J_MT=0.02, k_GT=150.0, J_MC=0.002, k_GC=628.0, m_L=930.0,
               J_Lx=250.0, s_L=0.6, l_R0=4.85, d_T=500.0, d_C=1000.0, g=9.81)
PARAMS = list(NOMINAL)


@functools.lru_cache(maxsize=1)
def _lagrange():
    eqs, M, h, energy, args = _symbolic()
    return (sp.lambdify(args, M, "numpy"), sp.lambdify(args, h, "numpy"), sp.lambdify(args, energy, "numpy"))


@functools.lru_cache(maxsize=1)
def _symbolic():
    """Lagrange's equations as residuals M(q) q'' + h(q, q') in the symbols q0:4, qd0:4, qdd0:4."""
    t = sp.symbols("t")
    p = sp.symbols(PARAMS)
    P = dict(zip(PARAMS, p))
    yT, phiR, bC, phiL = (sp.Function(n)(t) for n in ("yT", "phiR", "bC", "phiL"))
    q = [yT, phiR, bC, phiL]
    l, sL = P["l_R0"], P["s_L"]
    yS = yT + l * sp.sin(phiR)
    zS = -l * sp.cos(phiR)
    yL = yS + bC * sp.cos(phiL) + sL * sp.sin(phiL)
    zL = zS + bC * sp.sin(phiL) - sL * sp.cos(phiL)
    T = (sp.Rational(1, 2) * (P["m_T"] + P["J_MT"] * P["k_GT"] ** 2) * yT.diff(t) ** 2
         + sp.Rational(1, 2) * P["J_MC"] * P["k_GC"] ** 2 * bC.diff(t) ** 2
         + sp.Rational(1, 2) * P["m_L"] * (yL.diff(t) ** 2 + zL.diff(t) ** 2)
         + sp.Rational(1, 2) * P["J_Lx"] * phiL.diff(t) ** 2)
    V = P["m_L"] * P["g"] * zL
    eqs, M, h, subs, (qs, qds, _) = lagrange_residuals(T, V, q, t, sp.simplify)
    return eqs, M, h, (T + V).subs(subs), (qs, qds, p)


def lagrange_residuals(T, V, q, t, tidy=sp.expand):
    """Lagrange's equations d/dt dL/dq' - dL/dq of L = T - V for the coordinates q(t), with the
    functions replaced by the plain symbols q0.., qd0.., qdd0..: the residuals, M (the
    coefficients of q''), h (the rest, passed through `tidy`), the substitution and the symbols."""
    n = len(q)
    L = T - V
    eqs = [sp.diff(L.diff(qi.diff(t)), t) - L.diff(qi) for qi in q]
    qs, qds, qdds = sp.symbols(f"q0:{n}"), sp.symbols(f"qd0:{n}"), sp.symbols(f"qdd0:{n}")
    # The second derivatives first, so that the first derivatives inside them stay whole.
    subs = {qi.diff(t, 2): qdds[i] for i, qi in enumerate(q)}
    subs.update({qi.diff(t): qds[i] for i, qi in enumerate(q)})
    subs.update({qi: qs[i] for i, qi in enumerate(q)})
    eqs = [sp.expand(e.subs(subs)) for e in eqs]
    M = sp.Matrix(n, n, lambda i, j: eqs[i].coeff(qdds[j]))
    h = sp.Matrix([tidy(eqs[i] - sum(M[i, j] * qdds[j] for j in range(n))) for i in range(n)])
    return eqs, M, h, subs, (qs, qds, qdds)


@functools.lru_cache(maxsize=1)
def _residual_jacobian():
    """sympy's Jacobian of the residuals r = M(q) q'' + h(q, q') by [q, q'], as a function of
    (q, q', q'', parameters)."""
    eqs, _, _, _, (qs, qds, p) = _symbolic()
    qdds = sp.symbols("qdd0:4")
    r = sp.Matrix(eqs)
    return sp.lambdify((qs, qds, qdds, p), r.jacobian(list(qs) + list(qds)), "numpy")


def rhs_jacobian(x, par, F_MT=0.0, F_MC=0.0):
    """The Jacobian of `rhs`: A = d(dx/dt)/dx (8x8) and B = d(dx/dt)/d[F_MT, F_MC] (8x2), from
    M dq''/dxi = df/dxi - dr/dxi at the current q'' (no friction: the viscous damping only)."""
    q, qd = x[:4], x[4:]
    qdd = rhs(x, par, F_MT, F_MC)[4:]
    values = [par[k] for k in PARAMS]
    M = mass_matrix(q, qd, par)
    df = np.zeros((4, 8))
    df[0, 4], df[2, 6] = -par["d_T"], -par["d_C"]
    dr = np.array(_residual_jacobian()(q, qd, qdd, values), dtype=float)
    A = np.zeros((8, 8))
    A[:4, 4:] = np.eye(4)
    A[4:, :] = np.linalg.solve(M, df - dr)
    B = np.zeros((8, 2))
    B[4:, :] = np.linalg.solve(M, np.array([[1, 0], [0, 0], [0, 1], [0, 0]], dtype=float))
    return A, B


def params(**overrides):
    out = dict(NOMINAL)
    out.update(overrides)
    return out


def mass_matrix(q, qd, par):
    return np.array(_lagrange()[0](q, qd, [par[k] for k in PARAMS]), dtype=float)


def bias(q, qd, par):
    return np.array(_lagrange()[1](q, qd, [par[k] for k in PARAMS]), dtype=float).ravel()


def energy(q, qd, par):
    return float(_lagrange()[2](q, qd, [par[k] for k in PARAMS]))


def rhs(x, par, F_MT=0.0, F_MC=0.0):
    """dx/dt for x = [q, qd] with viscous damping and drive forces, no friction."""
    q, qd = x[:4], x[4:]
    f = np.array([F_MT - par["d_T"] * qd[0], 0.0, F_MC - par["d_C"] * qd[2], 0.0])
    qdd = np.linalg.solve(mass_matrix(q, qd, par), f - bias(q, qd, par))
    return np.concatenate([qd, qdd])


def paper_linear(par):
    """M, D, K, F_u of the paper's (2)-(5)."""
    m, l, s, g = par["m_L"], par["l_R0"], par["s_L"], par["g"]
    m11 = par["m_T"] + par["J_MT"] * par["k_GT"] ** 2 + m
    M = np.array([[m11, m * l, m, m * s],
                  [m * l, m * l * l, m * l, m * l * s],
                  [m, m * l, m + par["J_MC"] * par["k_GC"] ** 2, m * s],
                  [m * s, m * l * s, m * s, m * s * s + par["J_Lx"]]])
    D = np.diag([par["d_T"], 0.0, par["d_C"], 0.0])
    K = np.array([[0, 0, 0, 0], [0, m * l * g, 0, 0], [0, 0, 0, m * g], [0, 0, m * g, m * s * g]], dtype=float)
    Fu = np.array([[1, 0], [0, 0], [0, 1], [0, 0]], dtype=float)
    return M, D, K, Fu


def paper_state_space(par):
    M, D, K, Fu = paper_linear(par)
    Minv = np.linalg.inv(M)
    A = np.block([[np.zeros((4, 4)), np.eye(4)], [-Minv @ K, -Minv @ D]])
    B = np.vstack([np.zeros((4, 2)), Minv @ Fu])
    return A, B


def design_models(par):
    """The paper's decentralised design models, in the controller's feedback states:
    y-axis (8)-(11) in x_y = [y_T, y_L, y_T', y_L'] with y_L = y_T + (l_R0 + s_L) phi_R,
    b-axis (13)-(14) in x_b = [b_C, phi_L, b_C', phi_L']."""
    M, D, K, Fu = paper_linear(par)

    def reduce(J, f):
        Mq, Dq, Kq = J.T @ M @ J, J.T @ D @ J, J.T @ K @ J
        A = np.block([[np.zeros((2, 2)), np.eye(2)], [-np.linalg.solve(Mq, Kq), -np.linalg.solve(Mq, Dq)]])
        B = np.concatenate([np.zeros(2), np.linalg.solve(Mq, J.T @ f)])
        return A, B

    Ay, By = reduce(np.array([[1, 0], [0, 1], [0, 0], [0, 1.0]]), Fu[:, 0])
    T2 = np.array([[1, 0], [1, par["l_R0"] + par["s_L"]]])
    T = np.block([[T2, np.zeros((2, 2))], [np.zeros((2, 2)), T2]])
    Ay, By = T @ Ay @ np.linalg.inv(T), T @ By
    Ab, Bb = reduce(np.array([[0, 0], [0, 0], [1, 0], [0, 1.0]]), Fu[:, 1])
    return (Ay, By), (Ab, Bb)


def full_feedback(par, k_y, k_b):
    """K_FB of (23): both decentralised laws on the full state [q, q']."""
    lever = par["l_R0"] + par["s_L"]
    K = np.zeros((2, 8))
    K[0, 0], K[0, 1], K[0, 4], K[0, 5] = k_y[0] + k_y[1], k_y[1] * lever, k_y[2] + k_y[3], k_y[3] * lever
    K[1, 2], K[1, 3], K[1, 6], K[1, 7] = k_b
    return K
