"""The controller's flat inverse for a varying rope (controller/src/tick/feedforward/hoisting.rs,
docs/model-and-control.md section 6), checked against the Lagrange equations derived here with
sympy from the crane's geometry with the rope length l(t) a given function of time: the
relations the controller evaluates (φ_R, b_C, y_T, F_MC with the apparent gravity G = g − l̈)
must satisfy the equations linearised in φ_R, b_C, φ_L, exactly in l(t), and the constant-rope
relations (g in place of G) must not."""

import sympy as sp

t = sp.symbols("t")
m, s, J, g, eps = sp.symbols("m_L s_L J_Lx g epsilon", positive=True)
l = sp.Function("l")(t)
y_t, phi_r, b_c, phi_l = (sp.Function(n)(t) for n in ("y_T", "phi_R", "b_C", "phi_L"))


def lagrange_rows():
    """The load's share of the Lagrange equations of y_T, φ_R, b_C, φ_L (the drives' own inertia
    and damping act on y_T and b_C alone), from T and V of the geometry in section 1."""
    y_s, z_s = y_t + l * sp.sin(phi_r), -l * sp.cos(phi_r)
    y_l = y_s + b_c * sp.cos(phi_l) + s * sp.sin(phi_l)
    z_l = z_s + b_c * sp.sin(phi_l) - s * sp.cos(phi_l)
    lagrangian = m / 2 * (y_l.diff(t) ** 2 + z_l.diff(t) ** 2) + J / 2 * phi_l.diff(t) ** 2 - m * g * z_l
    return [sp.diff(lagrangian.diff(q.diff(t)), t) - lagrangian.diff(q) for q in (y_t, phi_r, b_c, phi_l)]


def linearised(expr):
    """First order in the small coordinates (y_T moves with them: it is the sum of their scales),
    exact in l(t)."""
    small = {q: eps * q for q in (y_t, phi_r, b_c, phi_l)}
    expr = expr.subs(small).doit()
    return sp.expand(sp.series(expr, eps, 0, 2).removeO().coeff(eps, 1))


def flat_relations(apparent_gravity):
    """The coordinates from the flat outputs y_L(t), φ_L(t) as the controller computes them."""
    y_l, p_l = sp.Function("y_L")(t), sp.Function("phi_Lr")(t)
    big_g = apparent_gravity
    pr = -y_l.diff(t, 2) / big_g
    bc = -s * p_l - J / (m * big_g) * p_l.diff(t, 2) - s / big_g * y_l.diff(t, 2)
    yt = y_l + (l + s) / big_g * y_l.diff(t, 2) + J / (m * big_g) * p_l.diff(t, 2)
    return {y_t: yt, phi_r: pr, b_c: bc, phi_l: p_l}, y_l, p_l


def residuals(apparent_gravity):
    rows = [linearised(r) for r in lagrange_rows()]
    relations, y_l, p_l = flat_relations(apparent_gravity)
    return [sp.simplify(r.subs(relations).doit()) for r in rows], rows, relations, y_l, p_l


def test_the_flat_relations_with_the_apparent_gravity_solve_the_varying_rope_equations():
    res, rows, relations, y_l, p_l = residuals(g - l.diff(t, 2))
    # Rows 2 and 4 (φ_R, φ_L) carry no drive force: the relations make them vanish.
    assert res[1] == 0, res[1]
    assert res[3] == 0, res[3]
    # Row 3's load share is the carriage force less its drive's inertia and damping:
    # F_MC − J_MC k_GC² b̈_C − d_C ḃ_C = m_L ÿ_L + m_L G φ_L.
    expected = m * y_l.diff(t, 2) + m * (g - l.diff(t, 2)) * p_l
    assert sp.simplify(res[2] - expected) == 0, sp.simplify(res[2] - expected)
    # Row 1's: F_MT − (m_T + J_MT k_GT²) ÿ_T − d_T ẏ_T = m_L ÿ_L.
    assert sp.simplify(res[0] - m * y_l.diff(t, 2)) == 0


def test_the_rope_coriolis_term_is_in_the_equations_and_the_constant_rope_relations_miss_it():
    rows = [linearised(r) for r in lagrange_rows()]
    # 2 m_L l l̇ φ̇_R in the rope row: the term the constant-rope design models lack.
    coriolis = rows[1].coeff(phi_r.diff(t)).coeff(l.diff(t))
    assert sp.simplify(coriolis - 2 * m * l) == 0, coriolis
    res, *_ = residuals(g)
    assert sp.simplify(res[1]) != 0
