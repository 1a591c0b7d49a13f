//! `variables!`: a model's variable table and typed value references, declared once.
//!
//! A value reference has the type of its variable ([`RealRef`], [`IntegerRef`],
//! [`BooleanRef`], [`EnumerationRef`]), so that [`crate::Values`] reads and writes a variable
//! only as what it is declared: `values.real(FEEDFORWARD)` on an Enumeration does not
//! compile. Declarations are built with the typed constructors of [`decl`], whose start
//! values have the variable's own type (`boolean(..).parameter(true)`).
//!
//! ```
//! use fmu::decl::*;
//! fmu::variables! {
//!     VARIABLES;
//!     GAIN: Real = real("gain", "1", "Gain").parameter(2.0);
//!     POINTS: Integer = integer("points", "Grid points").parameter(9).range(2, 200);
//! }
//! let v = fmu::Values::from_start(VARIABLES);
//! assert_eq!((v.real(GAIN), v.integer(POINTS)), (2.0, 9));
//! assert_eq!((GAIN.vr(), POINTS.vr()), (0, 1));
//! ```
//!
//! Reading an Integer as a Real does not compile:
//!
//! ```compile_fail
//! use fmu::decl::*;
//! fmu::variables! {
//!     VARIABLES;
//!     POINTS: Integer = integer("points", "Grid points").parameter(9);
//! }
//! let v = fmu::Values::from_start(VARIABLES);
//! let _ = v.real(POINTS);
//! ```
//!
//! Nor does a table where two variables share a value reference (or one leaves a gap):
//!
//! ```compile_fail
//! use fmu::decl::*;
//! fmu::variables! {
//!     VARIABLES;
//!     A: Real = real("a", "1", "").parameter(1.0);
//!     B @ 0: Real = real("b", "1", "").parameter(1.0);
//! }
//! let _ = VARIABLES;
//! ```

use model_description::{Kind, Variable};

macro_rules! value_ref {
    ($(#[$doc:meta])* $name:ident, $what:literal, $matches:expr) => {
        $(#[$doc])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub struct $name(u32);

        impl $name {
            /// The reference of value reference `vr` (for `variables!`; a model names its
            /// variables by the constants it declares).
            pub const fn new(vr: u32) -> Self {
                $name(vr)
            }

            /// The value reference as published in modelDescription.xml.
            pub const fn vr(self) -> u32 {
                self.0
            }

            /// `N` consecutive references from `first` (a group in `variables!`).
            pub const fn consecutive<const N: usize>(first: u32) -> [Self; N] {
                let mut refs = [$name(first); N];
                let mut i = 0;
                while i < N {
                    refs[i] = $name(first + i as u32);
                    i += 1;
                }
                refs
            }

            /// The reference of the variable called `name` in `table`, if it is one of this
            /// type (for code that maps names to variables, e.g. a C configuration struct).
            pub fn named(table: &[Variable], name: &str) -> Option<Self> {
                let is = $matches;
                table.iter().find(|v| v.name == name && is(v)).map(|v| $name(v.value_reference))
            }
        }

        impl From<$name> for u32 {
            fn from(r: $name) -> u32 {
                r.0
            }
        }

        impl std::fmt::Display for $name {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                write!(f, concat!($what, " {}"), self.0)
            }
        }
    };
}

value_ref!(
    /// The value reference of a Real variable.
    RealRef,
    "Real",
    |v: &Variable| v.kind == Kind::Real
);
value_ref!(
    /// The value reference of an Integer variable (not an Enumeration).
    IntegerRef,
    "Integer",
    |v: &Variable| v.kind == Kind::Integer && v.enumeration.is_none()
);
value_ref!(
    /// The value reference of a Boolean variable.
    BooleanRef,
    "Boolean",
    |v: &Variable| v.kind == Kind::Boolean
);
value_ref!(
    /// The value reference of an Enumeration variable (an Integer to the FMI functions).
    EnumerationRef,
    "Enumeration",
    |v: &Variable| v.kind == Kind::Integer && v.enumeration.is_some()
);

/// Typed declarations: one builder per variable type, whose start values and ranges have
/// that type. `variables!` turns them into the [`Variable`] table.
pub mod decl {
    use model_description::{EnumerationType, Variable};

    macro_rules! common {
        ($name:ident) => {
            impl $name {
                /// The declaration as the table holds it.
                pub const fn variable(self) -> Variable {
                    self.0
                }

                /// An output the model computes (no start value).
                pub const fn output(self) -> Self {
                    $name(self.0.output())
                }

                /// An output whose initial value depends on parameters and start values
                /// only, never on an input.
                pub const fn initially_from_parameters(self) -> Self {
                    $name(self.0.initially_from_parameters())
                }

                /// A parameter that may also change between communication steps.
                pub const fn tunable(self) -> Self {
                    $name(self.0.tunable())
                }
            }
        };
    }

    /// A Real variable.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Real(Variable);
    /// An Integer variable.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Integer(Variable);
    /// A Boolean variable.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Boolean(Variable);
    /// An Enumeration variable.
    #[derive(Clone, Copy, Debug, PartialEq)]
    pub struct Enumeration(Variable);
    common!(Real);
    common!(Integer);
    common!(Boolean);
    common!(Enumeration);

    /// A Real variable with a unit (`"1"` for a dimensionless one).
    pub const fn real(name: &'static str, unit: &'static str, description: &'static str) -> Real {
        Real(Variable::real(name, unit, description))
    }

    pub const fn integer(name: &'static str, description: &'static str) -> Integer {
        Integer(Variable::integer(name, description))
    }

    pub const fn boolean(name: &'static str, description: &'static str) -> Boolean {
        Boolean(Variable::boolean(name, description))
    }

    /// An Enumeration variable of a declared type; its range is that of the items' values.
    pub const fn enumeration(
        name: &'static str,
        declared_type: &'static EnumerationType,
        description: &'static str,
    ) -> Enumeration {
        Enumeration(Variable::enumeration(name, declared_type, description))
    }

    impl Real {
        /// A fixed parameter: set before initialisation ends, constant afterwards.
        pub const fn parameter(self, start: f64) -> Self {
            Real(self.0.parameter(start))
        }

        /// An input with the value it holds until the master sets it.
        pub const fn input(self, start: f64) -> Self {
            Real(self.0.input(start))
        }

        /// Inclusive bounds; the FMI layer refuses values outside them.
        pub const fn range(self, min: f64, max: f64) -> Self {
            Real(self.0.range(min, max))
        }

        pub const fn min(self, min: f64) -> Self {
            Real(self.0.min(min))
        }

        pub const fn max(self, max: f64) -> Self {
            Real(self.0.max(max))
        }

        pub const fn display_unit(self, unit: &'static str) -> Self {
            Real(self.0.display_unit(unit))
        }

        /// The time derivative of the continuous state `state` (Model Exchange).
        pub const fn derivative_of(self, state: crate::RealRef) -> Self {
            Real(self.0.derivative_of(state.vr()))
        }
    }

    impl Integer {
        pub const fn parameter(self, start: i32) -> Self {
            Integer(self.0.parameter(start as f64))
        }

        pub const fn input(self, start: i32) -> Self {
            Integer(self.0.input(start as f64))
        }

        pub const fn range(self, min: i32, max: i32) -> Self {
            Integer(self.0.range(min as f64, max as f64))
        }
    }

    impl Boolean {
        pub const fn parameter(self, start: bool) -> Self {
            Boolean(self.0.parameter(start as u8 as f64))
        }

        pub const fn input(self, start: bool) -> Self {
            Boolean(self.0.input(start as u8 as f64))
        }
    }

    impl Enumeration {
        /// A parameter starting at the item of value `start` (checked against the items
        /// when the table is built).
        pub const fn parameter(self, start: i32) -> Self {
            Enumeration(self.0.parameter(start as f64))
        }
    }
}

/// A slot of the table being built before `variables!` fills it.
#[doc(hidden)]
pub const UNFILLED: Variable = Variable::real("", "", "");

/// Puts `var` at value reference `vr` of `table` (used by `variables!`, at compile time):
/// two variables with one value reference, or one beyond the table, fail the build.
#[doc(hidden)]
pub const fn place(table: &mut [Variable], filled: &mut [bool], vr: u32, var: Variable) {
    let i = vr as usize;
    assert!(i < table.len(), "variables!: a value reference lies beyond the table (numbers must be 0..n)");
    assert!(!filled[i], "variables!: two variables have the same value reference");
    if let Some(e) = var.enumeration {
        if let Some(start) = var.start {
            let mut k = 0;
            while k < e.items.len() && e.items[k].value as f64 != start {
                k += 1;
            }
            assert!(k < e.items.len(), "variables!: an Enumeration starts at a value that is none of its items");
        }
    }
    filled[i] = true;
    table[i] = var.with_value_reference(vr);
}

/// Fails the build if a value reference below the table's length has no variable.
#[doc(hidden)]
pub const fn all_placed(filled: &[bool]) {
    let mut i = 0;
    while i < filled.len() {
        assert!(filled[i], "variables!: a value reference has no variable (numbers must be 0..n without gaps)");
        i += 1;
    }
}

#[doc(hidden)]
#[macro_export]
macro_rules! __value_ref_type {
    (Real) => {
        $crate::RealRef
    };
    (Integer) => {
        $crate::IntegerRef
    };
    (Boolean) => {
        $crate::BooleanRef
    };
    (Enumeration) => {
        $crate::EnumerationRef
    };
}

/// Declares a model's variables once: a typed value reference constant per variable and
/// the table `$table`, ordered by value reference, with the value references filled in.
///
/// Value references are numbered like the constants of a C `enum`: a variable takes the
/// number after the previous one unless it names its own (`NAME @ 23: ...`). Published
/// numbers stay as they are when a variable is added at the end, or with an explicit
/// number into a gap; the table must use every number from 0 to its length (checked at
/// compile time).
///
/// A group declares several variables of one type from an array of declarations (e.g. a
/// list shared between models) and gives an array of references, consecutive or listed.
///
/// ```ignore
/// use fmu::decl::*;
/// fmu::variables! {
///     pub VARIABLES;
///     TAU_MT: Real = real("tau_MT", "N.m", "Trolley motor torque").input(0.0);
///     MEASUREMENTS: [Real; 8] = crane_interface::outputs(&crane_interface::MEASUREMENTS);
///     M_L @ 23: Real = real("m_L", "kg", "Load mass").parameter(930.0).range(1.0, 1e5);
///     SHARED @ [18, 19, 24]: [Real; 3] = some_declarations();
///     ENABLED: Boolean = boolean("enabled", "Switch").parameter(true);
/// }
/// ```
#[macro_export]
macro_rules! variables {
    ($vis:vis $table:ident; $($entries:tt)+) => {
        $crate::variables!(@refs $vis [0u32] $($entries)+);
        $vis const $table: &[$crate::Variable] = &{
            const N: usize = $crate::variables!(@count [0usize] $($entries)+);
            let mut table = [$crate::variables::UNFILLED; N];
            let mut filled = [false; N];
            $crate::variables!(@place table filled $($entries)+);
            $crate::variables::all_placed(&filled);
            table
        };
    };

    // The reference constants, numbered from `$next` on.
    (@refs $vis:vis [$next:expr]) => {};
    (@refs $vis:vis [$next:expr] $(#[$doc:meta])* $id:ident @ [$($vr:literal),+ $(,)?] : [$kind:ident; $n:literal] = $decl:expr; $($rest:tt)*) => {
        $(#[$doc])* $vis const $id: [$crate::__value_ref_type!($kind); $n] = [$(<$crate::__value_ref_type!($kind)>::new($vr)),+];
        $crate::variables!(@refs $vis [$id[$n - 1].vr() + 1] $($rest)*);
    };
    (@refs $vis:vis [$next:expr] $(#[$doc:meta])* $id:ident : [$kind:ident; $n:literal] = $decl:expr; $($rest:tt)*) => {
        $(#[$doc])* $vis const $id: [$crate::__value_ref_type!($kind); $n] = <$crate::__value_ref_type!($kind)>::consecutive::<$n>($next);
        $crate::variables!(@refs $vis [$id[$n - 1].vr() + 1] $($rest)*);
    };
    (@refs $vis:vis [$next:expr] $(#[$doc:meta])* $id:ident @ $vr:literal : $kind:ident = $decl:expr; $($rest:tt)*) => {
        $(#[$doc])* $vis const $id: $crate::__value_ref_type!($kind) = <$crate::__value_ref_type!($kind)>::new($vr);
        $crate::variables!(@refs $vis [$id.vr() + 1] $($rest)*);
    };
    (@refs $vis:vis [$next:expr] $(#[$doc:meta])* $id:ident : $kind:ident = $decl:expr; $($rest:tt)*) => {
        $(#[$doc])* $vis const $id: $crate::__value_ref_type!($kind) = <$crate::__value_ref_type!($kind)>::new($next);
        $crate::variables!(@refs $vis [$id.vr() + 1] $($rest)*);
    };

    // The number of variables.
    (@count [$n:expr]) => { $n };
    (@count [$n:expr] $(#[$doc:meta])* $id:ident $(@ [$($vr:literal),+ $(,)?])? : [$kind:ident; $len:literal] = $decl:expr; $($rest:tt)*) => {
        $crate::variables!(@count [$n + $len] $($rest)*)
    };
    (@count [$n:expr] $(#[$doc:meta])* $id:ident $(@ $vr:literal)? : $kind:ident = $decl:expr; $($rest:tt)*) => {
        $crate::variables!(@count [$n + 1] $($rest)*)
    };

    // Each declaration at its value reference; the declaration's type must be the one named.
    (@place $t:ident $f:ident) => {};
    (@place $t:ident $f:ident $(#[$doc:meta])* $id:ident $(@ [$($vr:literal),+ $(,)?])? : [$kind:ident; $len:literal] = $decl:expr; $($rest:tt)*) => {
        let decls: [$crate::decl::$kind; $len] = $decl;
        let mut i = 0;
        while i < $len {
            $crate::variables::place(&mut $t, &mut $f, $id[i].vr(), decls[i].variable());
            i += 1;
        }
        $crate::variables!(@place $t $f $($rest)*);
    };
    (@place $t:ident $f:ident $(#[$doc:meta])* $id:ident $(@ $vr:literal)? : $kind:ident = $decl:expr; $($rest:tt)*) => {
        let decl: $crate::decl::$kind = $decl;
        $crate::variables::place(&mut $t, &mut $f, $id.vr(), decl.variable());
        $crate::variables!(@place $t $f $($rest)*);
    };
}

/// Reading a value, or a group of values, of a model's variables by their references: the
/// fields of a [`record!`](crate::record).
pub trait FromValues<R>: Sized {
    fn from_values(values: &crate::Values, r: R) -> Self;
}

impl FromValues<RealRef> for f64 {
    fn from_values(values: &crate::Values, r: RealRef) -> f64 {
        values.real(r)
    }
}

impl FromValues<IntegerRef> for i32 {
    fn from_values(values: &crate::Values, r: IntegerRef) -> i32 {
        values.integer(r)
    }
}

impl FromValues<EnumerationRef> for i32 {
    fn from_values(values: &crate::Values, r: EnumerationRef) -> i32 {
        values.enumeration(r)
    }
}

impl FromValues<BooleanRef> for bool {
    fn from_values(values: &crate::Values, r: BooleanRef) -> bool {
        values.boolean(r)
    }
}

impl<const N: usize> FromValues<[RealRef; N]> for [f64; N] {
    fn from_values(values: &crate::Values, r: [RealRef; N]) -> [f64; N] {
        r.map(|r| values.real(r))
    }
}

/// A struct whose fields are read from a model's variables: the declaration names each
/// field's type and the reference (or group of references) it comes from, and the macro
/// writes the struct and `from_values`, so that a parameter added to the model is one
/// line here beside its declaration.
///
/// ```ignore
/// fmu::record! {
///     /// The plant's physical parameters.
///     pub struct CraneParameters {
///         pub mechanics: crane_interface::Mechanics = MECHANICS,
///         pub m_L: f64 = M_L,
///     }
/// }
/// ```
#[macro_export]
macro_rules! record {
    ($(#[$meta:meta])* $vis:vis struct $name:ident {
        $($(#[$fmeta:meta])* $fvis:vis $field:ident: $ty:ty = $source:expr),+ $(,)?
    }) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq)]
        $vis struct $name {
            $($(#[$fmeta])* $fvis $field: $ty,)+
        }

        impl $name {
            /// The fields from the variables' current values.
            pub fn from_values(values: &$crate::Values) -> Self {
                $name { $($field: <$ty as $crate::variables::FromValues<_>>::from_values(values, $source)),+ }
            }
        }
    };
}
