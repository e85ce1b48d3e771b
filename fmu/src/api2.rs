//! The FMI 2.0 co-simulation C API of the FMU's binary: the same models as the FMI 3.0
//! functions of [`crate::api`] ([`Model`]: the arm, or a tuned controller), behind FMI
//! 2.0's names and types, so that one binary serves an FMU of either version (the model
//! description says which; `cosim export fmu --fmi-version 2`).
//!
//! Differences from the FMI 3.0 side: the resource location is a `file:` URI; the start
//! time comes from `fmi2SetupExperiment`; the `substeps` parameter is an Integer; the
//! logger is printf-like (the FMU passes its message as `"%s"`'s argument).
//!
//! Every function checks its instance (null or foreign pointers are `fmi2Error`), catches
//! panics (`fmi2Fatal`, logged), and logs each refusal with what to do.

#![allow(clippy::missing_safety_doc)] // each function's contract is FMI 2.0's

use crate::ffi::{panic_text, slice, slice_mut, text};
use crate::fmi2::*;
use crate::instance::FmuError;
use crate::model::Model;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Marks a live [`Instance2`].
const INSTANCE_MAGIC: u64 = 0x636f_7369_6d46_4d32; // "cosimFM2"
/// Marks a live [`Snapshot2`].
const SNAPSHOT_MAGIC: u64 = 0x636f_7369_6d53_4e32; // "cosimSN2"

/// What `fmi2Component` points to.
struct Instance2 {
    magic: u64,
    name: String,
    name_c: CString,
    logger: Fmi2CallbackLogger,
    environment: Fmi2ComponentEnvironment,
    start_time: f64,
    model: Model,
}

/// What `fmi2FMUstate` points to.
struct Snapshot2 {
    magic: u64,
    start_time: f64,
    model: Model,
}

/// Sends `message` to the importer's logger, if it gave one.
fn log2(
    logger: Fmi2CallbackLogger,
    environment: Fmi2ComponentEnvironment,
    name: &CStr,
    status: Fmi2Status,
    message: &str,
) {
    let Some(log) = logger else { return };
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    // SAFETY: the importer's printf-like logger, called with its environment, NUL-terminated
    // strings that live across the call, and the message as the argument of "%s" (so a '%'
    // in it is never read as a format).
    unsafe {
        log(
            environment,
            name.as_ptr(),
            status,
            c"logStatusError".as_ptr(),
            c"%s".as_ptr(),
            text.as_ptr(),
        )
    };
}

/// The instance behind `c`, if it is one of ours.
///
/// # Safety
/// `c` is null or a pointer `fmi2Instantiate` returned and that was not freed.
unsafe fn instance_mut<'a>(c: Fmi2Component) -> Option<&'a mut Instance2> {
    // SAFETY: per the caller, a non-null pointer is a live Instance2.
    let inst = unsafe { c.cast::<Instance2>().as_mut() }?;
    (inst.magic == INSTANCE_MAGIC).then_some(inst)
}

/// Runs `body` on the instance behind `c`: `fmi2OK`, or the error logged and `fmi2Error`;
/// a null or foreign instance is `fmi2Error`, a panic `fmi2Fatal`.
///
/// # Safety
/// As [`instance_mut`].
unsafe fn with2(
    c: Fmi2Component,
    body: impl FnOnce(&mut Instance2) -> Result<(), FmuError>,
) -> Fmi2Status {
    // SAFETY: per the caller.
    let Some(inst) = (unsafe { instance_mut(c) }) else {
        return Fmi2Status::Error;
    };
    match catch_unwind(AssertUnwindSafe(|| body(&mut *inst))) {
        Ok(Ok(())) => Fmi2Status::Ok,
        Ok(Err(e)) => {
            let message = format!("{}: {}", inst.name, in_fmi2_words(&e.0));
            log2(
                inst.logger,
                inst.environment,
                &inst.name_c,
                Fmi2Status::Error,
                &message,
            );
            Fmi2Status::Error
        }
        Err(payload) => {
            let message = format!(
                "{}: internal error (a panic: {}); free the instance and report this as a bug of cosim's FMU",
                inst.name,
                panic_text(&*payload)
            );
            log2(
                inst.logger,
                inst.environment,
                &inst.name_c,
                Fmi2Status::Fatal,
                &message,
            );
            Fmi2Status::Fatal
        }
    }
}

/// A message of the models (which speak FMI 3.0's names) in FMI 2.0's names.
fn in_fmi2_words(message: &str) -> String {
    [
        ("fmi3GetFloat64", "fmi2GetReal"),
        ("fmi3SetFloat64", "fmi2SetReal"),
        ("fmi3GetUInt32", "fmi2GetInteger"),
        ("fmi3SetUInt32", "fmi2SetInteger"),
        ("fmi3", "fmi2"),
    ]
    .iter()
    .fold(message.to_string(), |m, (from, to)| m.replace(from, to))
}

/// `fmi2Error` with `message` logged.
///
/// # Safety
/// As [`instance_mut`].
unsafe fn refuse(c: Fmi2Component, message: &str) -> Fmi2Status {
    // SAFETY: per the caller.
    unsafe { with2(c, |_| Err(FmuError(message.into()))) }
}

/// The directory a `file:` URI names (`file:///a/b%20c` is `/a/b c`); `None` for another
/// scheme or a bad escape.
pub fn uri_path(uri: &str) -> Option<String> {
    let rest = uri.strip_prefix("file:")?;
    // file:///path and file://localhost/path are absolute paths; file:/path too.
    let rest = rest
        .strip_prefix("//localhost")
        .or_else(|| rest.strip_prefix("//"))
        .unwrap_or(rest);
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = std::str::from_utf8(bytes.get(i + 1..i + 3)?).ok()?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).ok()
}

/// `fmi2GetTypesPlatform`: "default".
#[no_mangle]
pub extern "C" fn fmi2GetTypesPlatform() -> *const c_char {
    c"default".as_ptr()
}

/// `fmi2GetVersion`: "2.0".
#[no_mangle]
pub extern "C" fn fmi2GetVersion() -> *const c_char {
    c"2.0".as_ptr()
}

/// `fmi2SetDebugLogging`: accepted; the FMU logs only errors.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetDebugLogging(
    c: Fmi2Component,
    _logging_on: Fmi2Boolean,
    _n: usize,
    _categories: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { with2(c, |_| Ok(())) }
}

/// `fmi2Instantiate`: co-simulation only; reads the model from the resources the `file:`
/// URI names and checks the GUID (the instantiation token) against it.
#[no_mangle]
pub unsafe extern "C" fn fmi2Instantiate(
    instance_name: Fmi2String,
    fmu_type: Fmi2Type,
    guid: Fmi2String,
    resource_location: Fmi2String,
    functions: *const Fmi2CallbackFunctions,
    _visible: Fmi2Boolean,
    _logging_on: Fmi2Boolean,
) -> Fmi2Component {
    // SAFETY: per FMI 2.0, `functions` is null or points to the importer's callbacks.
    let callbacks = unsafe { functions.as_ref() }.copied();
    let (logger, environment) = callbacks
        .map(|f| (f.logger, f.component_environment))
        .unwrap_or((None, std::ptr::null_mut()));
    // SAFETY: per FMI 2.0, each is null or NUL-terminated.
    let name = unsafe { text(instance_name) }
        .unwrap_or("cosim")
        .to_string();
    let name_c = CString::new(name.clone()).unwrap_or_default();
    let made = catch_unwind(AssertUnwindSafe(|| -> Result<Box<Instance2>, String> {
        if fmu_type != FMI2_CO_SIMULATION {
            return Err(format!(
                "{name}: this FMU is for co-simulation only: instantiate it with fmuType = fmi2CoSimulation"
            ));
        }
        // SAFETY: per FMI 2.0.
        let (guid, location) = unsafe { (text(guid), text(resource_location)) };
        let dir = location.and_then(uri_path).ok_or_else(|| {
            format!("{name}: the resource location {location:?} is not a file: URI of the extracted FMU's resources/ directory")
        })?;
        let model = Model::load(Some(&dir), guid).map_err(|e| format!("{name}: {e}"))?;
        Ok(Box::new(Instance2 {
            magic: INSTANCE_MAGIC,
            name: name.clone(),
            name_c: name_c.clone(),
            logger,
            environment,
            start_time: 0.0,
            model,
        }))
    }));
    match made {
        Ok(Ok(instance)) => Box::into_raw(instance).cast(),
        Ok(Err(message)) => {
            log2(logger, environment, &name_c, Fmi2Status::Error, &message);
            std::ptr::null_mut()
        }
        Err(_) => {
            log2(
                logger,
                environment,
                &name_c,
                Fmi2Status::Fatal,
                "internal error instantiating (a panic); report this as a bug of cosim's FMU",
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi2FreeInstance` (null is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeInstance(c: Fmi2Component) {
    // SAFETY: per FMI 2.0.
    if unsafe { instance_mut(c) }.is_none() {
        return;
    }
    // SAFETY: a live Instance2 made by Box::into_raw in fmi2Instantiate.
    let mut boxed = unsafe { Box::from_raw(c.cast::<Instance2>()) };
    boxed.magic = 0;
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

/// `fmi2SetupExperiment`: the start time (tolerance and stop time are not used).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetupExperiment(
    c: Fmi2Component,
    _tolerance_defined: Fmi2Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: Fmi2Boolean,
    _stop_time: f64,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| {
            if !start_time.is_finite() {
                return Err(FmuError(format!(
                    "fmi2SetupExperiment: start time {start_time}: give a finite time"
                )));
            }
            i.start_time = start_time;
            Ok(())
        })
    }
}

/// `fmi2EnterInitializationMode` at the experiment's start time.
#[no_mangle]
pub unsafe extern "C" fn fmi2EnterInitializationMode(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { with2(c, |i| i.model.enter_initialization(i.start_time)) }
}

/// `fmi2ExitInitializationMode`.
#[no_mangle]
pub unsafe extern "C" fn fmi2ExitInitializationMode(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { with2(c, |i| i.model.exit_initialization()) }
}

/// `fmi2Terminate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2Terminate(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { with2(c, |i| i.model.terminate()) }
}

/// `fmi2Reset`: back to the start values, as just instantiated.
#[no_mangle]
pub unsafe extern "C" fn fmi2Reset(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| {
            i.model.reset();
            i.start_time = 0.0;
            Ok(())
        })
    }
}

/// `fmi2GetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut f64,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0: `vr` and `value` hold `n` entries.
    unsafe {
        with2(c, |i| {
            let vrs = slice(vr, n, "fmi2GetReal: vr")?;
            let out = slice_mut(value, n, "fmi2GetReal: value")?;
            i.model.get_f64(vrs, out)
        })
    }
}

/// `fmi2SetReal`.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetReal(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const f64,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| {
            let vrs = slice(vr, n, "fmi2SetReal: vr")?;
            let v = slice(value, n, "fmi2SetReal: value")?;
            i.model.set_f64(vrs, v)
        })
    }
}

/// `fmi2GetInteger`: the UInt32 variables of the FMI 3.0 side (`substeps`) as Integers.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *mut i32,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| {
            let vrs = slice(vr, n, "fmi2GetInteger: vr")?;
            let out = slice_mut(value, n, "fmi2GetInteger: value")?;
            let mut wide = vec![0u32; n];
            i.model.get_u32(vrs, &mut wide)?;
            for (o, w) in out.iter_mut().zip(wide) {
                *o = i32::try_from(w).unwrap_or(i32::MAX);
            }
            Ok(())
        })
    }
}

/// `fmi2SetInteger`: as [`fmi2GetInteger`]; a negative value is refused.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetInteger(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    value: *const i32,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| {
            let vrs = slice(vr, n, "fmi2SetInteger: vr")?;
            let v = slice(value, n, "fmi2SetInteger: value")?;
            let wide = v
                .iter()
                .map(|&x| {
                    u32::try_from(x).map_err(|_| {
                        FmuError(format!("fmi2SetInteger: {x} is negative: give 1 or more"))
                    })
                })
                .collect::<Result<Vec<u32>, _>>()?;
            i.model.set_u32(vrs, &wide)
        })
    }
}

/// `fmi2GetBoolean`: the FMU has no Boolean variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *mut Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { none_of(c, vr, n, "Boolean") }
}

/// `fmi2SetBoolean`: the FMU has no Boolean variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetBoolean(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *const Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { none_of(c, vr, n, "Boolean") }
}

/// `fmi2GetString`: the FMU has no String variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *mut Fmi2String,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { none_of(c, vr, n, "String") }
}

/// `fmi2SetString`: the FMU has no String variables.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetString(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    _value: *const Fmi2String,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe { none_of(c, vr, n, "String") }
}

/// OK for no value references, else an error naming the first.
///
/// # Safety
/// As [`with2`]; `vr` holds `n` entries.
unsafe fn none_of(
    c: Fmi2Component,
    vr: *const Fmi2ValueReference,
    n: usize,
    kind: &str,
) -> Fmi2Status {
    // SAFETY: per the caller.
    unsafe {
        with2(c, |_| {
            match slice(vr, n, "vr")?.first() {
            None => Ok(()),
            Some(v) => Err(FmuError(format!(
                "value reference {v} is no {kind} variable: this FMU has only Real and Integer variables"
            ))),
        }
        })
    }
}

/// `fmi2GetFMUstate`: a copy of the whole state, new or into `*FMUstate`.
#[no_mangle]
pub unsafe extern "C" fn fmi2GetFMUstate(c: Fmi2Component, state: *mut Fmi2FmuState) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| {
            let slot = state
                .as_mut()
                .ok_or_else(|| FmuError("fmi2GetFMUstate: FMUstate is a null pointer".into()))?;
            match slot.cast::<Snapshot2>().as_mut() {
                Some(s) if s.magic == SNAPSHOT_MAGIC => {
                    s.model = i.model.clone();
                    s.start_time = i.start_time;
                }
                Some(_) => {
                    return Err(FmuError(
                        "fmi2GetFMUstate: *FMUstate is not a state of this FMU: pass a pointer to null for a new state".into(),
                    ))
                }
                None => {
                    *slot = Box::into_raw(Box::new(Snapshot2 {
                        magic: SNAPSHOT_MAGIC,
                        start_time: i.start_time,
                        model: i.model.clone(),
                    }))
                    .cast();
                }
            }
            Ok(())
        })
    }
}

/// `fmi2SetFMUstate`: the instance takes the state back exactly.
#[no_mangle]
pub unsafe extern "C" fn fmi2SetFMUstate(c: Fmi2Component, state: Fmi2FmuState) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| match state.cast::<Snapshot2>().as_ref() {
            Some(s) if s.magic == SNAPSHOT_MAGIC && s.model.same_kind(&i.model) => {
                i.model = s.model.clone();
                i.start_time = s.start_time;
                Ok(())
            }
            Some(_) => Err(FmuError(
                "fmi2SetFMUstate: FMUstate is not a state of this FMU".into(),
            )),
            None => Err(FmuError(
                "fmi2SetFMUstate: FMUstate is a null pointer".into(),
            )),
        })
    }
}

/// `fmi2FreeFMUstate`: frees `*FMUstate` and sets it to null (null is ignored).
#[no_mangle]
pub unsafe extern "C" fn fmi2FreeFMUstate(
    c: Fmi2Component,
    state: *mut Fmi2FmuState,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |_| {
            let Some(slot) = state.as_mut() else {
                return Ok(());
            };
            match slot.cast::<Snapshot2>().as_mut() {
                None => Ok(()),
                Some(s) if s.magic == SNAPSHOT_MAGIC => {
                    s.magic = 0;
                    drop(Box::from_raw(slot.cast::<Snapshot2>()));
                    *slot = std::ptr::null_mut();
                    Ok(())
                }
                Some(_) => Err(FmuError(
                    "fmi2FreeFMUstate: *FMUstate is not a state of this FMU".into(),
                )),
            }
        })
    }
}

/// `fmi2SerializedFMUstateSize`: refused (canSerializeFMUstate is false).
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializedFMUstateSize(
    c: Fmi2Component,
    _state: Fmi2FmuState,
    _size: *mut usize,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        refuse(
            c,
            "fmi2SerializedFMUstateSize: this FMU does not serialize its states",
        )
    }
}

/// `fmi2SerializeFMUstate`: refused.
#[no_mangle]
pub unsafe extern "C" fn fmi2SerializeFMUstate(
    c: Fmi2Component,
    _state: Fmi2FmuState,
    _bytes: *mut u8,
    _size: usize,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        refuse(
            c,
            "fmi2SerializeFMUstate: this FMU does not serialize its states",
        )
    }
}

/// `fmi2DeSerializeFMUstate`: refused.
#[no_mangle]
pub unsafe extern "C" fn fmi2DeSerializeFMUstate(
    c: Fmi2Component,
    _bytes: *const u8,
    _size: usize,
    _state: *mut Fmi2FmuState,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        refuse(
            c,
            "fmi2DeSerializeFMUstate: this FMU does not serialize its states",
        )
    }
}

/// `fmi2GetDirectionalDerivative`: refused (providesDirectionalDerivative is false).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetDirectionalDerivative(
    c: Fmi2Component,
    _unknown: *const Fmi2ValueReference,
    _n_unknown: usize,
    _known: *const Fmi2ValueReference,
    _n_known: usize,
    _dv_known: *const f64,
    _dv_unknown: *mut f64,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        refuse(
            c,
            "fmi2GetDirectionalDerivative: this FMU gives no derivatives",
        )
    }
}

/// `fmi2SetRealInputDerivatives`: refused (canInterpolateInputs is false).
#[no_mangle]
pub unsafe extern "C" fn fmi2SetRealInputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _n: usize,
    _order: *const i32,
    _value: *const f64,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        refuse(
            c,
            "fmi2SetRealInputDerivatives: this FMU holds its inputs over a step",
        )
    }
}

/// `fmi2GetRealOutputDerivatives`: refused (maxOutputDerivativeOrder is 0).
#[no_mangle]
pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(
    c: Fmi2Component,
    _vr: *const Fmi2ValueReference,
    _n: usize,
    _order: *const i32,
    _value: *mut f64,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        refuse(
            c,
            "fmi2GetRealOutputDerivatives: this FMU gives no output derivatives",
        )
    }
}

/// `fmi2DoStep`: the arm holds the torques over the step and advances (a controller commits
/// its sample); always synchronous.
#[no_mangle]
pub unsafe extern "C" fn fmi2DoStep(
    c: Fmi2Component,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_prior: Fmi2Boolean,
) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        with2(c, |i| {
            i.model
                .do_step(current_communication_point, communication_step_size)
        })
    }
}

/// `fmi2CancelStep`: refused (steps are never asynchronous).
#[no_mangle]
pub unsafe extern "C" fn fmi2CancelStep(c: Fmi2Component) -> Fmi2Status {
    // SAFETY: per FMI 2.0.
    unsafe {
        refuse(
            c,
            "fmi2CancelStep: this FMU's steps are synchronous: nothing to cancel",
        )
    }
}

/// `fmi2GetStatus` and the typed variants: refused (no asynchronous steps to ask about).
macro_rules! status_query {
    ($name:ident, $ty:ty) => {
        /// Refused: the FMU's steps are synchronous (`fmi2Discard` is never pending).
        #[no_mangle]
        pub unsafe extern "C" fn $name(
            c: Fmi2Component,
            _kind: Fmi2StatusKind,
            _value: *mut $ty,
        ) -> Fmi2Status {
            // SAFETY: per FMI 2.0.
            unsafe {
                refuse(
                    c,
                    concat!(
                        stringify!($name),
                        ": this FMU's steps are synchronous: there is no status to ask for"
                    ),
                )
            }
        }
    };
}

status_query!(fmi2GetStatus, Fmi2Status);
status_query!(fmi2GetRealStatus, f64);
status_query!(fmi2GetIntegerStatus, i32);
status_query!(fmi2GetBooleanStatus, Fmi2Boolean);
status_query!(fmi2GetStringStatus, Fmi2String);

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_models_messages_are_told_in_fmi2_words() {
        assert_eq!(
            in_fmi2_words("fmi3DoStep in state X: call fmi3ExitInitializationMode; fmi3GetFloat64"),
            "fmi2DoStep in state X: call fmi2ExitInitializationMode; fmi2GetReal"
        );
    }

    #[test]
    fn file_uris_name_their_directories() {
        assert_eq!(
            uri_path("file:///tmp/a%20b/resources").as_deref(),
            Some("/tmp/a b/resources")
        );
        assert_eq!(uri_path("file:/tmp/x").as_deref(), Some("/tmp/x"));
        assert_eq!(
            uri_path("file://localhost/tmp/x").as_deref(),
            Some("/tmp/x")
        );
        assert_eq!(uri_path("http://host/x"), None);
        assert_eq!(uri_path("file:///bad%zz"), None);
    }
}
