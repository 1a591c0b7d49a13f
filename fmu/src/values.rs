//! The values of a model's variables, indexed by value reference. Allocated once at
//! instantiation; models read inputs and parameters and write outputs here.

use model_description::{Kind, Variable};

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

    #[inline]
    pub fn real(&self, vr: u32) -> f64 {
        self.reals[vr as usize]
    }

    #[inline]
    pub fn set_real(&mut self, vr: u32, x: f64) {
        self.reals[vr as usize] = x;
    }

    #[inline]
    pub fn integer(&self, vr: u32) -> i32 {
        self.integers[vr as usize]
    }

    #[inline]
    pub fn set_integer(&mut self, vr: u32, x: i32) {
        self.integers[vr as usize] = x;
    }

    #[inline]
    pub fn boolean(&self, vr: u32) -> bool {
        self.booleans[vr as usize]
    }

    #[inline]
    pub fn set_boolean(&mut self, vr: u32, x: bool) {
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
