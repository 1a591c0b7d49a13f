//! The CraneController interface, declared once. The measurements and the model parameters
//! it shares with the plant come from `crane_interface`. Value references are published: a
//! new variable goes at the end (or takes a free number); `tests/tests/value_references.rs`
//! pins the published ones.

use crane_interface::{DriveFriction, Mechanics, LOAD_MASS, ROPE_LENGTH};
use fmu::decl::*;
use fmu::{EnumerationItem, EnumerationType};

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
            description: "Each axis from its own reference only (the paper's Fig. 7)",
        },
        EnumerationItem {
            name: "central",
            value: 2,
            description: "Both references in both axes, compensating the coupling (the paper's Fig. 8)",
        },
    ],
};

/// The declared type of `velocity_source`; the values are those of
/// `velocity_estimator::VelocitySource`.
pub const VELOCITY_SOURCE_TYPE: EnumerationType = EnumerationType {
    name: "VelocitySource",
    description: "Where the law takes the velocities from: the velocity inputs or an estimator on the position and angle encoders",
    items: &[
        EnumerationItem { name: "measured", value: 0, description: "The velocity inputs v_T, omega_R, v_C, omega_L" },
        EnumerationItem {
            name: "estimated",
            value: 1,
            description: "A steady-state Kalman filter on the full linear model from the position and angle inputs alone (the velocity inputs are ignored)",
        },
    ],
};

/// The declared type of `design`; the values are those of `coupled::Scheme`.
pub const DESIGN_TYPE: EnumerationType = EnumerationType {
    name: "Design",
    description: "Feedback design: the paper's per-axis LQR or one coupled LQR on the full linear model",
    items: &[
        EnumerationItem {
            name: "paper",
            value: 0,
            description:
                "Decentralised time-weighted LQR per axis on the reduced design models (the paper's section 4)",
        },
        EnumerationItem {
            name: "coupled",
            value: 1,
            description: "One time-weighted LQR on the full linear 8-state model (1)-(5) with both drive forces",
        },
    ],
};

/// The declared type of `feedback_design`; the values are those of `config::FeedbackDesign`.
pub const FEEDBACK_DESIGN_TYPE: EnumerationType = EnumerationType {
    name: "FeedbackDesign",
    description: "How the feedback is designed for the loop sampled at T_s",
    items: &[
        EnumerationItem {
            name: "continuous",
            value: 0,
            description: "The time-weighted LQR in continuous time, then sampled (the paper's way); its loop is certified only where T_s is short against the feedback",
        },
        EnumerationItem {
            name: "discrete",
            value: 1,
            description: "The time-weighted LQR of the plant sampled at T_s (zero-order hold, the same Bryson weights over each period, discrete-time Riccati equation)",
        },
        EnumerationItem {
            name: "auto",
            value: 2,
            description: "The continuous design where its whole-loop certificate holds, else the discrete one",
        },
    ],
};

fmu::variables! {
    pub VARIABLES;

    // Inputs: the plant's measurements, by the plant's output names.
    MEASUREMENTS: [Real; 8] = crane_interface::inputs(&crane_interface::MEASUREMENTS);
    // Scheduling inputs p = [l_R0, m_L] (measured).
    // From 0: a dead load cell reads 0, and the supervision must see it to react (an input
    // outside its declared range is refused by fmi2SetReal before the law could).
    M_L: Real = LOAD_MASS.input("Measured load mass (gain scheduling); 0 (a dead load cell) and any value outside the gain table by more than a factor of 2 is a load-mass fault: the gains stay at the last trusted mass").range(0.0, LOAD_MASS.max);
    L_R0: Real = ROPE_LENGTH.input("Measured rope length (gain scheduling)");
    // Targets: a change starts a degree-9 transition from the current reference.
    Y_L_TARGET: Real = real("y_L_target", "m", "Target load position; a change starts a transition").input(0.0).range(-1e4, 1e4);
    PHI_L_TARGET: Real = real("phi_L_target", "rad", "Target load angle; a change starts a transition").input(0.0).range(-0.5, 0.5);

    // Outputs.
    // Saturated at ±tau_M*_max; the declared range is that of the largest admissible limit.
    TAU_MT: Real = real("tau_MT", "N.m", "Trolley motor torque u_T/k_GT, saturated at ±tau_MT_max").output().range(-1e4, 1e4).initially_from_parameters();
    TAU_MC: Real = real("tau_MC", "N.m", "Carriage motor torque u_C/k_GC, saturated at ±tau_MC_max").output().range(-1e4, 1e4).initially_from_parameters();
    Y_L_REF: Real = real("y_L_ref", "m", "Reference load position").output();
    PHI_L_REF: Real = real("phi_L_ref", "rad", "Reference load angle").output();
    Y_T_REF: Real = real("y_T_ref", "m", "Reference trolley position from the flat inverse").output();
    B_C_REF: Real = real("b_C_ref", "m", "Reference carriage displacement from the flat inverse").output();
    K_Y1: Real = real("k_y[1]", "N/m", "design = paper: scheduled y-axis gain on y_T (u_FB = -k_y'(x_y - x_y,ref), x_y = [y_T, y_L, v_T, v_L]); 0 with design = coupled, whose gains are k_c and k_ci").output();
    K_Y2: Real = real("k_y[2]", "N/m", "Scheduled y-axis gain on y_L = y_T + (l_R0 + s_L) phi_R").output();
    K_Y3: Real = real("k_y[3]", "N.s/m", "Scheduled y-axis gain on dy_T/dt").output();
    K_Y4: Real = real("k_y[4]", "N.s/m", "Scheduled y-axis gain on dy_L/dt").output();
    K_B1: Real = real("k_b[1]", "N/m", "design = paper: scheduled b-axis gain on b_C (x_b = [b_C, phi_L, v_C, omega_L]); 0 with design = coupled, whose gains are k_c and k_ci").output();
    K_B2: Real = real("k_b[2]", "N/rad", "Scheduled b-axis gain on phi_L").output();
    K_B3: Real = real("k_b[3]", "N.s/m", "Scheduled b-axis gain on db_C/dt").output();
    K_B4: Real = real("k_b[4]", "N.s/rad", "Scheduled b-axis gain on dphi_L/dt").output();
    F_FT_HAT: Real = real("F_FT_hat", "N", "Observer estimate of the trolley friction not covered by the friction feedforward").output().initially_from_parameters();
    F_FC_HAT: Real = real("F_FC_hat", "N", "Observer estimate of the carriage friction not covered by the friction feedforward").output().initially_from_parameters();
    SATURATED_T: Boolean = boolean("saturated_T", "The trolley torque was limited in the last tick").output().initially_from_parameters();
    SATURATED_C: Boolean = boolean("saturated_C", "The carriage torque was limited in the last tick").output().initially_from_parameters();
    SCHEDULE_CLAMPED: Boolean = boolean("schedule_clamped", "m_L or l_R0 lies outside the gain table and was clamped").output();

    // The controller's model: the plant's parameters (crane_interface), its own values.
    MECHANICS: [Real; 10] = Mechanics::declarations();

    // The controller's friction model (for the nonlinear feedforward).
    FRICTION: [Real; 7] = DriveFriction::declarations();

    // Structure switches.
    FEEDFORWARD: Enumeration = enumeration("feedforward", &FEEDFORWARD_TYPE, "Linear feedforward: none, decentralised or central").parameter(2);
    FRICTION_FEEDFORWARD: Boolean = boolean("friction_feedforward", "Nonlinear friction feedforward at the reference velocities").parameter(true);
    OBSERVER: Boolean = boolean("observer", "Disturbance observers and their compensation u_DC").parameter(true);

    // Feedback design: prescribed stability and Bryson maxima (weights 1/max^2).
    ALPHA_Y: Real = real("alpha_y", "1/s", "Prescribed stability of the y-axis design model (poles left of -alpha_y)").parameter(0.5).range(0.0, 100.0);
    ALPHA_B: Real = real("alpha_b", "1/s", "Prescribed stability of the b-axis design model (poles left of -alpha_b)").parameter(0.5).range(0.0, 100.0);
    ALPHA_0: Real = real("alpha_0", "1/s", "Observer error pole at -alpha_0").parameter(5.0).range(1e-3, 1e3);
    BRYSON_Y_T: Real = real("bryson_y_T", "m", "y-axis weight: largest acceptable y_T error").parameter(0.751).range(1e-6, 1e6);
    BRYSON_Y_L: Real = real("bryson_y_L", "m", "y-axis weight: largest acceptable y_L error").parameter(1.205).range(1e-6, 1e6);
    BRYSON_V_T: Real = real("bryson_v_T", "m/s", "y-axis weight: largest acceptable trolley velocity error").parameter(1.104).range(1e-6, 1e6);
    BRYSON_V_L: Real = real("bryson_v_L", "m/s", "y-axis weight: largest acceptable load velocity error").parameter(0.415).range(1e-6, 1e6);
    BRYSON_F_MT: Real = real("bryson_F_MT", "N", "y-axis weight: largest acceptable feedback force").parameter(3000.0).range(1e-3, 1e9);
    BRYSON_B_C: Real = real("bryson_b_C", "m", "b-axis weight: largest acceptable b_C error").parameter(0.0618).range(1e-6, 1e6);
    BRYSON_PHI_L: Real = real("bryson_phi_L", "rad", "b-axis weight: largest acceptable phi_L error").parameter(0.7118).range(1e-6, 1e6);
    BRYSON_V_C: Real = real("bryson_v_C", "m/s", "b-axis weight: largest acceptable carriage velocity error").parameter(0.0401).range(1e-6, 1e6);
    BRYSON_OMEGA_L: Real = real("bryson_omega_L", "rad/s", "b-axis weight: largest acceptable load angular velocity error").parameter(9.2184).range(1e-6, 1e6);
    BRYSON_F_MC: Real = real("bryson_F_MC", "N", "b-axis weight: largest acceptable feedback force").parameter(4309.0).range(1e-3, 1e9);

    // Gain schedule grid and certificate.
    M_L_MIN: Real = real("m_L_min", "kg", "Gain table: smallest load mass").parameter(400.0).range(1.0, 1e5);
    M_L_MAX: Real = real("m_L_max", "kg", "Gain table: largest load mass").parameter(2000.0).range(1.0, 1e5);
    M_L_POINTS: Integer = integer("m_L_points", "Gain table: number of load masses").parameter(9).range(2, 200);
    L_R0_MIN: Real = real("l_R0_min", "m", "Gain table: shortest rope").parameter(2.0).range(0.1, 100.0);
    L_R0_MAX: Real = real("l_R0_max", "m", "Gain table: longest rope").parameter(8.0).range(0.1, 100.0);
    L_R0_POINTS: Integer = integer("l_R0_points", "Gain table: number of rope lengths").parameter(7).range(2, 200);
    CERTIFICATE_MARGIN: Real = real("certificate_margin", "1/s", "Every full closed-loop pole of the schedule must lie left of -certificate_margin").parameter(0.0).range(0.0, 100.0);

    // Actuators, sampling, trajectories.
    TAU_MT_MAX: Real = real("tau_MT_max", "N.m", "Trolley torque limit (the output tau_MT is in ±tau_MT_max)").parameter(20.0).range(1e-6, 1e4);
    TAU_MC_MAX: Real = real("tau_MC_max", "N.m", "Carriage torque limit (the output tau_MC is in ±tau_MC_max)").parameter(5.0).range(1e-6, 1e4);
    T_S: Real = real("T_s", "s", "Controller sampling period; fmi2DoStep runs the ticks k*T_s inside the step").parameter(1e-3).range(1e-5, 0.1);
    TRANSITION_TIME_Y: Real = real("transition_time_y", "s", "Duration of a y_L transition (at least; limits may lengthen it)").parameter(8.0).range(0.01, 1e4);
    TRANSITION_TIME_PHI: Real = real("transition_time_phi", "s", "Duration of a phi_L transition (at least; limits may lengthen it)").parameter(4.0).range(0.01, 1e4);
    V_MAX_Y: Real = real("v_max_y", "m/s", "Peak load speed of a y_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);
    A_MAX_Y: Real = real("a_max_y", "m/s2", "Peak load acceleration of a y_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);
    OMEGA_MAX_PHI: Real = real("omega_max_phi", "rad/s", "Peak load angular speed of a phi_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);
    DOMEGA_MAX_PHI: Real = real("domega_max_phi", "rad/s2", "Peak load angular acceleration of a phi_L transition (0 = no limit)").parameter(0.0).range(0.0, 100.0);

    // Beyond the paper (all false: the paper's scheme, bit for bit).
    FRICTION_AWARE_OBSERVER: Boolean = boolean("friction_aware_observer", "The observers take the friction model at the measured velocity as known and estimate only its error (false: all friction beyond the feedforward, as the paper; true keeps the friction's slope in the loop at rest: no hunting)").parameter(true);
    EXACT_STATIC_FEEDFORWARD: Boolean = boolean("exact_static_feedforward", "Static feedforward from the nonlinear model: b_C = -s_L tan(phi_L), F_MC = m_L g sin(phi_L) (false: the linear -s_L phi_L, m_L g phi_L of the paper)").parameter(true);
    LOAD_MOMENT_OBSERVER: Boolean = boolean("load_moment_observer", "The b-axis observer also estimates the load's moment error (full-model observer) and moves the b_C reference to where the load rests at phi_L,ref (false: the paper's force observer only; the coupled design's phi_L integrator does this work)").parameter(false);

    // The coupled design (design = coupled): Bryson maxima of the full-model LQR, its
    // integral action, and the load-data errors the certificate proves the loop tolerates.
    DESIGN: Enumeration = enumeration("design", &DESIGN_TYPE, "Feedback design: paper (per-axis LQR) or coupled (one LQR on the full model)").parameter(1);
    INTEGRAL_ACTION: Boolean = boolean("integral_action", "Coupled design: an integrator on the phi_L error, and on the y_L error with integral_y_L (anti-windup: held while a torque saturates)").parameter(true);
    ALPHA_C: Real = real("alpha_c", "1/s", "Coupled design: prescribed stability of the full design model (poles left of -alpha_c)").parameter(0.5).range(0.0, 100.0);
    BRYSON_C_Y_L: Real = real("bryson_c_y_L", "m", "Coupled weight: largest acceptable y_L error").parameter(0.003).range(1e-6, 1e6);
    BRYSON_C_PHI_L: Real = real("bryson_c_phi_L", "rad", "Coupled weight: largest acceptable phi_L error").parameter(0.003).range(1e-6, 1e6);
    BRYSON_C_PHI_R: Real = real("bryson_c_phi_R", "rad", "Coupled weight: largest acceptable rope angle error").parameter(0.05).range(1e-6, 1e6);
    BRYSON_C_B_C: Real = real("bryson_c_b_C", "m", "Coupled weight: largest acceptable b_C error").parameter(0.05).range(1e-6, 1e6);
    BRYSON_C_V_T: Real = real("bryson_c_v_T", "m/s", "Coupled weight: largest acceptable trolley velocity error").parameter(0.025).range(1e-6, 1e6);
    BRYSON_C_OMEGA_R: Real = real("bryson_c_omega_R", "rad/s", "Coupled weight: largest acceptable rope angular velocity error").parameter(0.05).range(1e-6, 1e6);
    BRYSON_C_V_C: Real = real("bryson_c_v_C", "m/s", "Coupled weight: largest acceptable carriage velocity error").parameter(0.02).range(1e-6, 1e6);
    BRYSON_C_OMEGA_L: Real = real("bryson_c_omega_L", "rad/s", "Coupled weight: largest acceptable load angular velocity error").parameter(0.01).range(1e-6, 1e6);
    BRYSON_C_F_MT: Real = real("bryson_c_F_MT", "N", "Coupled weight: largest acceptable trolley feedback force").parameter(3000.0).range(1e-3, 1e9);
    BRYSON_C_F_MC: Real = real("bryson_c_F_MC", "N", "Coupled weight: largest acceptable carriage feedback force").parameter(3140.0).range(1e-3, 1e9);
    BRYSON_INT_Y_L: Real = real("bryson_int_y_L", "m.s", "Integral weight (integral_action): largest acceptable integral of the y_L error").parameter(0.01).range(1e-9, 1e6);
    BRYSON_INT_PHI_L: Real = real("bryson_int_phi_L", "rad.s", "Integral weight (integral_action): largest acceptable integral of the phi_L error").parameter(3e-4).range(1e-9, 1e6);
    ROBUST_M_L: Real = real("robust_m_L", "1", "Certificate: the loop must stay stable for a plant load mass off by up to this relative error").parameter(0.2).range(0.0, 0.9);
    ROBUST_L_R0: Real = real("robust_l_R0", "1", "Certificate: the loop must stay stable for a plant rope length off by up to this relative error").parameter(0.03).range(0.0, 0.9);
    INTEGRAL_Y_L: Boolean = boolean("integral_y_L", "Coupled design with integral_action: also integrate the y_L error (false: the phi_L error alone; a y_L integrator winds up against a trolley held by static friction: hunting)").parameter(false);
    ENCODER_FILTER_TIME: Real = real("encoder_filter_time", "s", "Time constant of the positions between encoder counts, from the measured velocities (0: the counts as they are, the paper); stops the torque chatter of a count flipping at rest").parameter(1.0).range(0.0, 100.0);
    CERTIFICATE_FRICTION: Real = real("certificate_friction", "1", "Certificate: the loop at rest, with the drives' friction as the slope of the friction law (up to this multiple of the model's friction) and the observers as they run, must be stable (else the load hunts at rest); 0: not checked (the paper's observer hunts)").parameter(1.5).range(0.0, 100.0);

    // Encoders only (velocity_estimator): velocities and positions between counts from the
    // position and angle inputs alone.
    VELOCITY_SOURCE: Enumeration = enumeration("velocity_source", &VELOCITY_SOURCE_TYPE, "Velocities for the law: measured (the velocity inputs) or estimated (Kalman filter on the position and angle encoders; the velocity inputs and encoder_filter_time are then unused; the certificates include the filter, whose rest loop holds only 1.2 x the model's friction with the default weights: set certificate_friction = 1.2)").parameter(0);
    ESTIMATOR_POSITION_NOISE: Real = real("estimator_position_noise", "m", "velocity_source = estimated: standard deviation of the y_T and b_C measurement error (an encoder count / sqrt(12))").parameter(2.887e-5).range(1e-9, 1.0);
    ESTIMATOR_ANGLE_NOISE: Real = real("estimator_angle_noise", "rad", "velocity_source = estimated: standard deviation of the phi_R and phi_L measurement error (an encoder count / sqrt(12))").parameter(5.038e-5).range(1e-9, 1.0);
    ESTIMATOR_FORCE_NOISE: Real = real("estimator_force_noise", "N", "velocity_source = estimated: standard deviation of the unknown force at each drive per 1 ms period (model error; a continuous intensity, its variance scaled by 1 ms / T_s at other periods); larger: a faster, noisier estimate").parameter(20.0).range(1e-6, 1e6);
    ESTIMATOR_DISTURBANCE_DRIFT: Real = real("estimator_disturbance_drift", "N", "velocity_source = estimated: random walk of the force the model misses at each drive (friction), standard deviation after 1 s").parameter(50.0).range(1e-6, 1e6);
    ESTIMATOR_MOMENT_DRIFT: Real = real("estimator_moment_drift", "N.m", "velocity_source = estimated: random walk of the moment the model misses on the load (load data: inertia, centre of gravity), standard deviation after 1 s").parameter(1.0).range(1e-6, 1e6);

    // The operating envelope (controller::envelope): targets the drives can reach and hold,
    // transitions planned within the drives, recovery after a long saturation, bumpless start.
    ENVELOPE: Boolean = boolean("envelope", "Operating envelope: targets clamped to what the drives can hold within the travel and stroke, transitions lengthened until their feedforward stays within transition_share of the torque limits, re-planning from the measured state after a long saturation or a large error (false: targets and durations as given)").parameter(true);
    BUMPLESS_START: Boolean = boolean("bumpless_start", "At start the references rest at the measured load position and angle, and a target that differs starts a planned transition (false: they start at rest at the targets)").parameter(true);
    ENVELOPE_Y_T_MIN: Real = real("y_T_min", "m", "Lower end of the trolley travel").parameter(-10.0).range(-1e4, 1e4);
    ENVELOPE_Y_T_MAX: Real = real("y_T_max", "m", "Upper end of the trolley travel").parameter(10.0).range(-1e4, 1e4);
    ENVELOPE_B_C_MIN: Real = real("b_C_min", "m", "Lower end of the carriage stroke").parameter(-0.3).range(-10.0, 10.0);
    ENVELOPE_B_C_MAX: Real = real("b_C_max", "m", "Upper end of the carriage stroke").parameter(0.3).range(-10.0, 10.0);
    TRAVEL_MARGIN: Real = real("travel_margin", "m", "Envelope: distance the trolley reference keeps from the ends of its travel").parameter(0.2).range(0.0, 1e3);
    STROKE_MARGIN: Real = real("stroke_margin", "m", "Envelope: distance the carriage reference keeps from the ends of its stroke").parameter(0.05).range(0.0, 10.0);
    HOLDING_SHARE: Real = real("holding_share", "1", "Envelope: share of the carriage force limit k_GC*tau_MC_max a held tilt may need (m_L g sin(phi_L))").parameter(0.8).range(0.01, 1.0);
    TRANSITION_SHARE: Real = real("transition_share", "1", "Envelope: share of the torque limits (of what the holding force leaves) the feedforward of a transition may use").parameter(0.6).range(0.01, 1.0);
    RECOVERY_SATURATION_TIME: Real = real("recovery_saturation_time", "s", "Envelope: a drive saturated this long makes the controller re-plan its references from the measured state").parameter(0.5).range(1e-3, 1e4);
    RECOVERY_ERROR_Y_L: Real = real("recovery_error_y_L", "m", "Envelope: a y_L error beyond this makes the controller re-plan its references from the measured state").parameter(0.5).range(1e-3, 1e4);
    RECOVERY_ERROR_PHI_L: Real = real("recovery_error_phi_L", "rad", "Envelope: a phi_L error beyond this makes the controller re-plan its references from the measured state").parameter(0.1).range(1e-3, 10.0);
    TARGET_LIMITED: Boolean = boolean("target_limited", "A target lies beyond what the drives can reach and hold (envelope): the reference goes to the nearest feasible value").output().initially_from_parameters();
    PLANNED_DURATION_Y: Real = real("planned_duration_y", "s", "Duration of the last planned y_L transition (at least transition_time_y; lengthened within the drives)").output().initially_from_parameters();
    PLANNED_DURATION_PHI: Real = real("planned_duration_phi", "s", "Duration of the last planned phi_L transition (at least transition_time_phi; lengthened within the drives)").output().initially_from_parameters();
    RECOVERING: Boolean = boolean("recovering", "The references were re-planned from the measured state (long saturation or large error) and that transition is under way").output().initially_from_parameters();
    CATCH_SWING: Boolean = boolean("catch_swing", "A start or recovery with the load swinging: the references carry the measured swing of the load's pendulum mode, so that it is caught by a planned transition rather than by the feedback at the torque limits (false: they start from the measured position and rates alone)").parameter(true);
    // Friction-regime gains (coupled design): the stiff table where a drive creeps, a softer
    // one where it slides, blended by the drive's speed (tick::law, design::certificate).
    SLIDING_GAINS: Boolean = boolean("sliding_gains", "Coupled design: a second, softer gain table (bryson_s_F_MT, bryson_s_F_MC) for a drive that slides, blended in by its speed (sliding_velocity); the stiff table, which the rest-loop friction check needs, stays where the drive creeps. Sliding, the friction no longer damps the loop and the softer gains tolerate a longer torque delay (the sampled loop's delay margin: 26-31 ms over the gain table, against 5 ms without). Used with velocity_source = measured only (with estimated velocities the stiff table alone)").parameter(true);
    BRYSON_S_F_MT: Real = real("bryson_s_F_MT", "N", "sliding_gains: largest acceptable trolley feedback force of the sliding table (the stiff table's is bryson_c_F_MT)").parameter(600.0).range(1.0, 1e6);
    BRYSON_S_F_MC: Real = real("bryson_s_F_MC", "N", "sliding_gains: largest acceptable carriage feedback force of the sliding table (the stiff table's is bryson_c_F_MC)").parameter(250.0).range(1.0, 1e6);
    SLIDING_VELOCITY: Real = real("sliding_velocity", "m/s", "sliding_gains: speed scale of the blend: a drive's feedback row is the sliding table's by tanh^2(v/sliding_velocity), the share of its creep slope the friction has lost at that speed when this is the friction's v_friction_reg").parameter(0.001).range(1e-6, 1.0);
    // Appended (value references stay): the rope's moment drift, split from the load's.
    ESTIMATOR_ROPE_MOMENT_DRIFT: Real = real("estimator_rope_moment_drift", "N.m", "velocity_source = estimated: random walk of the moment the model misses on the rope, standard deviation after 1 s; small, because a fast one lets the filter explain a trolley count against a rope-angle count as a moment, which narrows the loop's tolerance of the counts (the encoders-only hold hunts more)").parameter(0.03).range(1e-6, 1e6);
    SLIDING_HOLD_TIME: Real = real("sliding_hold_time", "s", "sliding_gains: a drive's sliding share decays with this time constant once it slows down (the share is the larger of tanh^2(v/sliding_velocity) and the decayed last one), so a drive that passes through zero speed during a move keeps the sliding table instead of meeting a torque delay with the stiff one; 0: the share follows the speed alone").parameter(0.2).range(0.0, 10.0);
    SLIDING_REST_VELOCITY: Real = real("sliding_rest_velocity", "m/s", "sliding_gains: the speed scale of the blend while the references are at rest (in a move it is sliding_velocity): the sliding table's loop at creep is not stable at rest, and on the move's scale its own small cycle would keep it at a held tilt; a drive that slides at rest still gets it").parameter(0.01).range(1e-6, 1.0);
    BRYSON_S_Y_L: Real = real("bryson_s_y_L", "m", "sliding_gains: largest acceptable y_L error of the sliding table (the stiff table's is bryson_c_y_L): what its smaller force maxima give up in a move it takes back").parameter(0.002).range(1e-6, 1e6);
    BRYSON_S_HEAVY_MASS: Real = real("bryson_s_heavy_mass", "kg", "sliding_gains: above this load mass the sliding table's carriage force maximum falls as bryson_s_F_MC (bryson_s_heavy_mass / m_L)^bryson_s_heavy_exponent. A heavy load shortens the sliding table's delay margin and the carriage's row sets it (measured with 250 N throughout: 27 ms at 930 kg, 23 ms at 2000 kg; softened as 1 / m_L above 1000 kg: 27-29 ms at 1200-2000 kg)").parameter(1000.0).range(1.0, 1e5);
    BRYSON_S_HEAVY_EXPONENT: Real = real("bryson_s_heavy_exponent", "1", "sliding_gains: how fast the sliding table's carriage force maximum falls above bryson_s_heavy_mass (1: inversely with the load mass; 0: not at all). Its price is tracking at heavy loads (fig8 mismatch at 2000 kg: phi_L max 0.026 deg with 0, 0.039 deg with 1)").parameter(1.0).range(0.0, 10.0);
    // Appended, so that the value references before them stay as they were.
    // With encoder_filter_time > 0 and velocity_source = measured: the filter's positions stay
    // within half a count of the reading and are pulled only by what lies beyond it.
    ENCODER_RESOLUTION_POSITION: Real = crane_interface::ENCODER_RESOLUTION_POSITION.parameter();
    ENCODER_RESOLUTION_ANGLE: Real = crane_interface::ENCODER_RESOLUTION_ANGLE.parameter();
    // Appended (value references stay): the coupled design's gains, which k_y and k_b (the
    // paper's per-axis gains) cannot show.
    K_C: [Real; 16] = [
        real("k_c[1,1]", "N/m", "design = coupled (the default): gain of the trolley force F_T on the error of y_T, the coupled table's at the current operating point (u_FB = -k_c (x - x_ref) - k_ci z, x = [y_T, phi_R, b_C, phi_L, v_T, omega_R, v_C, omega_L]; with sliding_gains the tick blends each row towards the sliding table by the drive's speed); 0 with design = paper (see k_y, k_b)").output(),
        real("k_c[1,2]", "N/rad", "design = coupled: gain of the trolley force F_T on the error of phi_R").output(),
        real("k_c[1,3]", "N/m", "design = coupled: gain of the trolley force F_T on the error of b_C").output(),
        real("k_c[1,4]", "N/rad", "design = coupled: gain of the trolley force F_T on the error of phi_L").output(),
        real("k_c[1,5]", "N.s/m", "design = coupled: gain of the trolley force F_T on the error of v_T").output(),
        real("k_c[1,6]", "N.s/rad", "design = coupled: gain of the trolley force F_T on the error of omega_R").output(),
        real("k_c[1,7]", "N.s/m", "design = coupled: gain of the trolley force F_T on the error of v_C").output(),
        real("k_c[1,8]", "N.s/rad", "design = coupled: gain of the trolley force F_T on the error of omega_L").output(),
        real("k_c[2,1]", "N/m", "design = coupled: gain of the carriage force F_C on the error of y_T").output(),
        real("k_c[2,2]", "N/rad", "design = coupled: gain of the carriage force F_C on the error of phi_R").output(),
        real("k_c[2,3]", "N/m", "design = coupled: gain of the carriage force F_C on the error of b_C").output(),
        real("k_c[2,4]", "N/rad", "design = coupled: gain of the carriage force F_C on the error of phi_L").output(),
        real("k_c[2,5]", "N.s/m", "design = coupled: gain of the carriage force F_C on the error of v_T").output(),
        real("k_c[2,6]", "N.s/rad", "design = coupled: gain of the carriage force F_C on the error of omega_R").output(),
        real("k_c[2,7]", "N.s/m", "design = coupled: gain of the carriage force F_C on the error of v_C").output(),
        real("k_c[2,8]", "N.s/rad", "design = coupled: gain of the carriage force F_C on the error of omega_L").output(),
    ];
    K_CI: [Real; 4] = [
        real("k_ci[1,1]", "N/(m.s)", "design = coupled: gain of the trolley force F_T on the integral of the y_L error (z = [int (y_L - y_L,ref) dt, int (phi_L - phi_L,ref) dt]; 0 where that integrator is off, and with design = paper)").output(),
        real("k_ci[1,2]", "N/(rad.s)", "design = coupled: gain of the trolley force F_T on the integral of the phi_L error (integral_action)").output(),
        real("k_ci[2,1]", "N/(m.s)", "design = coupled: gain of the carriage force F_C on the integral of the y_L error (integral_y_L)").output(),
        real("k_ci[2,2]", "N/(rad.s)", "design = coupled: gain of the carriage force F_C on the integral of the phi_L error (integral_action)").output(),
    ];
    // Appended (value references stay): the hoist axis (tick::hoist). The hoisting runner
    // wires the plant's drum encoder to l_R0 and dl_R and its load cell to m_L.
    HOIST: Boolean = crane_interface::HOIST.parameter(false);
    HOIST_DRIVE: [Real; 7] = crane_interface::HoistDrive::declarations();
    TAU_MH_MAX: Real = real("tau_MH_max", "N.m", "Hoist torque limit (the output tau_MH is in ±tau_MH_max)").parameter(200.0).range(1e-6, 1e4);
    L_R_MIN: Real = crane_interface::ROPE_LENGTH_MIN.parameter();
    L_R_MAX: Real = crane_interface::ROPE_LENGTH_MAX.parameter();
    V_MAX_HOIST: Real = real("v_max_hoist", "m/s", "hoist: peak rope speed of a hoist transition; at most the speed under which the scheduled loop stays stable while the rope length varies (larger values are reduced to it)").parameter(1.0).range(1e-3, 10.0);
    A_MAX_HOIST: Real = real("a_max_hoist", "m/s2", "hoist: peak rope acceleration of a hoist transition").parameter(0.5).range(1e-3, 10.0);
    TRANSITION_TIME_HOIST: Real = real("transition_time_hoist", "s", "hoist: shortest duration of a rope-length transition (limits may lengthen it)").parameter(8.0).range(0.01, 1e4);
    OMEGA_HOIST: Real = real("omega_hoist", "1/s", "hoist: bandwidth of the rope-length feedback (a triple closed-loop pole at -omega_hoist of the hoist's own model, at the measured load mass; stiff enough that a load picked up is caught within the load cell's lag: a 930 -> 2000 kg step at rest sags the rope by 4.6 mm at 20 1/s, 11 mm at 12 1/s)").parameter(20.0).range(0.01, 100.0);
    HOIST_M_L_POINTS: Integer = integer("hoist_m_L_points", "hoist: gain table points over the load mass, from the empty hook m_hook to m_L_max (in place of m_L_min, m_L_points)").parameter(14).range(2, 200);
    HOIST_L_R_POINTS: Integer = integer("hoist_l_R_points", "hoist: gain table points over the rope length, from l_R_min to l_R_max (in place of l_R0_min, l_R0_max, l_R0_points)").parameter(16).range(2, 200);
    HOIST_CERTIFICATE_FRICTION: Real = real("hoist_certificate_friction", "1", "hoist: certificate_friction of the hoist's gain table (in place of certificate_friction): light loads hunt sooner at rest (measured with the default weights: 200 kg on a 2 m rope hunts with 1.5 x the model's friction, pole +0.006 +- 5.86i rad/s; the whole table from the empty hook holds 1.4 x)").parameter(1.4).range(0.0, 100.0);
    DL_R: Real = crane_interface::ROPE_SPEED.input();
    L_R_TARGET: Real = real("l_R_target", "m", "hoist: target rope length (clamped to [l_R_min, l_R_max]); a change starts a transition (at start the hoist holds the measured rope length, whatever the target)").input(4.85).range(0.0, 100.0);
    TAU_MH: Real = real("tau_MH", "N.m", "Hoist motor torque (positive lifts: the rope force F_MH = k_GH tau_MH), saturated at ±tau_MH_max; 0 without the hoist").output().range(-1e4, 1e4).initially_from_parameters();
    L_R_REF: Real = real("l_R_ref", "m", "hoist: reference rope length of the planned transition (without the hoist: the measured l_R0)").output();
    SATURATED_H: Boolean = boolean("saturated_H", "The hoist torque was limited in the last tick").output().initially_from_parameters();
    OUTSIDE_TABLE: Boolean = boolean("outside_table", "hoist: the measured operating point (m_L, l_R0) lies outside the gain table by more than its certificate covers (robust_m_L, robust_l_R0 beyond the edge): every move is refused and the references are held until it is back (without the hoist: false; see schedule_clamped)").output().initially_from_parameters();
    // Appended (value references stay): the feedback designed for the period it runs at.
    FEEDBACK_DESIGN: Enumeration = enumeration("feedback_design", &FEEDBACK_DESIGN_TYPE, "How the feedback (either design) is made for the loop sampled at T_s: continuous (designed in continuous time, then sampled), discrete (designed for the plant sampled at T_s) or auto (the continuous design where its sampled loop is certified, else the discrete one: every T_s from 1 to 20 ms)").parameter(2);
    // Plausibility checks of the measurements and the safe stop (tick::supervision; the
    // reasons of the defaults in docs/reliability.md).
    SUPERVISION: Boolean = boolean("supervision", "Plausibility checks of every measurement (range, rate, a frozen reading, velocity against the differenced position, load mass) and on a fault the safe stop: the faulty reading replaced by a prediction, the references planned to rest, fault_* and safe_stop outputs and one warning per fault; observes only until a fault (false: no checks)").parameter(true);
    FAULT_SPEED_MAX: Real = real("fault_speed_max", "m/s", "supervision: the fastest change of y_T or b_C between two readings (the rate check: a larger jump is a fault, beyond two encoder counts)").parameter(3.0).range(1e-3, 1e3);
    FAULT_ANGULAR_SPEED_MAX: Real = real("fault_angular_speed_max", "rad/s", "supervision: the fastest change of phi_R or phi_L between two readings").parameter(5.0).range(1e-3, 1e3);
    FAULT_ACCELERATION_MAX: Real = real("fault_acceleration_max", "m/s2", "supervision: the fastest change of v_T or v_C between two readings; velocities that change faster again and again (ten times within about a second) are differenced positions, not measured velocities (fault code 6)").parameter(20.0).range(1e-3, 1e6);
    FAULT_ANGULAR_ACCELERATION_MAX: Real = real("fault_angular_acceleration_max", "rad/s2", "supervision: the fastest change of omega_R or omega_L between two readings").parameter(50.0).range(1e-3, 1e6);
    FAULT_FREEZE_POSITION: Real = real("fault_freeze_position", "m", "supervision: a y_T or b_C reading that has not changed while the velocity carried the drive this far (plus two counts) is frozen").parameter(1e-3).range(1e-9, 10.0);
    FAULT_FREEZE_ANGLE: Real = real("fault_freeze_angle", "rad", "supervision: a phi_R or phi_L reading that has not changed while the angular velocity turned it this far (plus two counts) is frozen").parameter(1e-3).range(1e-9, 1.0);
    FAULT_RANGE_MARGIN: Real = real("fault_range_margin", "m", "supervision: a y_T or b_C reading this far beyond the travel [y_T_min, y_T_max] or the stroke [b_C_min, b_C_max] is out of range").parameter(0.1).range(0.0, 1e3);
    FAULT_ANGLE_MAX: Real = real("fault_angle_max", "rad", "supervision: a |phi_R| or |phi_L| reading beyond this is out of range").parameter(1.0).range(1e-3, 3.2);
    FAULT_MASS_JUMP: Real = real("fault_mass_jump", "1", "supervision: a measured load mass that changes by more than this share within one tick, or lies outside [m_L_min/2, 2 m_L_max], is a fault: the gains stay at the last trusted mass").parameter(0.2).range(1e-6, 100.0);
    FAULT_VELOCITY_FILTER_TIME: Real = real("fault_velocity_filter_time", "s", "supervision: time constant of the differenced positions that each measured velocity is compared with (both filtered alike), and of the velocity that replaces a faulty one").parameter(0.02).range(1e-4, 10.0);
    FAULT_CONSISTENCY_VELOCITY: Real = real("fault_consistency_velocity", "m/s", "supervision: how far v_T or v_C may stay off the differenced y_T or b_C (after the filter, beyond three counts per filter time)").parameter(0.1).range(1e-6, 100.0);
    FAULT_CONSISTENCY_ANGULAR_VELOCITY: Real = real("fault_consistency_angular_velocity", "rad/s", "supervision: how far omega_R or omega_L may stay off the differenced phi_R or phi_L").parameter(0.1).range(1e-6, 100.0);
    SAFE_STOP_TIME: Real = real("safe_stop_time", "s", "supervision: duration of the safe stop's transitions from the reference at the fault to rest (at least; the envelope may lengthen them)").parameter(3.0).range(0.01, 1e4);
    FAULT_RAMP_TIME: Real = real("fault_ramp_time", "s", "supervision: a fault that leaves no stop possible (a position and its velocity both faulty, or two positions) ramps the torques linearly to their holding values (0 and m_L g sin(phi_L,ref)/k_GC) in this time").parameter(1.0).range(1e-3, 1e3);
    FAULT_RESET: Boolean = boolean("fault_reset", "supervision: while true, the faults are cleared and the checks start afresh at each step (the law then plans from its references to the targets again); nothing else clears a fault but fmi2Reset").input(false);
    FAULT_CODES: [Integer; 9] = [
        integer("fault_y_T", "supervision: fault code of the y_T reading: 0 none, 1 missing (not valid), 2 out of range, 3 jump (rate), 4 frozen, 5 inconsistent with its position, 6 differenced (changes faster than any drive, again and again)").output().initially_from_parameters(),
        integer("fault_phi_R", "supervision: fault code of the phi_R reading (as fault_y_T)").output().initially_from_parameters(),
        integer("fault_b_C", "supervision: fault code of the b_C reading (as fault_y_T)").output().initially_from_parameters(),
        integer("fault_phi_L", "supervision: fault code of the phi_L reading (as fault_y_T)").output().initially_from_parameters(),
        integer("fault_v_T", "supervision: fault code of the v_T reading (as fault_y_T)").output().initially_from_parameters(),
        integer("fault_omega_R", "supervision: fault code of the omega_R reading (as fault_y_T)").output().initially_from_parameters(),
        integer("fault_v_C", "supervision: fault code of the v_C reading (as fault_y_T)").output().initially_from_parameters(),
        integer("fault_omega_L", "supervision: fault code of the omega_L reading (as fault_y_T)").output().initially_from_parameters(),
        integer("fault_m_L", "supervision: fault code of the load mass m_L (1 missing, 2 outside [m_L_min/2, 2 m_L_max], 3 jump): the gains stay at the last trusted mass, no stop").output().initially_from_parameters(),
    ];
    SAFE_STOP: Boolean = boolean("safe_stop", "supervision: a measurement fault was detected: the faulty readings are replaced by predictions and the references go to rest (until fault_reset or fmi2Reset)").output().initially_from_parameters();
    FAULT_HOLDING: Boolean = boolean("fault_holding", "supervision: the faults leave no stop possible: the torques ramp to their holding values (fault_ramp_time)").output().initially_from_parameters();
    // Standstill with the holding brakes (tick::standstill).
    STANDSTILL_ENABLED: Boolean = boolean("standstill_enabled", "Standstill: once the load rests within the standstill tolerances for standstill_time, close the holding brakes (outputs brake_T, brake_C) and ramp the torques to zero; for a new target, a sway beyond standstill_release_sway, a load angle off its target or a slipping brake, build the holding torque up again, open the brakes, and only then move. false: the feedback holds the load at rest (the paper's scheme)").parameter(false);
    STANDSTILL_TIME: Real = real("standstill_time", "s", "standstill_enabled: how long the load must rest within the tolerances before the brakes close").parameter(1.0).range(0.0, 1e3);
    STANDSTILL_POSITION_TOLERANCE: Real = real("standstill_position_tolerance", "m", "standstill_enabled: the measured load position within this of its target, and the y_T and b_C readings within a band this wide over standstill_time").parameter(1e-3).range(0.0, 1.0);
    STANDSTILL_CLOSE_TOLERANCE: Real = real("standstill_close_tolerance", "m", "standstill_enabled: once at rest, the brakes close at a tick where the y_T and b_C readings lie within this of the middle of their bands over standstill_time, so that a hold that hunts between counts is caught where it passes its mean, not at an end of its swing").parameter(1e-4).range(0.0, 1.0);
    STANDSTILL_ANGLE_TOLERANCE: Real = real("standstill_angle_tolerance", "rad", "standstill_enabled: the measured load angle within this of its target and its reading within a band this wide over standstill_time; at rest a load angle farther off opens the brakes").parameter(8.7e-4).range(0.0, 0.5);
    STANDSTILL_SWAY_TOLERANCE: Real = real("standstill_sway_tolerance", "rad", "standstill_enabled: the rope angle within this of 0 and its reading within a band this wide over standstill_time").parameter(3.5e-4).range(0.0, 0.5);
    STANDSTILL_RELEASE_SWAY: Real = real("standstill_release_sway", "rad", "standstill_enabled: a rope angle beyond this with the brakes closed (a push on the load) opens them, so the feedback damps the sway").parameter(1e-3).range(0.0, 0.5);
    BRAKE_SLIP_TOLERANCE: Real = real("brake_slip_tolerance", "m", "standstill_enabled: a drive held by its brake whose reading moved farther than this slips: reported (brake_slip, a warning), the brakes opened, the feedback holds the load; no standstill until the next target").parameter(3e-4).range(0.0, 1.0);
    STANDSTILL_RAMP_TIME: Real = real("standstill_ramp_time", "s", "standstill_enabled: time of the torques' ramp to zero once the brakes are closed, and back to the holding torque before they open").parameter(0.5).range(1e-3, 100.0);
    // The plant's declarations (the same parameters of the same brakes): standstill_enabled
    // waits this long for the brakes to close before the ramp down, to open before the move.
    BRAKE_CLOSE_TIME: Real = real("brake_close_time", "s", "Time a brake takes from open to closed: its holding force rises linearly over it (0: at once)").parameter(0.2).range(0.0, 10.0);
    BRAKE_OPEN_TIME: Real = real("brake_open_time", "s", "Time a brake takes from closed to open: its holding force falls linearly over it (0: at once)").parameter(0.15).range(0.0, 10.0);
    BRAKE_T: Boolean = boolean("brake_T", "Trolley holding brake command (true: close), for the plant's input of the same name; false unless standstill_enabled").output().initially_from_parameters();
    BRAKE_C: Boolean = boolean("brake_C", "Carriage holding brake command (true: close), for the plant's input of the same name; false unless standstill_enabled").output().initially_from_parameters();
    STANDSTILL: Boolean = boolean("standstill", "The standstill is under way: the brakes close, hold, or are released for a move (false while the feedback moves or holds the load)").output().initially_from_parameters();
    BRAKE_SLIP: Boolean = boolean("brake_slip", "A drive moved while its brake held it (more than brake_slip_tolerance): the brake slips; latched until the next target").output().initially_from_parameters();
    VARYING_ROPE_FEEDFORWARD: Boolean = boolean("varying_rope_feedforward", "hoist: the y/b feedforward is the flat inverse along the planned rope length l_R(t) and its derivatives (false: the constant-rope flat inverse at the measured rope length, for comparison)").parameter(true);
    HOIST_TRANSITION_SHARE: Real = real("hoist_transition_share", "1", "hoist: transition_share while hoisting (in place of transition_share): the moves' feedforward within this share of the torque limits leaves the feedback its share within 60 % (a 5 m return with the rated 2000 kg peaks at 64 % of the trolley's limit at 0.6); at 0.5 the hoist could not lift the rated load read 3 % high").parameter(0.53).range(0.01, 1.0);
    STANDSTILL_SWING_TOLERANCE: Real = real("standstill_swing_tolerance", "m", "standstill_enabled with velocity_source = estimated: the brakes close only where the estimated swing of the rope moves the load by at most this (a swing below one count of the rope angle is invisible to the readings' bands, and the held drives do not damp it); 0: not checked").parameter(0.0).range(0.0, 1.0);
    // The drum encoder's checks while hoisting (tick::supervision::drum).
    FAULT_L_R0: Integer = integer("fault_l_R0", "supervision (hoist on): fault code of the drum encoder's rope length reading l_R0 (as fault_y_T: 1 missing, 3 jump, 4 frozen while the rope speed moves it); a fault safe-stops the hoist too").output().initially_from_parameters();
    FAULT_DL_R: Integer = integer("fault_dl_R", "supervision (hoist on): fault code of the rope speed reading dl_R (as fault_y_T: 1 missing, 2 beyond fault_speed_max)").output().initially_from_parameters();
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::Mode;

    #[test]
    fn feedforward_items_are_the_modes() {
        let expect = [("none", Mode::None), ("decentralised", Mode::Decentralised), ("central", Mode::Central)];
        assert_eq!(FEEDFORWARD_TYPE.items.len(), expect.len());
        for (item, (name, mode)) in FEEDFORWARD_TYPE.items.iter().zip(expect) {
            assert_eq!(item.name, name);
            assert_eq!(Mode::from_integer(item.value), Some(mode));
        }
        let v = &VARIABLES[FEEDFORWARD.vr() as usize];
        assert_eq!((v.min, v.max, v.start), (Some(0.0), Some(2.0), Some(2.0)));
    }

    #[test]
    fn torque_outputs_declare_the_range_of_every_admissible_limit() {
        for (out, limit) in [(TAU_MT, TAU_MT_MAX), (TAU_MC, TAU_MC_MAX)] {
            let (o, l) = (&VARIABLES[out.vr() as usize], &VARIABLES[limit.vr() as usize]);
            assert_eq!(o.max, l.max, "{}", o.name);
            assert_eq!(o.min, l.max.map(|m| -m), "{}", o.name);
        }
    }
}
