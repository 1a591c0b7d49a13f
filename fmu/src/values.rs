//! The values of a model's variables, indexed by value reference. Allocated once at
//! instantiation; models read inputs and parameters and write outputs here.

use model_description::{Kind, Variable};

use crate::variables::{BooleanRef, EnumerationRef, IntegerRef, RealRef};

/// A value read by value reference alone ([`Values::raw`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum RawValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
}

impl RawValue {
    /// The bits that identify the value exactly (a key of parameter values).
    pub fn bits(self) -> u64 {
        match self {
            RawValue::Real(x) => x.to_bits(),
            RawValue::Integer(i) => i as u64,
            RawValue::Boolean(b) => b as u64,
        }
    }
}

#[derive(Clone, Debug, PartialEq)]
pub struct Values {
    reals: Box<[f64]>,
    integers: Box<[i32]>,
    booleans: Box<[bool]>,
}

impl Values {
    /// Every variable at its start value (0 where it has none).
    pub fn from_start(variables: &[Variable]) -> Self {
        let n = variables.len();
        let mut v = Values {
            reals: vec![0.0; n].into_boxed_slice(),
            integers: vec![0; n].into_boxed_slice(),
            booleans: vec![false; n].into_boxed_slice(),
        };
        for (i, var) in variables.iter().enumerate() {
            let s = var.start.unwrap_or(0.0);
            match var.kind {
                Kind::Real => v.reals[i] = s,
                Kind::Integer => v.integers[i] = s as i32,
                Kind::Boolean => v.booleans[i] = s != 0.0,
            }
        }
        v
    }

    /// A Real variable's value.
    #[inline]
    pub fn real(&self, r: RealRef) -> f64 {
        self.reals[r.vr() as usize]
    }

    #[inline]
    pub fn set_real(&mut self, r: RealRef, x: f64) {
        self.reals[r.vr() as usize] = x;
    }

    #[inline]
    pub fn integer(&self, r: IntegerRef) -> i32 {
        self.integers[r.vr() as usize]
    }

    #[inline]
    pub fn set_integer(&mut self, r: IntegerRef, x: i32) {
        self.integers[r.vr() as usize] = x;
    }

    /// An Enumeration variable's value (the item's value).
    #[inline]
    pub fn enumeration(&self, r: EnumerationRef) -> i32 {
        self.integers[r.vr() as usize]
    }

    #[inline]
    pub fn set_enumeration(&mut self, r: EnumerationRef, x: i32) {
        self.integers[r.vr() as usize] = x;
    }

    #[inline]
    pub fn boolean(&self, r: BooleanRef) -> bool {
        self.booleans[r.vr() as usize]
    }

    #[inline]
    pub fn set_boolean(&mut self, r: BooleanRef, x: bool) {
        self.booleans[r.vr() as usize] = x;
    }

    /// The value of the variable with value reference `vr` as an `f64`, read as its
    /// declared kind: for code that walks a variable table (the FMI layer, state keys).
    /// Models name their variables by typed references.
    pub fn raw(&self, vr: u32, kind: Kind) -> RawValue {
        let i = vr as usize;
        match kind {
            Kind::Real => RawValue::Real(self.reals[i]),
            Kind::Integer => RawValue::Integer(self.integers[i]),
            Kind::Boolean => RawValue::Boolean(self.booleans[i]),
        }
    }

    #[inline]
    pub(crate) fn real_at(&self, vr: u32) -> f64 {
        self.reals[vr as usize]
    }

    #[inline]
    pub(crate) fn set_real_at(&mut self, vr: u32, x: f64) {
        self.reals[vr as usize] = x;
    }

    #[inline]
    pub(crate) fn integer_at(&self, vr: u32) -> i32 {
        self.integers[vr as usize]
    }

    #[inline]
    pub(crate) fn set_integer_at(&mut self, vr: u32, x: i32) {
        self.integers[vr as usize] = x;
    }

    #[inline]
    pub(crate) fn boolean_at(&self, vr: u32) -> bool {
        self.booleans[vr as usize]
    }

    #[inline]
    pub(crate) fn set_boolean_at(&mut self, vr: u32, x: bool) {
        self.booleans[vr as usize] = x;
    }

    pub(crate) fn write(&self, w: &mut crate::StateWriter) {
        w.u64(self.reals.len() as u64);
        for &x in self.reals.iter() {
            w.f64(x);
        }
        for &x in self.integers.iter() {
            w.i64(x as i64);
        }
        for &x in self.booleans.iter() {
            w.bool(x);
        }
    }

    pub(crate) fn read(&mut self, r: &mut crate::StateReader) -> Result<(), crate::StateError> {
        if r.u64()? != self.reals.len() as u64 {
            return Err(crate::StateError::Mismatch("number of variables"));
        }
        for x in self.reals.iter_mut() {
            *x = r.f64()?;
        }
        for x in self.integers.iter_mut() {
            *x = i32::try_from(r.i64()?).map_err(|_| crate::StateError::Mismatch("integer value"))?;
        }
        for x in self.booleans.iter_mut() {
            *x = r.bool()?;
        }
        Ok(())
    }
}
