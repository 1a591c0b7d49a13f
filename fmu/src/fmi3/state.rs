//! FMU state of FMI 3.0: the FMI 2.0 layer's snapshots and their registry, behind the
//! `fmi3*FMUState` signatures.

use super::call::{fail3, with_instance3};
use super::machine::Fn3;
use super::types::*;
use crate::ffi::{register_state, slice, slice_mut, snapshot_ref};
use crate::instance::Snapshot;
use crate::machine::Function;
use crate::model::CoSimModel;
use crate::types::Status;

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let f = Fn3::GetFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::GetFMUstate)?;
            if state.is_null() {
                return Err(fail3(inst, f, "FMUState is NULL"));
            }
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = inst.snapshot_for(Function::GetFMUstate)?,
                None if (*state).is_null() => *state = register_state(c, inst.snapshot_for(Function::GetFMUstate)?),
                None => return Err(fail3(inst, f, "*FMUState is neither NULL nor a live state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi3Instance, state: fmi3FMUState) -> fmi3Status {
    let f = Fn3::SetFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::SetFMUstate)?;
            match snapshot_ref::<M>(state) {
                Some(snap) => {
                    // Model Exchange and Co-Simulation states after initialisation differ.
                    if let Err(why) = inst.fits(snap) {
                        return Err(fail3(inst, f, why));
                    }
                    inst.restore(snap);
                    Ok(Status::Ok)
                }
                None => Err(fail3(inst, f, "FMUState is NULL, freed, or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi3Instance, state: *mut fmi3FMUState) -> fmi3Status {
    let f = Fn3::FreeFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::FreeFMUstate)?;
            if state.is_null() {
                return Err(fail3(inst, f, "FMUState is NULL"));
            }
            if (*state).is_null() {
                return Ok(Status::Ok);
            }
            match snapshot_ref::<M>(*state) {
                Some(snap) => {
                    crate::ffi::forget_states(&[*state as usize]);
                    snap.tag = 0;
                    drop(Box::from_raw(snap as *mut Snapshot<M>));
                    *state = std::ptr::null_mut();
                    Ok(Status::Ok)
                }
                None => Err(fail3(inst, f, "*FMUState is freed or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi3Instance,
    state: fmi3FMUState,
    size: *mut usize,
) -> fmi3Status {
    let f = Fn3::SerializedFMUStateSize;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::SerializedFMUstateSize)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(fail3(inst, f, "FMUState is NULL or not a state of this FMU"));
            };
            if size.is_null() {
                return Err(fail3(inst, f, "size is NULL"));
            }
            *size = inst.serialize(snap).len();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi3Instance,
    state: fmi3FMUState,
    out: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let f = Fn3::SerializeFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::SerializeFMUstate)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(fail3(inst, f, "FMUState is NULL or not a state of this FMU"));
            };
            let bytes = inst.serialize(snap);
            if bytes.len() != size {
                return Err(fail3(
                    inst,
                    f,
                    format_args!("size {size} differs from fmi3SerializedFMUStateSize's {}", bytes.len()),
                ));
            }
            let Some(out) = slice_mut(out, size) else {
                return Err(fail3(inst, f, "serializedState is NULL"));
            };
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 3.0 contract.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    let f = Fn3::DeserializeFMUState;
    unsafe {
        with_instance3::<M>(c, f, |inst| {
            inst.enter(Function::DeSerializeFMUstate)?;
            if state.is_null() {
                return Err(fail3(inst, f, "FMUState is NULL"));
            }
            let Some(bytes) = slice(bytes, size) else {
                return Err(fail3(inst, f, "serializedState is NULL"));
            };
            let snap = match inst.deserialize(bytes) {
                Ok(s) => s,
                Err(e) => return Err(fail3(inst, f, e)),
            };
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = snap,
                None if (*state).is_null() => *state = register_state(c, snap),
                None => return Err(fail3(inst, f, "*FMUState is neither NULL nor a live state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}
