//! FMU states: get, set, free, serialize (FMI 2.0, section 2.1.8). States are owned by the
//! instance that made them and looked up in the registry before they are read.

use super::{live_states, register_state, slice, slice_mut, with_instance};
use crate::instance::Snapshot;
use crate::machine::Function;
use crate::model::CoSimModel;
use crate::types::*;

/// The live FMU state of this model behind `s`, if it is one: looked up in the registry
/// before it is read, so that a freed state (also one freed with its instance) or a
/// pointer to anything else is refused without being dereferenced.
///
/// # Safety
/// No other call uses the state at the same time (FMI: states are used by one thread).
pub(crate) unsafe fn snapshot_ref<'a, M: CoSimModel>(s: fmi2FMUstate) -> Option<&'a mut Snapshot<M>> {
    if s.is_null() || !live_states().contains_key(&(s as usize)) {
        return None;
    }
    // SAFETY: a live state of this library; every state begins with its model's tag.
    let tag = unsafe { *(s as *const u64) };
    (tag == Snapshot::<M>::TAG).then(|| unsafe { &mut *(s as *mut Snapshot<M>) })
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn get_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let f = Function::GetFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if state.is_null() {
                return Err(inst.fail(f, "FMUstate is NULL"));
            }
            // A non-NULL *FMUstate is a state to overwrite in place.
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = inst.snapshot_for(f)?,
                None if (*state).is_null() => *state = register_state(c, inst.snapshot_for(f)?),
                None => return Err(inst.fail(f, "*FMUstate is neither NULL nor a live state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn set_fmu_state<M: CoSimModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    let f = Function::SetFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            match snapshot_ref::<M>(state) {
                Some(snap) => {
                    if let Err(why) = inst.fits(snap) {
                        return Err(inst.fail(f, why));
                    }
                    inst.restore(snap);
                    Ok(Status::Ok)
                }
                None => Err(inst.fail(f, "FMUstate is NULL, freed, or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn free_fmu_state<M: CoSimModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    let f = Function::FreeFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if state.is_null() {
                return Err(inst.fail(f, "FMUstate is NULL"));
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
                None => Err(inst.fail(f, "*FMUstate is freed or not a state of this FMU")),
            }
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialized_fmu_state_size<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    size: *mut usize,
) -> fmi2Status {
    let f = Function::SerializedFMUstateSize;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(inst.fail(f, "FMUstate is NULL or not a state of this FMU"));
            };
            if size.is_null() {
                return Err(inst.fail(f, "size is NULL"));
            }
            *size = inst.serialize(snap).len();
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn serialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    state: fmi2FMUstate,
    out: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let f = Function::SerializeFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            let Some(snap) = snapshot_ref::<M>(state) else {
                return Err(inst.fail(f, "FMUstate is NULL or not a state of this FMU"));
            };
            let bytes = inst.serialize(snap);
            if bytes.len() != size {
                return Err(
                    inst.fail(f, format_args!("size {size} differs from fmi2SerializedFMUstateSize's {}", bytes.len()))
                );
            }
            let Some(out) = slice_mut(out as *mut u8, size) else {
                return Err(inst.fail(f, "serializedState is NULL"));
            };
            out.copy_from_slice(&bytes);
            Ok(Status::Ok)
        })
    }
}

/// # Safety
/// FMI 2.0 contract.
pub unsafe fn deserialize_fmu_state<M: CoSimModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    let f = Function::DeSerializeFMUstate;
    unsafe {
        with_instance::<M>(c, f, |inst| {
            inst.enter(f)?;
            if state.is_null() {
                return Err(inst.fail(f, "FMUstate is NULL"));
            }
            let Some(bytes) = slice(bytes as *const u8, size) else {
                return Err(inst.fail(f, "serializedState is NULL"));
            };
            let snap = match inst.deserialize(bytes) {
                Ok(s) => s,
                Err(e) => return Err(inst.fail(f, e)),
            };
            match snapshot_ref::<M>(*state) {
                Some(existing) => *existing = snap,
                None if (*state).is_null() => *state = register_state(c, snap),
                None => return Err(inst.fail(f, "*FMUstate is neither NULL nor a live state of this FMU")),
            }
            Ok(Status::Ok)
        })
    }
}
