//! The CranePlant interface, declared once. The measurements and the parameters it shares with
//! the controller come from `crane_interface`. Value references are published: a new
//! variable goes at the end (or takes a free number); `tests/tests/value_references.rs`
//! pins the published ones.

use crane_interface::{DriveFriction, HoistDrive, Mechanics, HOIST, LOAD_MASS, ROPE_LENGTH, ROPE_SPEED};
use fmu::decl::*;

fmu::variables! {
    pub VARIABLES;

    // Inputs: motor torques; the drive force is F = k_G·τ.
    TAU_MT: Real = real("tau_MT", "N.m", "Trolley motor torque tau_MT; drive force F_MT = k_GT*tau_MT").input(0.0);
    TAU_MC: Real = real("tau_MC", "N.m", "Carriage motor torque tau_MC; drive force F_MC = k_GC*tau_MC").input(0.0);

    // Outputs: the measurements a controller gets (encoders quantise them if configured).
    MEASUREMENTS: [Real; 8] = crane_interface::outputs(&crane_interface::MEASUREMENTS);
    Y_L: Real = real("y_L", "m", "Horizontal position of the load's centre of gravity, y_T + l_R0 sin(phi_R) + b_C cos(phi_L) + s_L sin(phi_L) (exact, not quantised)").output().initially_from_parameters();
    PHI_L_EXACT: Real = real("phi_L_exact", "rad", "Absolute load angle phi_L, exact (not quantised): for evaluating tracking, not for feedback").output().initially_from_parameters();
    M_L_MEAS: Real = real("m_L_meas", "kg", "Measured load mass, m_L*(1 + m_L_meas_error)").output().initially_from_parameters();
    L_R0_MEAS: Real = real("l_R0_meas", "m", "Measured rope length, l_R0*(1 + l_R0_meas_error)").output().initially_from_parameters();
    F_FT: Real = real("F_FT", "N", "Friction force acting on the trolley drive (the plant's true friction)").output().initially_from_parameters();
    F_FC: Real = real("F_FC", "N", "Friction force acting on the carriage drive (the plant's true friction)").output().initially_from_parameters();
    END_STOP_T: Boolean = boolean("end_stop_T", "The trolley is on an end stop: set when it reaches one, cleared once it has left by more than 0.1 mm").output().initially_from_parameters();
    END_STOP_C: Boolean = boolean("end_stop_C", "The carriage is on an end of its stroke: set when it reaches one, cleared once it has left by more than 0.1 mm").output().initially_from_parameters();

    // Mechanical parameters (crane_interface; nominal values in docs/model-and-control.md), at
    // their published value references.
    MECHANICS @ [18, 19, 20, 21, 22, 24, 25, 27, 28, 29]: [Real; 10] = Mechanics::declarations();
    // Tunable: with the hoist on, a change between steps is a pick-up or a set-down.
    M_L @ 23: Real = LOAD_MASS.parameter().tunable();
    L_R0 @ 26: Real = ROPE_LENGTH.parameter();

    // Friction of the drives (crane_interface::DriveFriction).
    FRICTION_ENABLED @ 30: Boolean = boolean("friction_enabled", "Apply the nonlinear drive friction").parameter(true);
    FRICTION: [Real; 7] = DriveFriction::declarations();

    // Travel of the drives: rigid, fully inelastic end stops.
    Y_T_MIN: Real = real("y_T_min", "m", "Lower end of the trolley travel").parameter(-10.0).range(-1e4, 1e4);
    Y_T_MAX: Real = real("y_T_max", "m", "Upper end of the trolley travel").parameter(10.0).range(-1e4, 1e4);
    B_C_MIN: Real = real("b_C_min", "m", "Lower end of the carriage stroke").parameter(-0.3).range(-10.0, 10.0);
    B_C_MAX: Real = real("b_C_max", "m", "Upper end of the carriage stroke").parameter(0.3).range(-10.0, 10.0);

    // Initial state.
    Y_T_0: Real = real("y_T_0", "m", "Initial trolley position").parameter(0.0).range(-1e4, 1e4);
    PHI_R_0: Real = real("phi_R_0", "rad", "Initial rope angle").parameter(0.0).range(-1.5, 1.5);
    B_C_0: Real = real("b_C_0", "m", "Initial carriage displacement").parameter(0.0).range(-10.0, 10.0);
    PHI_L_0: Real = real("phi_L_0", "rad", "Initial load angle").parameter(0.0).range(-1.5, 1.5);
    V_T_0: Real = real("v_T_0", "m/s", "Initial trolley velocity").parameter(0.0).range(-10.0, 10.0);
    OMEGA_R_0: Real = real("omega_R_0", "rad/s", "Initial rope angular velocity").parameter(0.0).range(-10.0, 10.0);
    V_C_0: Real = real("v_C_0", "m/s", "Initial carriage velocity").parameter(0.0).range(-10.0, 10.0);
    OMEGA_L_0: Real = real("omega_L_0", "rad/s", "Initial load angular velocity").parameter(0.0).range(-10.0, 10.0);

    // Numerics and sensors.
    MAX_SUBSTEP: Real = real("max_substep", "s", "Longest internal Runge-Kutta step; a communication step is split into equal substeps no longer than this").parameter(1e-3).range(1e-6, 0.1);
    ENCODER_RESOLUTION_POSITION: Real = crane_interface::ENCODER_RESOLUTION_POSITION.parameter();
    ENCODER_RESOLUTION_ANGLE: Real = crane_interface::ENCODER_RESOLUTION_ANGLE.parameter();
    M_L_MEAS_ERROR: Real = real("m_L_meas_error", "1", "Relative error of the load mass measurement m_L_meas").parameter(0.0).range(-0.5, 0.5);
    L_R0_MEAS_ERROR: Real = real("l_R0_meas_error", "1", "Relative error of the rope length measurement l_R0_meas").parameter(0.0).range(-0.5, 0.5);

    // What the velocity outputs report (crate::velocity_output: the FMI semantics).
    VELOCITY_OUTPUT: Enumeration = enumeration("velocity_output", &crate::velocity_output::VELOCITY_OUTPUT_TYPE, "Velocity outputs: exact, differenced (encoder counts differenced over the communication step, the previous communication point's counts) or noisy (exact + seeded Gaussian noise)").parameter(0);
    VELOCITY_NOISE_V_T: Real = real("velocity_noise_v_T", "m/s", "velocity_output = noisy: standard deviation of the noise on v_T").parameter(1e-3).range(0.0, 10.0);
    VELOCITY_NOISE_OMEGA_R: Real = real("velocity_noise_omega_R", "rad/s", "velocity_output = noisy: standard deviation of the noise on omega_R").parameter(1e-3).range(0.0, 10.0);
    VELOCITY_NOISE_V_C: Real = real("velocity_noise_v_C", "m/s", "velocity_output = noisy: standard deviation of the noise on v_C").parameter(1e-3).range(0.0, 10.0);
    VELOCITY_NOISE_OMEGA_L: Real = real("velocity_noise_omega_L", "rad/s", "velocity_output = noisy: standard deviation of the noise on omega_L").parameter(1e-3).range(0.0, 10.0);
    VELOCITY_NOISE_SEED: Integer = integer("velocity_noise_seed", "velocity_output = noisy: seed of the noise generator (fmi2Reset and FMU states reproduce the sequence)").parameter(1).range(0, 2147483647);

    // The true state q, dq/dt (not quantised): the continuous states of Model Exchange
    // (crate::continuous), and after each step in Co-Simulation.
    STATE: [Real; 8] = [
        real("state.y_T", "m", "Trolley position y_T, true (continuous state; the output y_T is its encoder reading)").initially_from_parameters(),
        real("state.phi_R", "rad", "Rope angle phi_R, true (continuous state)").initially_from_parameters(),
        real("state.b_C", "m", "Carriage displacement b_C, true (continuous state)").initially_from_parameters(),
        real("state.phi_L", "rad", "Absolute load angle phi_L, true (continuous state)").initially_from_parameters(),
        real("state.v_T", "m/s", "Trolley velocity dy_T/dt, true (continuous state)").initially_from_parameters(),
        real("state.omega_R", "rad/s", "Rope angular velocity dphi_R/dt, true (continuous state)").initially_from_parameters(),
        real("state.v_C", "m/s", "Carriage velocity db_C/dt, true (continuous state)").initially_from_parameters(),
        real("state.omega_L", "rad/s", "Load angular velocity dphi_L/dt, true (continuous state)").initially_from_parameters(),
    ];
    // Their time derivatives, from the same equations the Co-Simulation step integrates.
    DERIVATIVE: [Real; 8] = [
        real("der(state.y_T)", "m/s", "Time derivative of state.y_T").initially_from_parameters().derivative_of(STATE[0]),
        real("der(state.phi_R)", "rad/s", "Time derivative of state.phi_R").initially_from_parameters().derivative_of(STATE[1]),
        real("der(state.b_C)", "m/s", "Time derivative of state.b_C").initially_from_parameters().derivative_of(STATE[2]),
        real("der(state.phi_L)", "rad/s", "Time derivative of state.phi_L").initially_from_parameters().derivative_of(STATE[3]),
        real("der(state.v_T)", "m/s2", "Trolley acceleration, time derivative of state.v_T").derivative_of(STATE[4]),
        real("der(state.omega_R)", "rad/s2", "Rope angular acceleration, time derivative of state.omega_R").derivative_of(STATE[5]),
        real("der(state.v_C)", "m/s2", "Carriage acceleration, time derivative of state.v_C").derivative_of(STATE[6]),
        real("der(state.omega_L)", "rad/s2", "Load angular acceleration, time derivative of state.omega_L").derivative_of(STATE[7]),
    ];

    // The hoist (crate::hoist): off, the rope length is the parameter l_R0 and nothing below
    // changes the fixed-rope plant.
    HOIST_ON @ 77: Boolean = HOIST.parameter(false);
    HOIST_DRIVE @ [78, 79, 80, 81, 82, 83, 84]: [Real; 7] = HoistDrive::declarations();
    L_R_MIN @ 85: Real = crane_interface::ROPE_LENGTH_MIN.parameter();
    L_R_MAX @ 86: Real = crane_interface::ROPE_LENGTH_MAX.parameter();
    T_LOAD_CELL @ 87: Real = real("T_load_cell", "s", "Time constant of the load cell (hoist on): m_L_meas follows the load mass m_L with this first-order lag (0: at once)").parameter(0.5).range(0.0, 100.0);
    VELOCITY_NOISE_DL_R @ 88: Real = real("velocity_noise_dl_R", "m/s", "velocity_output = noisy: standard deviation of the noise on dl_R").parameter(1e-3).range(0.0, 10.0);
    TAU_MH @ 89: Real = real("tau_MH", "N.m", "Hoist motor torque tau_MH (hoist on; positive lifts the load); drive force at the rope F_MH = k_GH*tau_MH").input(0.0);
    L_R @ 90: Real = real("l_R", "m", "Rope length l_R, true (not quantised; hoist off: l_R0)").output().initially_from_parameters();
    DL_R @ 91: Real = ROPE_SPEED.output().initially_from_parameters();
    Z_L @ 92: Real = real("z_L", "m", "Height of the load's centre of gravity above the trolley's rope suspension, -l_R cos(phi_R) + b_C sin(phi_L) - s_L cos(phi_L) (exact; negative: below)").output().initially_from_parameters();
    F_R @ 93: Real = real("F_R", "N", "Rope force (tension; hoist on, 0 with the hoist off): negative means the rope would push, i.e. it goes slack (rope_slack)").output().initially_from_parameters();
    F_FH @ 94: Real = real("F_FH", "N", "Friction force acting on the hoist drive at the rope (the plant's true friction; hoist on)").output().initially_from_parameters();
    ROPE_SLACK @ 95: Boolean = boolean("rope_slack", "The rope force F_R is negative: a real rope would go slack, the model's rigid rope keeps holding the load (a warning at each onset)").output().initially_from_parameters();
    END_STOP_H @ 96: Boolean = boolean("end_stop_H", "The rope is at its shortest or longest length (l_R_min, l_R_max): set when it reaches one, cleared once it has left by more than 0.1 mm").output().initially_from_parameters();
    // Sensor fault injection (crate::sensor_faults): one measurement output goes wrong from
    // sensor_fault_time on.
    SENSOR_FAULT_SIGNAL: Integer = integer("sensor_fault_signal", "Sensor fault injection: the output that goes wrong: 0 none, 1 y_T, 2 phi_R, 3 b_C, 4 phi_L, 5 v_T, 6 omega_R, 7 v_C, 8 omega_L, 9 m_L_meas, 10 l_R0_meas, 11 dl_R (the drum encoder; Co-Simulation; the exact outputs stay true)").parameter(0).range(0, 11);
    SENSOR_FAULT_KIND: Enumeration = enumeration("sensor_fault_kind", &crate::sensor_faults::SENSOR_FAULT_KIND_TYPE, "Sensor fault injection: freeze (the reading at the fault time stays), spike (plus sensor_fault_magnitude for sensor_fault_duration, one step if 0), drift (plus sensor_fault_magnitude per second), dropout (0), step (plus sensor_fault_magnitude)").parameter(0);
    SENSOR_FAULT_TIME: Real = real("sensor_fault_time", "s", "Sensor fault injection: when the fault starts (the first communication point at or after it)").parameter(0.0).range(0.0, 1e9);
    SENSOR_FAULT_MAGNITUDE: Real = real("sensor_fault_magnitude", "1", "Sensor fault injection: the spike's or step's size, the drift per second, in the unit of the output").parameter(0.0).range(-1e6, 1e6);
    SENSOR_FAULT_DURATION: Real = real("sensor_fault_duration", "s", "Sensor fault injection: how long the fault lasts (0: to the end; a spike then lasts one communication step)").parameter(0.0).range(0.0, 1e9);
    // Holding brakes, stick-slip friction and a force on the load (crate::hold).
    BRAKE_T: Boolean = boolean("brake_T", "Trolley holding brake command: true closes the brake (it engages over brake_close_time and then holds up to k_GT*brake_torque_T), false opens it (over brake_open_time)").input(false);
    BRAKE_C: Boolean = boolean("brake_C", "Carriage holding brake command: true closes the brake (it engages over brake_close_time and then holds up to k_GC*brake_torque_C), false opens it (over brake_open_time)").input(false);
    F_LOAD: Real = real("F_load", "N", "External horizontal force on the load's centre of gravity, in the direction of y (a push on the load; 0: none)").input(0.0);
    BRAKE_TORQUE_T: Real = real("brake_torque_T", "N.m", "Holding torque of the closed trolley brake at the motor shaft: it holds the drive up to F = k_GT*brake_torque_T and slips beyond, against that force plus the drive's friction").parameter(20.0).range(0.0, 1e4);
    BRAKE_TORQUE_C: Real = real("brake_torque_C", "N.m", "Holding torque of the closed carriage brake at the motor shaft: it holds the drive up to F = k_GC*brake_torque_C and slips beyond, against that force plus the drive's friction").parameter(5.0).range(0.0, 1e4);
    BRAKE_CLOSE_TIME: Real = real("brake_close_time", "s", "Time a brake takes from open to closed: its holding force rises linearly over it (0: at once)").parameter(0.2).range(0.0, 10.0);
    BRAKE_OPEN_TIME: Real = real("brake_open_time", "s", "Time a brake takes from closed to open: its holding force falls linearly over it (0: at once)").parameter(0.15).range(0.0, 10.0);
    STICK_SLIP: Boolean = boolean("stick_slip", "Drive friction with true stiction: a drive at rest sticks until the force on it exceeds its breakaway force F_static, and slides against the Stribeck level without the tanh regularisation (v_friction_reg unused); false: the regularised law, under which a drive creeps").parameter(false);
    BRAKE_CLOSED_T: Boolean = boolean("brake_closed_T", "The trolley brake is fully closed").output().initially_from_parameters();
    BRAKE_CLOSED_C: Boolean = boolean("brake_closed_C", "The carriage brake is fully closed").output().initially_from_parameters();
    BRAKE_ENGAGEMENT_T: Real = real("brake_engagement_T", "1", "Engagement of the trolley brake, 0 open to 1 closed: the share of its holding torque it holds").output().initially_from_parameters();
    BRAKE_ENGAGEMENT_C: Real = real("brake_engagement_C", "1", "Engagement of the carriage brake, 0 open to 1 closed: the share of its holding torque it holds").output().initially_from_parameters();
    STUCK_T: Boolean = boolean("stuck_T", "The trolley drive is held at rest by its brake or by stiction (stick_slip)").output().initially_from_parameters();
    STUCK_C: Boolean = boolean("stuck_C", "The carriage drive is held at rest by its brake or by stiction (stick_slip)").output().initially_from_parameters();
}

fmu::record! {
    /// The physical parameters in the paper's symbols (SI units): the crane's mechanics and
    /// the operating point.
    #[allow(non_snake_case)]
    pub struct CraneParameters {
        pub mechanics: Mechanics = MECHANICS,
        pub m_L: f64 = M_L,
        pub l_R0: f64 = L_R0,
    }
}
