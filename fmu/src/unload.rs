//! Work for the moment the library is unloaded (`dlclose`) or the process ends: a model that
//! keeps results in a process-wide cache beyond its instances' lives frees them here, so
//! that no block outlives the library (a host that unloads it loses nothing).

use std::sync::atomic::{AtomicPtr, Ordering};

/// Room for this many functions (one per cache; registering the same one again is free).
const SLOTS: usize = 4;

static HOOKS: [AtomicPtr<()>; SLOTS] = [const { AtomicPtr::new(std::ptr::null_mut()) }; SLOTS];

/// Whether this platform runs [`at_unload`]'s functions: the ELF and Mach-O destructor
/// sections.
pub const SUPPORTED: bool =
    cfg!(any(target_os = "linux", target_os = "android", target_os = "freebsd", target_vendor = "apple"));

/// Registers `f` to run once when the library is unloaded or the process exits. False when
/// it will not run (no slot left, or a platform without the hook): then nothing may be kept
/// that needs it.
pub fn at_unload(f: fn()) -> bool {
    if !SUPPORTED {
        return false;
    }
    let f = f as *mut ();
    HOOKS.iter().any(|slot| match slot.compare_exchange(std::ptr::null_mut(), f, Ordering::AcqRel, Ordering::Acquire) {
        Ok(_) => true,
        Err(existing) => existing == f,
    })
}

/// Runs (and forgets) the registered functions; a panic in one stays here.
#[cfg_attr(
    not(any(target_os = "linux", target_os = "android", target_os = "freebsd", target_vendor = "apple")),
    allow(dead_code)
)]
extern "C" fn run_hooks() {
    for slot in &HOOKS {
        let f = slot.swap(std::ptr::null_mut(), Ordering::AcqRel);
        if !f.is_null() {
            // SAFETY: a non-null slot holds a `fn()` stored by `at_unload` (same size and
            // representation as a data pointer on the supported platforms).
            let f = unsafe { std::mem::transmute::<*mut (), fn()>(f) };
            let _ = std::panic::catch_unwind(f);
        }
    }
}

#[cfg(any(target_os = "linux", target_os = "android", target_os = "freebsd"))]
#[used]
#[link_section = ".fini_array"]
static RUN_AT_UNLOAD: extern "C" fn() = run_hooks;

#[cfg(target_vendor = "apple")]
#[used]
#[link_section = "__DATA,__mod_term_func,mod_term_funcs"]
static RUN_AT_UNLOAD: extern "C" fn() = run_hooks;

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicUsize, Ordering};

    static RAN: AtomicUsize = AtomicUsize::new(0);

    fn count() {
        RAN.fetch_add(1, Ordering::Relaxed);
    }

    #[test]
    fn a_registered_function_runs_once_at_unload() {
        assert_eq!(super::at_unload(count), super::SUPPORTED);
        // Registered twice: one slot, one run.
        assert_eq!(super::at_unload(count), super::SUPPORTED);
        super::run_hooks();
        super::run_hooks();
        assert_eq!(RAN.load(Ordering::Relaxed), usize::from(super::SUPPORTED));
    }
}
