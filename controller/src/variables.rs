//! The CraneController interface, declared once. Value references are positions here.

use fmu::{EnumerationItem, EnumerationType, Variable};

/// The declared type of `feedforward`; the values are those of `feedforward::Mode`.
pub const FEEDFORWARD_TYPE: EnumerationType = EnumerationType {
    name: "Feedforward",
    description: "Linear feedforward u_LF: the flat inverse of the linear model from the references",
    items: &[
        EnumerationItem {
            name: "none",
            value: 0,
            description: "No model feedforward: the feedback alone tracks the static reference state",
        },
        EnumerationItem {
            name: "decentralised",
            value: 1,
            description: "Each axis from its own reference only (seed Fig. 7)",
        },
        EnumerationItem {
            name: "central",
            value: 2,
            description: "Both references in both axes, compensating the coupling (seed Fig. 8)",
        },
    ],
};

fmu::variables! {
    pub VARIABLES;

    // Inputs: the plant's measurements, by the plant's output names.
    Y_T = Variable::real("y_T", "m", "Measured trolley position").input(0.0).range(-1e4, 1e4);
    PHI_R = Variable::real("phi_R", "rad", "Measured rope angle").input(0.0).range(-1.5, 1.5);
    B_C = Variable::real("b_C", "m", "Measured carriage displacement").input(0.0).range(-10.0, 10.0);
    PHI_L = Variable::real("phi_L", "rad", "Measured load angle").input(0.0).range(-1.5, 1.5);
    V_T = Variable::real("v_T", "m/s", "Measured trolley velocity").input(0.0).range(-100.0, 100.0);
    OMEGA_R = Variable::real("omega_R", "rad/s", "Measured rope angular velocity").input(0.0).range(-100.0, 100.0);
    V_C = Variable::real("v_C", "m/s", "Measured carriage velocity").input(0.0).range(-100.0, 100.0);
    OMEGA_L = Variable::real("omega_L", "rad/s", "Measured load angular velocity").input(0.0).range(-100.0, 100.0);
    // Scheduling inputs p = [l_R0, m_L] (measured).
    M_L = Variable::real("m_L", "kg", "Measured load mass (gain scheduling)").input(930.0).range(1.0, 1e5);
    L_R0 = Variable::real("l_R0", "m", "Measured rope length (gain scheduling)").input(4.85).range(0.1, 100.0);
    // Targets: a change starts a degree-9 transition from the current reference.
    Y_L_TARGET = Variable::real("y_L_target", "m", "Target load position; a change starts a transition").input(0.0).range(-1e4, 1e4);
    PHI_L_TARGET = Variable::real("phi_L_target", "rad", "Target load angle; a change starts a transition").input(0.0).range(-0.5, 0.5);

    // Outputs.
    // Saturated at ±tau_M*_max; the declared range is that of the largest admissible limit.
    TAU_MT = Variable::real("tau_MT", "N.m", "Trolley motor torque u_T/k_GT, saturated at ±tau_MT_max").output().range(-1e4, 1e4).initially_from_parameters();
    TAU_MC = Variable::real("tau_MC", "N.m", "Carriage motor torque u_C/k_GC, saturated at ±tau_MC_max").output().range(-1e4, 1e4).initially_from_parameters();
    Y_L_REF = Variable::real("y_L_ref", "m", "Reference load position").output();
    PHI_L_REF = Variable::real("phi_L_ref", "rad", "Reference load angle").output();
    Y_T_REF = Variable::real("y_T_ref", "m", "Reference trolley position from the flat inverse").output();
    B_C_REF = Variable::real("b_C_ref", "m", "Reference carriage displacement from the flat inverse").output();
    K_Y1 = Variable::real("k_y[1]", "N/m", "Scheduled y-axis gain on y_T (u_FB = -k_y'(x_y - x_y,ref), x_y = [y_T, y_L, v_T, v_L])").output();
    K_Y2 = Variable::real("k_y[2]", "N/m", "Scheduled y-axis gain on y_L = y_T + (l_R0 + s_L) phi_R").output();
    K_Y3 = Variable::real("k_y[3]", "N.s/m", "Scheduled y-axis gain on dy_T/dt").output();
    K_Y4 = Variable::real("k_y[4]", "N.s/m", "Scheduled y-axis gain on dy_L/dt").output();
    K_B1 = Variable::real("k_b[1]", "N/m", "Scheduled b-axis gain on b_C (x_b = [b_C, phi_L, v_C, omega_L])").output();
    K_B2 = Variable::real("k_b[2]", "N/rad", "Scheduled b-axis gain on phi_L").output();
    K_B3 = Variable::real("k_b[3]", "N.s/m", "Scheduled b-axis gain on db_C/dt").output();
    K_B4 = Variable::real("k_b[4]", "N.s/rad", "Scheduled b-axis gain on dphi_L/dt").output();
    F_FT_HAT = Variable::real("F_FT_hat", "N", "Observer estimate of the trolley friction not covered by the friction feedforward").output().initially_from_parameters();
    F_FC_HAT = Variable::real("F_FC_hat", "N", "Observer estimate of the carriage friction not covered by the friction feedforward").output().initially_from_parameters();
    SATURATED_T = Variable::boolean("saturated_T", "The trolley torque was limited in the last tick").output().initially_from_parameters();
    SATURATED_C = Variable::boolean("saturated_C", "The carriage torque was limited in the last tick").output().initially_from_parameters();
    SCHEDULE_CLAMPED = Variable::boolean("schedule_clamped", "m_L or l_R0 lies outside the gain table and was clamped").output();

    // The controller's model (same symbols and nominal values as the plant).
    M_T = Variable::real("m_T", "kg", "Trolley mass with hoist").parameter(1500.0).range(1.0, 1e6);
    J_MT = Variable::real("J_MT", "kg.m2", "Moment of inertia of the trolley drive").parameter(0.02).range(0.0, 1e3);
    K_GT = Variable::real("k_GT", "rad/m", "Gear transmission ratio of the trolley drive").parameter(150.0).range(1e-3, 1e5);
    J_MC = Variable::real("J_MC", "kg.m2", "Moment of inertia of the carriage drive").parameter(0.002).range(0.0, 1e3);
    K_GC = Variable::real("k_GC", "rad/m", "Gear transmission ratio of the carriage drive").parameter(628.0).range(1e-3, 1e5);
    J_LX = Variable::real("J_Lx", "kg.m2", "Moment of inertia of the load about its centre of gravity").parameter(250.0).range(0.0, 1e6);
    S_L = Variable::real("s_L", "m", "Offset of the load's centre of gravity below the rope end").parameter(0.6).range(0.0, 10.0);
    D_T = Variable::real("d_T", "N.s/m", "Viscous damping of the trolley drive").parameter(500.0).range(0.0, 1e6);
    D_C = Variable::real("d_C", "N.s/m", "Viscous damping of the carriage drive").parameter(1000.0).range(0.0, 1e6);
    G = Variable::real("g", "m/s2", "Gravitational acceleration").parameter(9.81).range(0.1, 100.0);

    // The controller's friction model (for the nonlinear feedforward).
    F_COULOMB_T = Variable::real("F_coulomb_T", "N", "Friction model: Coulomb friction of the trolley drive").parameter(250.0).range(0.0, 1e5);
    F_STATIC_T = Variable::real("F_static_T", "N", "Friction model: static friction of the trolley drive").parameter(350.0).range(0.0, 1e5);
    V_STRIBECK_T = Variable::real("v_stribeck_T", "m/s", "Friction model: Stribeck velocity of the trolley drive").parameter(0.02).range(1e-6, 10.0);
    F_COULOMB_C = Variable::real("F_coulomb_C", "N", "Friction model: Coulomb friction of the carriage drive").parameter(150.0).range(0.0, 1e5);
    F_STATIC_C = Variable::real("F_static_C", "N", "Friction model: static friction of the carriage drive").parameter(250.0).range(0.0, 1e5);
    V_STRIBECK_C = Variable::real("v_stribeck_C", "m/s", "Friction model: Stribeck velocity of the carriage drive").parameter(0.005).range(1e-6, 10.0);
    V_FRICTION_REG = Variable::real("v_friction_reg", "m/s", "Friction model: regularisation velocity of the sign (tanh)").parameter(0.001).range(1e-6, 1.0);

    // Structure switches.
    FEEDFORWARD = Variable::enumeration("feedforward", &FEEDFORWARD_TYPE, "Linear feedforward: none, decentralised or central").parameter(2.0);
    FRICTION_FEEDFORWARD = Variable::boolean("friction_feedforward", "Nonlinear friction feedforward at the reference velocities").parameter(1.0);
    OBSERVER = Variable::boolean("observer", "Disturbance observers and their compensation u_DC").parameter(1.0);
    // Beyond the paper (all false: the paper's scheme, bit for bit).
    FRICTION_AWARE_OBSERVER = Variable::boolean("friction_aware_observer", "The observers take the friction model at the measured velocity as known and estimate only its error (false: all friction beyond the feedforward, as the paper; true keeps the friction's slope in the loop at rest: no hunting)").parameter(1.0);
    EXACT_STATIC_FEEDFORWARD = Variable::boolean("exact_static_feedforward", "Static feedforward from the nonlinear model: b_C = -s_L tan(phi_L), F_MC = m_L g sin(phi_L) (false: the linear -s_L phi_L, m_L g phi_L of the paper)").parameter(1.0);
    LOAD_MOMENT_OBSERVER = Variable::boolean("load_moment_observer", "The b-axis observer also estimates the load's moment error and moves the b_C reference to where the load rests at phi_L,ref (false: the paper's force observer only)").parameter(1.0);

    // Feedback design: prescribed stability and Bryson maxima (weights 1/max^2).
    ALPHA_Y = Variable::real("alpha_y", "1/s", "Prescribed stability of the y-axis design model (poles left of -alpha_y)").parameter(0.5).range(0.0, 100.0);
    ALPHA_B = Variable::real("alpha_b", "1/s", "Prescribed stability of the b-axis design model (poles left of -alpha_b)").parameter(0.5).range(0.0, 100.0);
    ALPHA_0 = Variable::real("alpha_0", "1/s", "Observer error pole at -alpha_0").parameter(5.0).range(1e-3, 1e3);
    BRYSON_Y_T = Variable::real("bryson_y_T", "m", "y-axis weight: largest acceptable y_T error").parameter(0.751).range(1e-6, 1e6);
    BRYSON_Y_L = Variable::real("bryson_y_L", "m", "y-axis weight: largest acceptable y_L error").parameter(1.205).range(1e-6, 1e6);
    BRYSON_V_T = Variable::real("bryson_v_T", "m/s", "y-axis weight: largest acceptable trolley velocity error").parameter(1.104).range(1e-6, 1e6);
    BRYSON_V_L = Variable::real("bryson_v_L", "m/s", "y-axis weight: largest acceptable load velocity error").parameter(0.415).range(1e-6, 1e6);
    BRYSON_F_MT = Variable::real("bryson_F_MT", "N", "y-axis weight: largest acceptable feedback force").parameter(3000.0).range(1e-3, 1e9);
    BRYSON_B_C = Variable::real("bryson_b_C", "m", "b-axis weight: largest acceptable b_C error").parameter(0.0618).range(1e-6, 1e6);
    BRYSON_PHI_L = Variable::real("bryson_phi_L", "rad", "b-axis weight: largest acceptable phi_L error").parameter(0.7118).range(1e-6, 1e6);
    BRYSON_V_C = Variable::real("bryson_v_C", "m/s", "b-axis weight: largest acceptable carriage velocity error").parameter(0.0401).range(1e-6, 1e6);
    BRYSON_OMEGA_L = Variable::real("bryson_omega_L", "rad/s", "b-axis weight: largest acceptable load angular velocity error").parameter(9.2184).range(1e-6, 1e6);
    BRYSON_F_MC = Variable::real("bryson_F_MC", "N", "b-axis weight: largest acceptable feedback force").parameter(4309.0).range(1e-3, 1e9);

    // Gain schedule grid and certificate.
    M_L_MIN = Variable::real("m_L_min", "kg", "Gain table: smallest load mass").parameter(400.0).range(1.0, 1e5);
    M_L_MAX = Variable::real("m_L_max", "kg", "Gain table: largest load mass").parameter(2000.0).range(1.0, 1e5);
    M_L_POINTS = Variable::integer("m_L_points", "Gain table: number of load masses").parameter(9.0).range(2.0, 200.0);
    L_R0_MIN = Variable::real("l_R0_min", "m", "Gain table: shortest rope").parameter(2.0).range(0.1, 100.0);
    L_R0_MAX = Variable::real("l_R0_max", "m", "Gain table: longest rope").parameter(8.0).range(0.1, 100.0);
    L_R0_POINTS = Variable::integer("l_R0_points", "Gain table: number of rope lengths").parameter(7.0).range(2.0, 200.0);
    CERTIFICATE_MARGIN = Variable::real("certificate_margin", "1/s", "Every full closed-loop pole of the schedule must lie left of -certificate_margin").parameter(0.0).range(0.0, 100.0);

    // Actuators, sampling, trajectories.
    TAU_MT_MAX = Variable::real("tau_MT_max", "N.m", "Trolley torque limit (the output tau_MT is in ±tau_MT_max)").parameter(20.0).range(1e-6, 1e4);
    TAU_MC_MAX = Variable::real("tau_MC_max", "N.m", "Carriage torque limit (the output tau_MC is in ±tau_MC_max)").parameter(5.0).range(1e-6, 1e4);
    T_S = Variable::real("T_s", "s", "Controller sampling period; fmi2DoStep runs the ticks k*T_s inside the step").parameter(1e-3).range(1e-5, 0.1);
    TRANSITION_TIME_Y = Variable::real("transition_time_y", "s", "Duration of a y_L transition (at least; limits may lengthen it)").parameter(8.0).range(0.01, 1e4);
    TRANSITION_TIME_PHI = Variable::real("transition_time_phi", "s", "Duration of a phi_L transition (at least; limits may lengthen it)").parameter(4.0).range(0.01, 1e4);
    V_MAX_Y = Variable::real("v_max_y", "m/s", "Peak load speed of a y_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);
    A_MAX_Y = Variable::real("a_max_y", "m/s2", "Peak load acceleration of a y_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);
    OMEGA_MAX_PHI = Variable::real("omega_max_phi", "rad/s", "Peak load angular speed of a phi_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);
    DOMEGA_MAX_PHI = Variable::real("domega_max_phi", "rad/s2", "Peak load angular acceleration of a phi_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::feedforward::Mode;

    #[test]
    fn feedforward_items_are_the_modes() {
        let expect = [("none", Mode::None), ("decentralised", Mode::Decentralised), ("central", Mode::Central)];
        assert_eq!(FEEDFORWARD_TYPE.items.len(), expect.len());
        for (item, (name, mode)) in FEEDFORWARD_TYPE.items.iter().zip(expect) {
            assert_eq!(item.name, name);
            assert_eq!(Mode::from_integer(item.value), Some(mode));
        }
        let v = &VARIABLES[FEEDFORWARD as usize];
        assert_eq!((v.min, v.max, v.start), (Some(0.0), Some(2.0), Some(2.0)));
    }

    #[test]
    fn torque_outputs_declare_the_range_of_every_admissible_limit() {
        for (out, limit) in [(TAU_MT, TAU_MT_MAX), (TAU_MC, TAU_MC_MAX)] {
            let (o, l) = (&VARIABLES[out as usize], &VARIABLES[limit as usize]);
            assert_eq!(o.max, l.max, "{}", o.name);
            assert_eq!(o.min, l.max.map(|m| -m), "{}", o.name);
        }
    }
}
