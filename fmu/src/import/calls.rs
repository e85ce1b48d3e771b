//! The FMI calls the plant makes, for either version: [`Calls`] looks up the functions of
//! an FMI 2.0 or 3.0 binary and wraps each call so that [`super::FmuPlant`] does not care
//! which it is. A call's result is `Ok`, or the name of the call that failed.

use super::{last_message_store, ImportError};
use crate::fmi2::{self, Fmi2CallbackFunctions, Fmi2Status, FMI2_CO_SIMULATION, FMI2_FALSE};
use crate::fmi3::{fns as fns3, Fmi3Status};
use std::ffi::{c_char, c_int, c_void, CString};
use std::path::Path;

/// An instance's pointer (FMI 2.0's `fmi2Component` and FMI 3.0's `fmi3Instance` alike).
pub(super) type Ptr = *mut c_void;
/// A saved FMU state (`fmi2FMUstate`, `fmi3FMUState`).
pub(super) type State = *mut c_void;
/// A call that failed, by its name.
pub(super) type Call = Result<(), &'static str>;

extern "C" {
    // logger2.c: formats FMI 2.0's printf-like message and passes it to the environment's
    // function.
    fn cosim_fmi2_logger(
        environment: fmi2::Fmi2ComponentEnvironment,
        instance_name: fmi2::Fmi2String,
        status: Fmi2Status,
        category: fmi2::Fmi2String,
        message: fmi2::Fmi2String,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn c_free(p: *mut c_void);
}

/// What an FMI 2.0 instance's `componentEnvironment` points to (`cosim_log_target` in
/// logger2.c): the function that takes a formatted message, and the lane.
#[repr(C)]
struct LogTarget {
    log: unsafe extern "C" fn(*mut c_void, c_int, *const c_char, *const c_char),
    target: *mut c_void,
}

/// Takes an FMI 2.0 FMU's formatted message for the lane `target` names.
unsafe extern "C" fn take_message(
    target: *mut c_void,
    status: c_int,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: logger2.c passes NUL-terminated strings that live for the call.
    let text = |p: *const c_char| unsafe { crate::ffi::text_lossy(p) };
    let status = match status {
        0 => "OK",
        1 => "Warning",
        2 => "Discard",
        3 => "Error",
        4 => "Fatal",
        _ => "Pending",
    };
    last_message_store(
        target as usize,
        format!("{status} [{}] {}", text(category), text(message)),
    );
}

/// What must live as long as a lane's instance: FMI 2.0's callbacks and log target.
pub(super) struct LaneEnv {
    _callbacks: Option<Box<Fmi2CallbackFunctions>>,
    _target: Option<Box<LogTarget>>,
}

/// The FMI functions of one binary.
pub(super) enum Calls {
    /// FMI 3.0.
    V3 {
        instantiate: fns3::Instantiate,
        free: fns3::Free,
        enter_init: fns3::EnterInit,
        exit_init: fns3::Plain,
        reset: fns3::Plain,
        do_step: fns3::DoStep,
        get: fns3::GetF64,
        set: fns3::SetF64,
        state: Option<(fns3::GetState, fns3::SetState, fns3::FreeState)>,
    },
    /// FMI 2.0.
    V2 {
        instantiate: fmi2::fns::Instantiate,
        free: fmi2::fns::Free,
        setup: fmi2::fns::SetupExperiment,
        enter_init: fmi2::fns::Plain,
        exit_init: fmi2::fns::Plain,
        reset: fmi2::fns::Plain,
        do_step: fmi2::fns::DoStep,
        get: fmi2::fns::GetReal,
        set: fmi2::fns::SetReal,
        state: Option<(
            fmi2::fns::GetState,
            fmi2::fns::SetState,
            fmi2::fns::FreeState,
        )>,
    },
}

fn ok3(status: Fmi3Status, call: &'static str) -> Call {
    match status {
        Fmi3Status::Ok | Fmi3Status::Warning => Ok(()),
        _ => Err(call),
    }
}

fn ok2(status: Fmi2Status, call: &'static str) -> Call {
    match status {
        Fmi2Status::Ok | Fmi2Status::Warning => Ok(()),
        _ => Err(call),
    }
}

/// `path` as a `file:` URI, every byte but unreserved ones and `/` percent-encoded.
fn file_uri(path: &Path) -> String {
    let mut uri = String::from("file://");
    for &b in path.display().to_string().as_bytes() {
        if b.is_ascii_alphanumeric() || b"-._~/".contains(&b) {
            uri.push(b as char);
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

impl Calls {
    /// The functions of `lib` (the binary at `binary`) for FMI `version` ("2.0" or "3.0"),
    /// with the FMU-state functions if `with_state`.
    pub(super) fn load(
        lib: &libloading::Library,
        binary: &Path,
        version: &str,
        with_state: bool,
    ) -> Result<Self, ImportError> {
        macro_rules! f {
            ($name:literal) => {
                // SAFETY: the symbol is the FMI function of that name and type, as the
                // standard of the FMU's version declares it.
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }.map_err(|e| {
                    ImportError(format!(
                        "{} does not export {}: {e}",
                        binary.display(),
                        $name
                    ))
                })?
            };
        }
        Ok(if version == "2.0" {
            Calls::V2 {
                instantiate: f!("fmi2Instantiate"),
                free: f!("fmi2FreeInstance"),
                setup: f!("fmi2SetupExperiment"),
                enter_init: f!("fmi2EnterInitializationMode"),
                exit_init: f!("fmi2ExitInitializationMode"),
                reset: f!("fmi2Reset"),
                do_step: f!("fmi2DoStep"),
                get: f!("fmi2GetReal"),
                set: f!("fmi2SetReal"),
                state: if with_state {
                    Some((
                        f!("fmi2GetFMUstate"),
                        f!("fmi2SetFMUstate"),
                        f!("fmi2FreeFMUstate"),
                    ))
                } else {
                    None
                },
            }
        } else {
            Calls::V3 {
                instantiate: f!("fmi3InstantiateCoSimulation"),
                free: f!("fmi3FreeInstance"),
                enter_init: f!("fmi3EnterInitializationMode"),
                exit_init: f!("fmi3ExitInitializationMode"),
                reset: f!("fmi3Reset"),
                do_step: f!("fmi3DoStep"),
                get: f!("fmi3GetFloat64"),
                set: f!("fmi3SetFloat64"),
                state: if with_state {
                    Some((
                        f!("fmi3GetFMUState"),
                        f!("fmi3SetFMUState"),
                        f!("fmi3FreeFMUState"),
                    ))
                } else {
                    None
                },
            }
        })
    }

    /// Whether lanes are reset by restoring saved states.
    pub(super) fn has_state(&self) -> bool {
        match self {
            Calls::V3 { state, .. } => state.is_some(),
            Calls::V2 { state, .. } => state.is_some(),
        }
    }

    /// A new instance for lane `lane` (its log messages kept for the lane), or null.
    pub(super) fn instantiate(&self, lane: usize, token: &str, resources: &Path) -> (Ptr, LaneEnv) {
        let name = CString::new(format!("lane{lane}")).unwrap_or_default();
        let token = CString::new(token).unwrap_or_default();
        match self {
            Calls::V3 { instantiate, .. } => {
                let mut dir = resources.display().to_string();
                dir.push('/');
                let dir = CString::new(dir).unwrap_or_default();
                // SAFETY: FMI 3.0 arguments: NUL-terminated strings that outlive the call;
                // the environment is the lane's number, which the logger reads as a number.
                let ptr = unsafe {
                    instantiate(
                        name.as_ptr(),
                        token.as_ptr(),
                        dir.as_ptr(),
                        false,
                        false,
                        false,
                        false,
                        std::ptr::null(),
                        0,
                        lane as *mut c_void,
                        Some(super::log_message),
                        None,
                    )
                };
                let env = LaneEnv {
                    _callbacks: None,
                    _target: None,
                };
                (ptr, env)
            }
            Calls::V2 { instantiate, .. } => {
                let uri = CString::new(file_uri(resources)).unwrap_or_default();
                let mut target = Box::new(LogTarget {
                    log: take_message,
                    target: lane as *mut c_void,
                });
                let callbacks = Box::new(Fmi2CallbackFunctions {
                    logger: Some(cosim_fmi2_logger),
                    allocate_memory: Some(calloc),
                    free_memory: Some(c_free),
                    step_finished: None,
                    component_environment: (&mut *target as *mut LogTarget).cast(),
                });
                // SAFETY: FMI 2.0 arguments: NUL-terminated strings that outlive the call,
                // callbacks and their log target that outlive the instance (the lane keeps
                // them), C's allocator.
                let ptr = unsafe {
                    instantiate(
                        name.as_ptr(),
                        FMI2_CO_SIMULATION,
                        token.as_ptr(),
                        uri.as_ptr(),
                        &*callbacks,
                        FMI2_FALSE,
                        FMI2_FALSE,
                    )
                };
                let env = LaneEnv {
                    _callbacks: Some(callbacks),
                    _target: Some(target),
                };
                (ptr, env)
            }
        }
    }

    /// Frees the instance `ptr`.
    ///
    /// # Safety
    /// `ptr` is a live instance of these functions', not used again.
    pub(super) unsafe fn free(&self, ptr: Ptr) {
        // SAFETY: per the caller.
        unsafe {
            match self {
                Calls::V3 { free, .. } => free(ptr),
                Calls::V2 { free, .. } => free(ptr),
            }
        }
    }

    /// `fmi3Reset` / `fmi2Reset`.
    pub(super) fn reset(&self, ptr: Ptr) -> Call {
        // SAFETY (every call below): `ptr` is a live instance the plant made with these
        // functions; slices are passed with their lengths.
        match self {
            Calls::V3 { reset, .. } => ok3(unsafe { reset(ptr) }, "fmi3Reset"),
            Calls::V2 { reset, .. } => ok2(unsafe { reset(ptr) }, "fmi2Reset"),
        }
    }

    /// Sets Float64 (Real) values.
    pub(super) fn set(&self, ptr: Ptr, vrs: &[u32], values: &[f64]) -> Call {
        match self {
            // SAFETY: as in `reset`.
            Calls::V3 { set, .. } => ok3(
                unsafe { set(ptr, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) },
                "fmi3SetFloat64",
            ),
            // SAFETY: as in `reset`; FMI 2.0 takes one value per reference.
            Calls::V2 { set, .. } => ok2(
                unsafe {
                    set(
                        ptr,
                        vrs.as_ptr(),
                        vrs.len().min(values.len()),
                        values.as_ptr(),
                    )
                },
                "fmi2SetReal",
            ),
        }
    }

    /// Gets Float64 (Real) values.
    pub(super) fn get(&self, ptr: Ptr, vrs: &[u32], values: &mut [f64]) -> Call {
        match self {
            // SAFETY: as in `reset`.
            Calls::V3 { get, .. } => ok3(
                unsafe {
                    get(
                        ptr,
                        vrs.as_ptr(),
                        vrs.len(),
                        values.as_mut_ptr(),
                        values.len(),
                    )
                },
                "fmi3GetFloat64",
            ),
            // SAFETY: as in `reset`; FMI 2.0 writes one value per reference.
            Calls::V2 { get, .. } => ok2(
                unsafe {
                    get(
                        ptr,
                        vrs.as_ptr(),
                        vrs.len().min(values.len()),
                        values.as_mut_ptr(),
                    )
                },
                "fmi2GetReal",
            ),
        }
    }

    /// Initialisation at time 0 (FMI 2.0: the experiment set up first).
    pub(super) fn initialise(&self, ptr: Ptr) -> Call {
        match self {
            Calls::V3 {
                enter_init,
                exit_init,
                ..
            } => {
                // SAFETY: as in `reset`.
                ok3(
                    unsafe { enter_init(ptr, false, 0.0, 0.0, false, 0.0) },
                    "fmi3EnterInitializationMode",
                )?;
                // SAFETY: as in `reset`.
                ok3(unsafe { exit_init(ptr) }, "fmi3ExitInitializationMode")
            }
            Calls::V2 {
                setup,
                enter_init,
                exit_init,
                ..
            } => {
                // SAFETY: as in `reset`.
                ok2(
                    unsafe { setup(ptr, FMI2_FALSE, 0.0, 0.0, FMI2_FALSE, 0.0) },
                    "fmi2SetupExperiment",
                )?;
                // SAFETY: as in `reset`.
                ok2(unsafe { enter_init(ptr) }, "fmi2EnterInitializationMode")?;
                // SAFETY: as in `reset`.
                ok2(unsafe { exit_init(ptr) }, "fmi2ExitInitializationMode")
            }
        }
    }

    /// One communication step from `t` over `h`.
    pub(super) fn do_step(&self, ptr: Ptr, t: f64, h: f64, no_set_prior: bool) -> Call {
        match self {
            Calls::V3 { do_step, .. } => {
                let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
                // SAFETY: as in `reset`, and four writable out-values.
                let status = unsafe {
                    do_step(
                        ptr,
                        t,
                        h,
                        no_set_prior,
                        &mut event,
                        &mut terminate,
                        &mut early,
                        &mut last,
                    )
                };
                ok3(status, "fmi3DoStep")?;
                if terminate || early {
                    Err("fmi3DoStep (it asked to terminate or returned early)")
                } else {
                    Ok(())
                }
            }
            Calls::V2 { do_step, .. } => ok2(
                // SAFETY: as in `reset`.
                unsafe { do_step(ptr, t, h, i32::from(no_set_prior)) },
                "fmi2DoStep",
            ),
        }
    }

    /// Saves the instance's state into a new state.
    pub(super) fn get_state(&self, ptr: Ptr) -> Result<State, &'static str> {
        let mut state: State = std::ptr::null_mut();
        match self {
            // SAFETY: as in `reset`; a null state asks for a new one.
            Calls::V3 {
                state: Some((get, _, _)),
                ..
            } => ok3(unsafe { get(ptr, &mut state) }, "fmi3GetFMUState")?,
            // SAFETY: as in `reset`; a null state asks for a new one.
            Calls::V2 {
                state: Some((get, _, _)),
                ..
            } => ok2(unsafe { get(ptr, &mut state) }, "fmi2GetFMUstate")?,
            _ => return Err("FMU states (the FMU cannot get and set its state)"),
        }
        Ok(state)
    }

    /// Restores `state` into the instance.
    pub(super) fn set_state(&self, ptr: Ptr, state: State) -> Call {
        match self {
            // SAFETY: as in `reset`; a state this instance made.
            Calls::V3 {
                state: Some((_, set, _)),
                ..
            } => ok3(unsafe { set(ptr, state) }, "fmi3SetFMUState"),
            // SAFETY: as in `reset`; a state this instance made.
            Calls::V2 {
                state: Some((_, set, _)),
                ..
            } => ok2(unsafe { set(ptr, state) }, "fmi2SetFMUstate"),
            _ => Err("FMU states (the FMU cannot get and set its state)"),
        }
    }

    /// Frees `state`.
    ///
    /// # Safety
    /// `state` is a state `ptr` made, not used again.
    pub(super) unsafe fn free_state(&self, ptr: Ptr, mut state: State) {
        // SAFETY: per the caller.
        unsafe {
            match self {
                Calls::V3 {
                    state: Some((_, _, free)),
                    ..
                } => {
                    free(ptr, &mut state);
                }
                Calls::V2 {
                    state: Some((_, _, free)),
                    ..
                } => {
                    free(ptr, &mut state);
                }
                _ => {}
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resource_paths_become_file_uris() {
        assert_eq!(file_uri(Path::new("/tmp/a b/r")), "file:///tmp/a%20b/r");
        assert_eq!(
            crate::api2::uri_path(&file_uri(Path::new("/tmp/x y%/é"))).as_deref(),
            Some("/tmp/x y%/é")
        );
    }
}
