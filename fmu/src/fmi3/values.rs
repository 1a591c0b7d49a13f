//! The typed getters and setters of FMI 3.0 over the shared instance: Float64, Int32,
//! Boolean (a byte), Enumeration (fmi3Get/SetInt64), and the types these models have no
//! variable of.

use super::call::{enter3, fail3, with_instance3};
use super::machine::Fn3;
use super::types::*;
use crate::ffi::{slice, slice_mut};
use crate::instance::{Instance, SetValue};
use crate::machine::Function;
use crate::model::CoSimModel;
use crate::types::Status;
use crate::values::Values;
use model_description::Kind;

/// `fmi3Boolean` as it crosses the boundary: a byte, any non-zero value meaning true.
#[repr(transparent)]
#[derive(Clone, Copy, Default)]
pub(crate) struct Fmi3Bool(pub u8);

impl SetValue for Fmi3Bool {
    const KIND: Kind = Kind::Boolean;
    fn as_f64(self) -> f64 {
        (self.0 != 0) as u8 as f64
    }
    fn store(self, values: &mut Values, vr: u32) {
        values.set_boolean_at(vr, self.0 != 0)
    }
    fn load(values: &Values, vr: u32) -> Self {
        Fmi3Bool(values.boolean_at(vr) as u8)
    }
}

/// FMI 3.0 reads and writes an Enumeration with fmi3Get/SetInt64 and an Int32 with
/// fmi3Get/SetInt32, where FMI 2.0 has one Integer type for both: `Some(true)` asks that
/// every value reference be an enumeration, `Some(false)` that none be, `None` nothing.
fn enumerations_match<M: CoSimModel>(
    inst: &mut Instance<M>,
    f: Fn3,
    vrs: &[fmi3ValueReference],
    enumerations: Option<bool>,
) -> Result<(), Status> {
    let Some(want) = enumerations else { return Ok(()) };
    for &vr in vrs {
        if let Some(var) = M::VARIABLES.get(vr as usize) {
            if var.kind == Kind::Integer && var.enumeration.is_some() != want {
                inst.enter(Function::GetInteger)?;
                let (is, use_) = if want {
                    ("an Int32", "fmi3GetInt32/fmi3SetInt32")
                } else {
                    ("an Enumeration", "fmi3GetInt64/fmi3SetInt64")
                };
                return Err(fail3(inst, f, format_args!("value reference {vr} ({}) is {is}: use {use_}", var.name)));
            }
        }
    }
    Ok(())
}

/// An Enumeration value as FMI 3.0 passes it. The range check (the items' values) sees the
/// full 64-bit value, so that nothing outside `i32` is ever stored.
#[repr(transparent)]
#[derive(Clone, Copy, Default)]
pub(crate) struct Enum64(pub i64);

impl SetValue for Enum64 {
    const KIND: Kind = Kind::Integer;
    fn as_f64(self) -> f64 {
        self.0 as f64
    }
    fn store(self, values: &mut Values, vr: u32) {
        values.set_integer_at(vr, self.0 as i32)
    }
    fn load(values: &Values, vr: u32) -> Self {
        Enum64(values.integer_at(vr) as i64)
    }
}

/// What a typed getter or setter is: its FMI 3.0 function, the shared operation that
/// performs it, and the enumeration rule of [`enumerations_match`].
#[derive(Clone, Copy)]
pub(crate) struct Typed {
    f: Fn3,
    op: Function,
    enumerations: Option<bool>,
}

const fn typed(f: Fn3, op: Function, enumerations: Option<bool>) -> Typed {
    Typed { f, op, enumerations }
}

/// A typed getter. Every variable of these models is a scalar, so `nValues` equals
/// `nValueReferences`.
///
/// # Safety
/// `vr` points to `nvr` elements and `value` to `n_values`.
pub(crate) unsafe fn get_values<M: CoSimModel, T: SetValue>(
    c: fmi3Instance,
    Typed { f, op, enumerations }: Typed,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut T,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            if n_values != nvr {
                inst.enter(op)?;
                return Err(fail3(
                    inst,
                    f,
                    format_args!("nValues {n_values} differs from nValueReferences {nvr} (every variable is a scalar)"),
                ));
            }
            let (Some(vrs), Some(out)) = (slice(vr, nvr), slice_mut(value, nvr)) else {
                inst.enter(op)?;
                return Err(fail3(inst, f, "valueReferences or values is NULL with nValueReferences > 0"));
            };
            enumerations_match(inst, f, vrs, enumerations)?;
            inst.get(op, vrs, out)
        })
    }
}

/// A typed setter; see [`get_values`].
///
/// # Safety
/// `vr` points to `nvr` elements and `value` to `n_values`.
pub(crate) unsafe fn set_values<M: CoSimModel, T: SetValue>(
    c: fmi3Instance,
    Typed { f, op, enumerations }: Typed,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const T,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            if n_values != nvr {
                inst.enter(op)?;
                return Err(fail3(
                    inst,
                    f,
                    format_args!("nValues {n_values} differs from nValueReferences {nvr} (every variable is a scalar)"),
                ));
            }
            let (Some(vrs), Some(input)) = (slice(vr, nvr), slice(value, nvr)) else {
                inst.enter(op)?;
                return Err(fail3(inst, f, "valueReferences or values is NULL with nValueReferences > 0"));
            };
            enumerations_match(inst, f, vrs, enumerations)?;
            inst.set(op, vrs, input)
        })
    }
}

/// A getter or setter of a type this model has no variable of: correct only when it names
/// no variable. `values_ok` says whether the value array is present (or not needed).
///
/// # Safety
/// `vr` points to `nvr` elements.
pub unsafe fn no_variables_of_type<M: CoSimModel>(
    c: fmi3Instance,
    f: Fn3,
    type_name: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values_ok: bool,
) -> fmi3Status {
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            enter3(inst, f)?;
            let Some(vrs) = slice(vr, nvr) else {
                return Err(fail3(inst, f, "valueReferences is NULL with nValueReferences > 0"));
            };
            if nvr > 0 && !values_ok {
                return Err(fail3(inst, f, "values is NULL with nValueReferences > 0"));
            }
            match vrs.first() {
                None => Ok(Status::Ok),
                Some(&vr) => Err(match M::VARIABLES.get(vr as usize) {
                    Some(var) => fail3(
                        inst,
                        f,
                        format_args!("value reference {vr} ({}) is not a {type_name} (this model has none)", var.name),
                    ),
                    None => fail3(inst, f, format_args!("unknown value reference {vr}")),
                }),
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_boolean<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    // Fmi3Bool is a transparent wrapper of the byte.
    unsafe {
        get_values::<M, Fmi3Bool>(
            c,
            typed(Fn3::GetBoolean, Function::GetBoolean, None),
            vr,
            nvr,
            value.cast(),
            n_values,
        )
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_boolean<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        set_values::<M, Fmi3Bool>(
            c,
            typed(Fn3::SetBoolean, Function::SetBoolean, None),
            vr,
            nvr,
            value.cast(),
            n_values,
        )
    }
}

/// # Safety
/// FMI 3.0 contract: `fmi3GetInt64`, which reads the Enumeration variables.
pub unsafe fn get_int64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        get_values::<M, Enum64>(
            c,
            typed(Fn3::GetInt64, Function::GetInteger, Some(true)),
            vr,
            nvr,
            value.cast(),
            n_values,
        )
    }
}

/// # Safety
/// FMI 3.0 contract: `fmi3SetInt64`, which writes the Enumeration variables.
pub unsafe fn set_int64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Int64,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        set_values::<M, Enum64>(
            c,
            typed(Fn3::SetInt64, Function::SetInteger, Some(true)),
            vr,
            nvr,
            value.cast(),
            n_values,
        )
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_float64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe { get_values::<M, f64>(c, typed(Fn3::GetFloat64, Function::GetReal, None), vr, nvr, value, n_values) }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_float64<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    unsafe { set_values::<M, f64>(c, typed(Fn3::SetFloat64, Function::SetReal, None), vr, nvr, value, n_values) }
}

/// # Safety
/// FMI 3.0 contract: `fmi3GetInt32`, for the Int32 variables (not the enumerations).
pub unsafe fn get_int32<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *mut fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        get_values::<M, i32>(c, typed(Fn3::GetInt32, Function::GetInteger, Some(false)), vr, nvr, value, n_values)
    }
}

/// # Safety
/// FMI 3.0 contract: `fmi3SetInt32`, for the Int32 variables (not the enumerations).
pub unsafe fn set_int32<M: CoSimModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    value: *const fmi3Int32,
    n_values: usize,
) -> fmi3Status {
    unsafe {
        set_values::<M, i32>(c, typed(Fn3::SetInt32, Function::SetInteger, Some(false)), vr, nvr, value, n_values)
    }
}
