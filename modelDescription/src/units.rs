//! The units the project's models may use, with their SI base-unit exponents, so that
//! `<UnitDefinitions>` is complete and an importer can convert between them.

/// Exponents of kg, m, s, A, K, mol, cd, rad (FMI 2.0 `BaseUnit` attributes) and the factor
/// to SI.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct UnitDefinition {
    pub name: &'static str,
    pub kg: i8,
    pub m: i8,
    pub s: i8,
    pub rad: i8,
    pub display_units: &'static [DisplayUnit],
}

/// `display value = factor * value + offset`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
}

const DEGREES_PER_RADIAN: f64 = 180.0 / std::f64::consts::PI;

const fn unit(name: &'static str, kg: i8, m: i8, s: i8, rad: i8) -> UnitDefinition {
    UnitDefinition { name, kg, m, s, rad, display_units: &[] }
}

/// Every unit a variable may name. A unit outside this table is a declaration error that
/// the writer reports instead of producing an incomplete `UnitDefinitions`.
pub const UNITS: &[UnitDefinition] = &[
    unit("1", 0, 0, 0, 0),
    unit("1/s", 0, 0, -1, 0),
    unit("J", 1, 2, -2, 0),
    unit("N", 1, 1, -2, 0),
    unit("N.m", 1, 2, -2, 0),
    unit("N.s/m", 1, 0, -1, 0),
    unit("N.s/rad", 1, 1, -1, -1),
    unit("N/(m.s)", 1, 0, -3, 0),
    unit("N/(rad.s)", 1, 1, -3, -1),
    unit("N/m", 1, 0, -2, 0),
    unit("N/rad", 1, 1, -2, -1),
    unit("kg", 1, 0, 0, 0),
    unit("kg.m2", 1, 2, 0, 0),
    unit("m", 0, 1, 0, 0),
    unit("m.s", 0, 1, 1, 0),
    unit("m/s", 0, 1, -1, 0),
    unit("m/s2", 0, 1, -2, 0),
    unit("m/s3", 0, 1, -3, 0),
    unit("m/s4", 0, 1, -4, 0),
    UnitDefinition {
        name: "rad",
        kg: 0,
        m: 0,
        s: 0,
        rad: 1,
        display_units: &[DisplayUnit { name: "deg", factor: DEGREES_PER_RADIAN }],
    },
    UnitDefinition {
        name: "rad.s",
        kg: 0,
        m: 0,
        s: 1,
        rad: 1,
        display_units: &[DisplayUnit { name: "deg.s", factor: DEGREES_PER_RADIAN }],
    },
    unit("rad/m", 0, -1, 0, 1),
    UnitDefinition {
        name: "rad/s",
        kg: 0,
        m: 0,
        s: -1,
        rad: 1,
        display_units: &[DisplayUnit { name: "deg/s", factor: DEGREES_PER_RADIAN }],
    },
    unit("rad/s2", 0, 0, -2, 1),
    unit("s", 0, 0, 1, 0),
];

pub fn lookup(name: &str) -> Option<&'static UnitDefinition> {
    UNITS.iter().find(|u| u.name == name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_names_are_unique_and_sorted() {
        for pair in UNITS.windows(2) {
            assert!(pair[0].name < pair[1].name, "{} / {}", pair[0].name, pair[1].name);
        }
    }

    #[test]
    fn torque_is_force_times_length() {
        let n = lookup("N").unwrap();
        let nm = lookup("N.m").unwrap();
        assert_eq!((nm.kg, nm.m, nm.s), (n.kg, n.m + 1, n.s));
    }
}
