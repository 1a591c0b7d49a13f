"""An independent reference for the hoisting plant: the 5-DOF equations of motion
(q = [y_T, l_R, phi_R, b_C, phi_L]) derived here with sympy from the kinetic and potential
energy of the crane's geometry, the rope length a coordinate driven through the hoist drive,
not from the Rust code's M(q) = m_L J^T J + diag(...) and h = m_L J^T (J' q' + g e_z).
"""
import functools

import numpy as np
import sympy as sp

from crane_reference import NOMINAL as FIXED_ROPE
from crane_reference import lagrange_residuals

NOMINAL = dict(FIXED_ROPE, J_MH=0.01, k_GH=200.0, d_H=200.0)
PARAMS = list(NOMINAL)


@functools.lru_cache(maxsize=1)
def _lagrange():
    t = sp.symbols("t")
    p = sp.symbols(PARAMS)
    P = dict(zip(PARAMS, p))
    yT, lR, phiR, bC, phiL = (sp.Function(n)(t) for n in ("yT", "lR", "phiR", "bC", "phiL"))
    q = [yT, lR, phiR, bC, phiL]
    sL = P["s_L"]
    # The rope end hangs l_R below the trolley at the rope angle; the load's centre of
    # gravity lies b_C along and s_L below the load's axis from it.
    yL = yT + lR * sp.sin(phiR) + bC * sp.cos(phiL) + sL * sp.sin(phiL)
    zL = -lR * sp.cos(phiR) + bC * sp.sin(phiL) - sL * sp.cos(phiL)
    T = (sp.Rational(1, 2) * (P["m_T"] + P["J_MT"] * P["k_GT"] ** 2) * yT.diff(t) ** 2
         # The hoist motor turns k_GH rad per metre of rope.
         + sp.Rational(1, 2) * P["J_MH"] * (P["k_GH"] * lR.diff(t)) ** 2
         + sp.Rational(1, 2) * P["J_MC"] * P["k_GC"] ** 2 * bC.diff(t) ** 2
         + sp.Rational(1, 2) * P["m_L"] * (yL.diff(t) ** 2 + zL.diff(t) ** 2)
         + sp.Rational(1, 2) * P["J_Lx"] * phiL.diff(t) ** 2)
    V = P["m_L"] * P["g"] * zL
    _, M, h, subs, (qs, qds, _) = lagrange_residuals(T, V, q, t)
    energy = (T + V).subs(subs)
    args = (qs, qds, p)
    return (sp.lambdify(args, M, "numpy"), sp.lambdify(args, h, "numpy"), sp.lambdify(args, energy, "numpy"),
            sp.lambdify(args, zL.subs(subs), "numpy"))


def params(**overrides):
    out = dict(NOMINAL)
    out.update(overrides)
    return out


def _call(i, q, qd, par):
    return _lagrange()[i](q, qd, [par[k] for k in PARAMS])


def mass_matrix(q, qd, par):
    return np.array(_call(0, q, qd, par), dtype=float)


def bias(q, qd, par):
    return np.array(_call(1, q, qd, par), dtype=float).ravel()


def energy(q, qd, par):
    return float(_call(2, q, qd, par))


def load_height(q, par):
    return float(_call(3, q, np.zeros(5), par))


def forces(qd, par, tau_MT=0.0, tau_MH=0.0, tau_MC=0.0):
    """The generalised forces without friction: positive tau_MH lifts (shortens the rope)."""
    return np.array([par["k_GT"] * tau_MT - par["d_T"] * qd[0],
                     -par["k_GH"] * tau_MH - par["d_H"] * qd[1],
                     0.0,
                     par["k_GC"] * tau_MC - par["d_C"] * qd[3],
                     0.0])


def rhs(x, par, **torques):
    """dx/dt for x = [q, qd]."""
    q, qd = x[:5], x[5:]
    qdd = np.linalg.solve(mass_matrix(q, qd, par), forces(qd, par, **torques) - bias(q, qd, par))
    return np.concatenate([qd, qdd])


def rope_force(x, par, **torques):
    """The rope's tension: what the drum holds, J_MH k_GH^2 l_R'' + k_GH tau_MH + d_H l_R'."""
    qdd = rhs(x, par, **torques)[5:]
    return (par["J_MH"] * par["k_GH"] ** 2 * qdd[1] + par["k_GH"] * torques.get("tau_MH", 0.0)
            + par["d_H"] * x[6])
