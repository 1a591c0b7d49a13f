//! The crane's interface, declared once: the measurement signals that the plant outputs
//! and the controller reads, and the model parameters that both declare. The plant and
//! the controller build their variable tables from these declarations (`fmu::variables!`
//! groups), so names, units, descriptions, nominal values and ranges cannot drift apart;
//! a runner wires the FMUs by [`MEASUREMENTS`]' names.
//!
//! ```
//! let names: Vec<&str> = crane_interface::MEASUREMENTS.iter().map(|s| s.name).collect();
//! assert_eq!(names.len(), 8);
//! ```
#![allow(non_snake_case)]

use fmu::decl::{real, Real};

pub use crane_friction::Friction;

/// A signal the plant measures and the controller reads.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Signal {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    /// The range a reader accepts (the controller refuses a measurement outside it).
    pub min: f64,
    pub max: f64,
}

impl Signal {
    /// The signal as a computed output (the plant's).
    pub const fn output(&self) -> Real {
        real(self.name, self.unit, self.description).output()
    }

    /// The signal as an input, 0 until set, refused outside its range (the controller's).
    pub const fn input(&self) -> Real {
        real(self.name, self.unit, self.description).input(0.0).range(self.min, self.max)
    }
}

/// One model parameter with its nominal value (docs/model-and-control.md, section 1) and admissible range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Parameter {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub nominal: f64,
    pub min: f64,
    pub max: f64,
}

impl Parameter {
    /// The parameter as a fixed parameter starting at its nominal value.
    pub const fn parameter(&self) -> Real {
        real(self.name, self.unit, self.description).parameter(self.nominal).range(self.min, self.max)
    }

    /// The same quantity as an input (e.g. measured by the plant and read by the
    /// controller), starting at the nominal value, with the description of that role.
    pub const fn input(&self, description: &'static str) -> Real {
        real(self.name, self.unit, description).input(self.nominal).range(self.min, self.max)
    }
}

/// The measurements: the generalised coordinates q = [y_T, φ_R, b_C, φ_L] (the first
/// [`COORDINATES`]) and their rates q̇ in the same order.
pub const MEASUREMENTS: [Signal; 8] = [
    Signal { name: "y_T", unit: "m", description: "Trolley position y_T (encoder)", min: -1e4, max: 1e4 },
    Signal {
        name: "phi_R",
        unit: "rad",
        description: "Rope angle phi_R from the vertical (encoder)",
        min: -1.5,
        max: 1.5,
    },
    Signal {
        name: "b_C",
        unit: "m",
        description: "Carriage displacement b_C of the orientation unit (encoder)",
        min: -10.0,
        max: 10.0,
    },
    Signal { name: "phi_L", unit: "rad", description: "Absolute load angle phi_L (encoder)", min: -1.5, max: 1.5 },
    Signal { name: "v_T", unit: "m/s", description: "Trolley velocity dy_T/dt", min: -100.0, max: 100.0 },
    Signal { name: "omega_R", unit: "rad/s", description: "Rope angular velocity dphi_R/dt", min: -100.0, max: 100.0 },
    Signal { name: "v_C", unit: "m/s", description: "Carriage velocity db_C/dt", min: -100.0, max: 100.0 },
    Signal { name: "omega_L", unit: "rad/s", description: "Load angular velocity dphi_L/dt", min: -100.0, max: 100.0 },
];

/// The number of generalised coordinates: `MEASUREMENTS[..COORDINATES]` is q, the rest q̇.
pub const COORDINATES: usize = 4;

/// q and q̇ of a measurement vector ordered as [`MEASUREMENTS`].
pub fn split(m: [f64; 8]) -> ([f64; 4], [f64; 4]) {
    ([m[0], m[1], m[2], m[3]], [m[4], m[5], m[6], m[7]])
}

/// The measurement vector of q and q̇, ordered as [`MEASUREMENTS`].
pub fn join(q: [f64; 4], qd: [f64; 4]) -> [f64; 8] {
    [q[0], q[1], q[2], q[3], qd[0], qd[1], qd[2], qd[3]]
}

/// `pub const fn $name(items: &[T; N]) -> [Real; N]` giving `$each` of every item (a const
/// fn cannot take a closure).
macro_rules! declarations_of {
    ($(#[$meta:meta])* $name:ident($item:ty) => |$x:ident| $each:expr) => {
        $(#[$meta])*
        pub const fn $name<const N: usize>(items: &[$item; N]) -> [Real; N] {
            let mut out = [real("", "", ""); N];
            let mut i = 0;
            while i < N {
                let $x = &items[i];
                out[i] = $each;
                i += 1;
            }
            out
        }
    };
}

declarations_of!(
    /// The plant's outputs of these signals: measured from its state, which initially
    /// follows from parameters alone.
    outputs(Signal) => |s| s.output().initially_from_parameters()
);
declarations_of!(
    /// The controller's inputs of these signals.
    inputs(Signal) => |s| s.input()
);
declarations_of!(
    /// Fixed parameters at their nominal values.
    parameters(Parameter) => |p| p.parameter()
);

/// A set of parameters declared once: a struct with a field per parameter, the
/// declarations in field order, the nominal values, and the struct from values in that
/// order.
macro_rules! parameter_set {
    ($(#[$meta:meta])* $name:ident [$n:literal] {
        $($field:ident: $unit:literal, $description:literal, $nominal:expr, [$min:expr, $max:expr];)+
    }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        pub struct $name {
            $(#[doc = $description] pub $field: f64,)+
        }

        impl $name {
            /// The declarations, in the order of the fields.
            pub const PARAMETERS: [Parameter; $n] = [$(Parameter {
                name: stringify!($field),
                unit: $unit,
                description: $description,
                nominal: $nominal,
                min: $min,
                max: $max,
            }),+];

            /// Every field at its nominal value.
            pub const NOMINAL: $name = $name { $($field: $nominal),+ };

            /// The fixed parameters a model declares for this set (a `variables!` group).
            pub const fn declarations() -> [Real; $n] {
                parameters(&Self::PARAMETERS)
            }

            /// The set from values in the order of [`Self::PARAMETERS`].
            pub const fn from_array(values: [f64; $n]) -> $name {
                let [$($field),+] = values;
                $name { $($field),+ }
            }
        }

        impl fmu::FromValues<[fmu::RealRef; $n]> for $name {
            fn from_values(values: &fmu::Values, refs: [fmu::RealRef; $n]) -> $name {
                $name::from_array(refs.map(|r| values.real(r)))
            }
        }
    };
}

parameter_set! {
    /// The crane's mechanical parameters in the paper's symbols (SI units), except the
    /// operating point, load mass and rope length ([`LOAD_MASS`], [`ROPE_LENGTH`]).
    Mechanics [10] {
        m_T: "kg", "Trolley mass with hoist", 1500.0, [1.0, 1e6];
        J_MT: "kg.m2", "Moment of inertia of the trolley drive", 0.02, [0.0, 1e3];
        k_GT: "rad/m", "Gear transmission ratio of the trolley drive (motor angle per travel)", 150.0, [1e-3, 1e5];
        J_MC: "kg.m2", "Moment of inertia of the carriage drive", 0.002, [0.0, 1e3];
        k_GC: "rad/m", "Gear transmission ratio of the carriage drive (spindle)", 628.0, [1e-3, 1e5];
        J_Lx: "kg.m2", "Moment of inertia of the load about its centre of gravity (x axis)", 250.0, [1.0, 1e6];
        s_L: "m", "Offset of the load's centre of gravity below the rope end", 0.6, [0.0, 10.0];
        d_T: "N.s/m", "Viscous damping of the trolley drive", 500.0, [0.0, 1e6];
        d_C: "N.s/m", "Viscous damping of the carriage drive", 1000.0, [0.0, 1e6];
        g: "m/s2", "Gravitational acceleration", 9.81, [0.1, 100.0];
    }
}

parameter_set! {
    /// The drive friction of both drives, F(v) = (F_coulomb + (F_static − F_coulomb)
    /// exp(−(v/v_stribeck)²)) tanh(v/v_friction_reg): what the plant simulates and the
    /// controller's friction feedforward assumes.
    DriveFriction [7] {
        F_coulomb_T: "N", "Coulomb friction of the trolley drive", 250.0, [0.0, 1e5];
        F_static_T: "N", "Static (breakaway) friction of the trolley drive", 350.0, [0.0, 1e5];
        v_stribeck_T: "m/s", "Stribeck velocity of the trolley drive", 0.02, [1e-6, 10.0];
        F_coulomb_C: "N", "Coulomb friction of the carriage drive", 150.0, [0.0, 1e5];
        F_static_C: "N", "Static (breakaway) friction of the carriage drive", 250.0, [0.0, 1e5];
        v_stribeck_C: "m/s", "Stribeck velocity of the carriage drive", 0.005, [1e-6, 10.0];
        v_friction_reg: "m/s", "Regularisation velocity of the friction sign (tanh); smaller is stiffer", 0.001, [1e-6, 1.0];
    }
}

impl DriveFriction {
    /// The friction laws of the trolley and the carriage drive.
    pub fn drives(&self) -> [Friction; 2] {
        [
            Friction {
                coulomb: self.F_coulomb_T,
                static_: self.F_static_T,
                stribeck_velocity: self.v_stribeck_T,
                regularisation_velocity: self.v_friction_reg,
            },
            Friction {
                coulomb: self.F_coulomb_C,
                static_: self.F_static_C,
                stribeck_velocity: self.v_stribeck_C,
                regularisation_velocity: self.v_friction_reg,
            },
        ]
    }

    /// (Coulomb, static) of each drive, by parameter name: static friction must be at least
    /// the Coulomb friction.
    pub const COULOMB_STATIC: [(usize, usize); 2] = [(0, 1), (3, 4)];
}

/// The load mass: a parameter of the plant, the scheduling input of the controller.
pub const LOAD_MASS: Parameter =
    Parameter { name: "m_L", unit: "kg", description: "Load mass", nominal: 930.0, min: 1.0, max: 1e5 };

/// The rope length: a parameter of the plant, the scheduling input of the controller.
pub const ROPE_LENGTH: Parameter =
    Parameter { name: "l_R0", unit: "m", description: "Rope length", nominal: 4.85, min: 0.1, max: 100.0 };

/// The position encoders' count on y_T and b_C: the plant quantises those outputs to it, the
/// controller's positions between counts stay within half a count of what it reads.
pub const ENCODER_RESOLUTION_POSITION: Parameter = Parameter {
    name: "encoder_resolution_position",
    unit: "m",
    description: "Count of the y_T and b_C encoders: the plant quantises these outputs to it (round to the nearest count); the controller keeps its positions between counts within half a count of the reading (0: exact, not used)",
    nominal: 0.0,
    min: 0.0,
    max: 0.1,
};

/// The angle encoders' count on φ_R and φ_L (as [`ENCODER_RESOLUTION_POSITION`]).
pub const ENCODER_RESOLUTION_ANGLE: Parameter = Parameter {
    name: "encoder_resolution_angle",
    unit: "rad",
    description: "Count of the phi_R and phi_L encoders: the plant quantises these outputs to it (round to the nearest count); the controller keeps its angles between counts within half a count of the reading (0: exact, not used)",
    nominal: 0.0,
    min: 0.0,
    max: 0.1,
};

mod hoist;
pub use hoist::{HoistDrive, HOIST, ROPE_LENGTH_MAX, ROPE_LENGTH_MIN, ROPE_SPEED};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_nominal_values_lie_in_their_ranges() {
        let params = Mechanics::PARAMETERS
            .iter()
            .chain(&DriveFriction::PARAMETERS)
            .chain(&HoistDrive::PARAMETERS)
            .chain([&LOAD_MASS, &ROPE_LENGTH, &ENCODER_RESOLUTION_POSITION, &ENCODER_RESOLUTION_ANGLE]);
        let mut names: Vec<&str> = MEASUREMENTS.iter().chain([&ROPE_SPEED]).map(|s| s.name).collect();
        names.push(HOIST.variable().name);
        for p in params {
            assert!(p.min <= p.nominal && p.nominal <= p.max, "{}", p.name);
            names.push(p.name);
        }
        let n = names.len();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), n, "a name is declared twice");
        for s in &MEASUREMENTS {
            assert!(s.min < 0.0 && 0.0 < s.max, "{}: the input's start value 0 lies in its range", s.name);
        }
    }

    #[test]
    fn the_structs_read_their_fields_in_declaration_order() {
        let values: [f64; 10] = std::array::from_fn(|i| i as f64);
        let m = Mechanics::from_array(values);
        assert_eq!((m.m_T, m.k_GT, m.g), (0.0, 2.0, 9.0));
        assert_eq!(Mechanics::from_array(Mechanics::PARAMETERS.map(|p| p.nominal)), Mechanics::NOMINAL);
        let f = DriveFriction::NOMINAL;
        for (c, s) in DriveFriction::COULOMB_STATIC {
            assert!(DriveFriction::PARAMETERS[c].name.starts_with("F_coulomb"));
            assert!(DriveFriction::PARAMETERS[s].name.starts_with("F_static"));
        }
        let [t, c] = f.drives();
        assert_eq!((t.coulomb, t.static_, c.stribeck_velocity), (f.F_coulomb_T, f.F_static_T, f.v_stribeck_C));
    }
}
