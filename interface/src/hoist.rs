//! The hoist's share of the interface: the drive data both models declare, the rope speed the
//! plant measures and the controller reads, and the switch that turns the hoist on in both.
//! The paper gives no hoist data; the nominal values are assumed (docs/model-and-control.md
//! gives the reasoning): a drum of 0.1 m radius behind a 20:1 gear, so that the rated load
//! (2000 kg and the hook) hangs at about half of the controller's hoist torque limit.

use super::{parameters, Parameter, Signal};
use fmu::decl::Real;
use fmu::decl::{boolean, Boolean};

parameter_set! {
    /// The hoist drive: motor, gear and drum, and its friction (the law of
    /// [`crate::DriveFriction`], regularised with the same `v_friction_reg`).
    HoistDrive [7] {
        J_MH: "kg.m2", "Moment of inertia of the hoist drive (motor, gear and drum, at the motor)", 0.01, [0.0, 1e3];
        k_GH: "rad/m", "Transmission ratio of the hoist drive (motor angle per rope length: gear ratio / drum radius)", 200.0, [1e-3, 1e5];
        d_H: "N.s/m", "Viscous damping of the hoist drive (at the rope)", 200.0, [0.0, 1e6];
        F_coulomb_H: "N", "Coulomb friction of the hoist drive (at the rope)", 100.0, [0.0, 1e5];
        F_static_H: "N", "Static (breakaway) friction of the hoist drive (at the rope)", 150.0, [0.0, 1e5];
        v_stribeck_H: "m/s", "Stribeck velocity of the hoist drive", 0.01, [1e-6, 10.0];
        m_hook: "kg", "Mass of the empty hook (load handling gear without a load): the smallest load mass", 50.0, [0.0, 1e5];
    }
}

/// The hoist on or off, in the plant (the rope length becomes a generalised coordinate
/// driven by `tau_MH`) and in the controller (the hoist axis runs). Off, both models are
/// today's fixed-rope models, bit for bit.
pub const HOIST: Boolean = boolean(
    "hoist",
    "The hoist works: the rope length l_R is a state driven by the hoist motor torque tau_MH (false: the rope length is the parameter l_R0, fixed)",
);

/// The rope speed dl_R/dt from the drum encoder (positive: lowering, the rope gets longer).
pub const ROPE_SPEED: Signal = Signal {
    name: "dl_R",
    unit: "m/s",
    description: "Rope speed dl_R/dt from the drum encoder (positive: the rope gets longer, the load is lowered)",
    min: -100.0,
    max: 100.0,
};

impl HoistDrive {
    /// The hoist's friction law at the rope, regularised by `regularisation_velocity` (the
    /// trolley's and carriage's `v_friction_reg`).
    pub fn friction(&self, regularisation_velocity: f64) -> crate::Friction {
        crate::Friction {
            coulomb: self.F_coulomb_H,
            static_: self.F_static_H,
            stribeck_velocity: self.v_stribeck_H,
            regularisation_velocity,
        }
    }
}

/// The shortest rope the hoist allows: the plant's upper rope end stop, the lower end of the
/// controller's rope targets and of its hoisting gain table.
pub const ROPE_LENGTH_MIN: Parameter = Parameter {
    name: "l_R_min",
    unit: "m",
    description: "hoist: shortest rope length: the plant's upper rope end stop (rigid, inelastic); the controller clamps rope targets to [l_R_min, l_R_max] and spans its hoisting gain table over it",
    nominal: 1.0,
    min: 0.1,
    max: 100.0,
};

/// The longest rope the hoist allows (as [`ROPE_LENGTH_MIN`]).
pub const ROPE_LENGTH_MAX: Parameter = Parameter {
    name: "l_R_max",
    unit: "m",
    description: "hoist: longest rope length: the plant's lower rope end stop (rigid, inelastic); the controller clamps rope targets to [l_R_min, l_R_max] and spans its hoisting gain table over it",
    nominal: 8.5,
    min: 0.1,
    max: 100.0,
};
