//! The FMI 3.0 C API of the FMU: every function of `fmi3Functions.h`, exported unprefixed
//! as the standard asks of a binary FMU.
//!
//! Every function checks its pointers (a null instance, or a null array with a non-zero
//! length, is refused), runs its Rust body under `catch_unwind` (a panic is logged and
//! returned as `fmi3Fatal`, never unwound into the importer), and logs each refusal through
//! the importer's `logMessage` callback, category `logStatusError`, before returning
//! `fmi3Error`. Functions of features the FMU does not offer (model exchange, scheduled
//! execution, event mode, clocks, serialised states, derivatives) are present, log what
//! they are and return `fmi3Error`; getters and setters of types the FMU has no variable
//! of accept an empty list and refuse any value reference.

use crate::ffi::{panic_text, slice, slice_mut, text};
use crate::fmi3::*;
use crate::instance::FmuError;
use crate::model::Model;
use std::ffi::{c_char, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Marks a live [`Instance`] (a best-effort check of the pointers the importer passes).
const INSTANCE_MAGIC: u64 = 0x636f_7369_6d46_4d55; // "cosimFMU"
/// Marks a live [`Snapshot`].
const SNAPSHOT_MAGIC: u64 = 0x636f_7369_6d53_4e50; // "cosimSNP"

/// What `fmi3Instance` points to.
struct Instance {
    magic: u64,
    name: String,
    environment: Fmi3InstanceEnvironment,
    log: Fmi3LogMessageCallback,
    model: Model,
}

/// What `fmi3FMUState` points to: a copy of an instance's whole state.
struct Snapshot {
    magic: u64,
    model: Model,
}

/// Sends `message` to the importer's logger, if it gave one.
fn log_to(
    log: Fmi3LogMessageCallback,
    environment: Fmi3InstanceEnvironment,
    status: Fmi3Status,
    message: &str,
) {
    let Some(log) = log else { return };
    let text = CString::new(message.replace('\0', " ")).unwrap_or_default();
    let category = c"logStatusError";
    // SAFETY: the callback is the importer's `fmi3LogMessageCallback`, called with its own
    // environment and two NUL-terminated strings that live across the call.
    unsafe { log(environment, status, category.as_ptr(), text.as_ptr()) };
}

impl Instance {
    fn error(&self, message: &str) {
        log_to(
            self.log,
            self.environment,
            Fmi3Status::Error,
            &format!("{}: {message}", self.name),
        );
    }
}

/// The instance behind `instance`, if it is one of ours.
///
/// # Safety
/// `instance` is null or a pointer that `fmi3InstantiateCoSimulation` returned and that
/// was not freed.
unsafe fn instance_mut<'a>(instance: Fmi3Instance) -> Option<&'a mut Instance> {
    let ptr = instance.cast::<Instance>();
    // SAFETY: per the caller, a non-null pointer is a live Instance.
    let inst = unsafe { ptr.as_mut() }?;
    (inst.magic == INSTANCE_MAGIC).then_some(inst)
}

/// Runs `body` on the instance behind `instance`: `fmi3OK`, or the error logged and
/// `fmi3Error`; a null or foreign instance is `fmi3Error`, a panic `fmi3Fatal`.
///
/// # Safety
/// As [`instance_mut`].
unsafe fn with_instance(
    instance: Fmi3Instance,
    body: impl FnOnce(&mut Instance) -> Result<(), FmuError>,
) -> Fmi3Status {
    // SAFETY: per the caller.
    let Some(inst) = (unsafe { instance_mut(instance) }) else {
        return Fmi3Status::Error;
    };
    let result = catch_unwind(AssertUnwindSafe(|| body(&mut *inst)));
    match result {
        Ok(Ok(())) => Fmi3Status::Ok,
        Ok(Err(e)) => {
            inst.error(&e.0);
            Fmi3Status::Error
        }
        Err(payload) => {
            let message = format!(
                "{}: internal error (a panic: {}); free the instance and report this as a bug of cosim's FMU",
                inst.name,
                panic_text(&*payload)
            );
            log_to(inst.log, inst.environment, Fmi3Status::Fatal, &message);
            Fmi3Status::Fatal
        }
    }
}

/// `fmi3Error` with `message` logged (for the functions of features the FMU lacks).
///
/// # Safety
/// As [`instance_mut`].
unsafe fn refuse(instance: Fmi3Instance, message: &str) -> Fmi3Status {
    // SAFETY: per the caller.
    unsafe { with_instance(instance, |_| Err(FmuError(message.into()))) }
}

// ---------------------------------------------------------------------------------------
// Inquire version and set debug logging
// ---------------------------------------------------------------------------------------

/// `fmi3GetVersion`: "3.0".
#[no_mangle]
pub extern "C" fn fmi3GetVersion() -> *const c_char {
    c"3.0".as_ptr()
}

/// `fmi3SetDebugLogging`: accepted; the FMU logs only errors, whatever is asked.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetDebugLogging(
    instance: Fmi3Instance,
    _logging_on: Fmi3Boolean,
    _n_categories: usize,
    _categories: *const Fmi3String,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { with_instance(instance, |_| Ok(())) }
}

// ---------------------------------------------------------------------------------------
// Creation and destruction of instances
// ---------------------------------------------------------------------------------------

/// `fmi3InstantiateModelExchange`: refused (null): the FMU is co-simulation only.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3InstantiateModelExchange(
    _instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
) -> Fmi3Instance {
    log_to(
        log_message,
        instance_environment,
        Fmi3Status::Error,
        "this FMU is for co-simulation only: instantiate it with fmi3InstantiateCoSimulation",
    );
    std::ptr::null_mut()
}

/// `fmi3InstantiateScheduledExecution`: refused (null): the FMU is co-simulation only.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(
    _instance_name: Fmi3String,
    _instantiation_token: Fmi3String,
    _resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    _clock_update: Fmi3ClockUpdateCallback,
    _lock_preemption: Fmi3PreemptionCallback,
    _unlock_preemption: Fmi3PreemptionCallback,
) -> Fmi3Instance {
    log_to(
        log_message,
        instance_environment,
        Fmi3Status::Error,
        "this FMU is for co-simulation only: instantiate it with fmi3InstantiateCoSimulation",
    );
    std::ptr::null_mut()
}

/// `fmi3InstantiateCoSimulation`: reads the model (`resourcePath/arm.json`, or
/// `controller.json` for a controller FMU: [`Model::load`]), checks the
/// instantiation token against it, and returns the instance, or null with the reason
/// logged.
///
/// # Safety
/// FMI 3.0's contract for the arguments: strings are null or NUL-terminated.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3InstantiateCoSimulation(
    instance_name: Fmi3String,
    instantiation_token: Fmi3String,
    resource_path: Fmi3String,
    _visible: Fmi3Boolean,
    _logging_on: Fmi3Boolean,
    event_mode_used: Fmi3Boolean,
    _early_return_allowed: Fmi3Boolean,
    _required_intermediate_variables: *const Fmi3ValueReference,
    _n_required_intermediate_variables: usize,
    instance_environment: Fmi3InstanceEnvironment,
    log_message: Fmi3LogMessageCallback,
    _intermediate_update: Fmi3IntermediateUpdateCallback,
) -> Fmi3Instance {
    let made = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: per FMI 3.0, each is null or NUL-terminated.
        let (name, token, resources) = unsafe {
            (
                text(instance_name),
                text(instantiation_token),
                text(resource_path),
            )
        };
        let name = name.unwrap_or("cosim").to_string();
        if event_mode_used {
            return Err(format!(
                "{name}: event mode was asked for, but this FMU has none (hasEventMode=\"false\"): instantiate it with eventModeUsed = false"
            ));
        }
        let model = Model::load(resources, token).map_err(|e| format!("{name}: {e}"))?;
        Ok(Box::new(Instance {
            magic: INSTANCE_MAGIC,
            name,
            environment: instance_environment,
            log: log_message,
            model,
        }))
    }));
    match made {
        Ok(Ok(instance)) => Box::into_raw(instance).cast(),
        Ok(Err(message)) => {
            log_to(
                log_message,
                instance_environment,
                Fmi3Status::Error,
                &message,
            );
            std::ptr::null_mut()
        }
        Err(payload) => {
            let message = format!(
                "internal error instantiating (a panic: {}); report this as a bug of cosim's FMU",
                panic_text(&*payload)
            );
            log_to(
                log_message,
                instance_environment,
                Fmi3Status::Fatal,
                &message,
            );
            std::ptr::null_mut()
        }
    }
}

/// `fmi3FreeInstance`: frees the instance (null is ignored).
///
/// # Safety
/// `instance` is null or a live instance, not used again.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeInstance(instance: Fmi3Instance) {
    // SAFETY: per the caller.
    if unsafe { instance_mut(instance) }.is_none() {
        return;
    }
    let ptr = instance.cast::<Instance>();
    // SAFETY: a live Instance made by Box::into_raw in fmi3InstantiateCoSimulation.
    let mut boxed = unsafe { Box::from_raw(ptr) };
    boxed.magic = 0;
    let _ = catch_unwind(AssertUnwindSafe(move || drop(boxed)));
}

// ---------------------------------------------------------------------------------------
// Initialisation, termination, reset
// ---------------------------------------------------------------------------------------

/// `fmi3EnterInitializationMode`: the tolerance and stop time are not used.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterInitializationMode(
    instance: Fmi3Instance,
    _tolerance_defined: Fmi3Boolean,
    _tolerance: f64,
    start_time: f64,
    _stop_time_defined: Fmi3Boolean,
    _stop_time: f64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { with_instance(instance, |i| i.model.enter_initialization(start_time)) }
}

/// `fmi3ExitInitializationMode`: builds the plant from the parameters.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { with_instance(instance, |i| i.model.exit_initialization()) }
}

/// `fmi3EnterEventMode`: refused (no event mode).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterEventMode(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3EnterEventMode: this FMU has no event mode") }
}

/// `fmi3Terminate`.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3Terminate(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { with_instance(instance, |i| i.model.terminate()) }
}

/// `fmi3Reset`: back to the state after instantiation, with the start values.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3Reset(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            i.model.reset();
            Ok(())
        })
    }
}

// ---------------------------------------------------------------------------------------
// Getting and setting variable values
// ---------------------------------------------------------------------------------------

/// `fmi3GetFloat64`: `time`, the torques, the joint angles and rates, the parameters.
///
/// # Safety
/// FMI 3.0's contract for the arguments: the arrays hold their counts.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFloat64(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *mut f64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            let vrs = slice(value_references, n_value_references, "valueReferences")?;
            let out = slice_mut(values, n_values, "values")?;
            i.model.get_f64(vrs, out)
        })
    }
}

/// `fmi3SetFloat64`: the torques (inputs), and the parameters while they may change.
///
/// # Safety
/// FMI 3.0's contract for the arguments: the arrays hold their counts.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFloat64(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *const f64,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            let vrs = slice(value_references, n_value_references, "valueReferences")?;
            let v = slice(values, n_values, "values")?;
            i.model.set_f64(vrs, v)
        })
    }
}

/// `fmi3GetUInt32`: `substeps`.
///
/// # Safety
/// FMI 3.0's contract for the arguments: the arrays hold their counts.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetUInt32(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *mut u32,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            let vrs = slice(value_references, n_value_references, "valueReferences")?;
            let out = slice_mut(values, n_values, "values")?;
            i.model.get_u32(vrs, out)
        })
    }
}

/// `fmi3SetUInt32`: `substeps`.
///
/// # Safety
/// FMI 3.0's contract for the arguments: the arrays hold their counts.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetUInt32(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    values: *const u32,
    n_values: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            let vrs = slice(value_references, n_value_references, "valueReferences")?;
            let v = slice(values, n_values, "values")?;
            i.model.set_u32(vrs, v)
        })
    }
}

/// The body of a getter or setter of a type the FMU has no variable of: an empty list is
/// fine, any value reference is refused.
///
/// # Safety
/// As [`with_instance`]; `vrs` holds `n` value references.
unsafe fn no_variable_of(
    instance: Fmi3Instance,
    function: &str,
    type_name: &str,
    vrs: *const Fmi3ValueReference,
    n: usize,
) -> Fmi3Status {
    // SAFETY: per the caller.
    unsafe {
        with_instance(instance, |_| {
            let vrs = slice(vrs, n, "valueReferences")?;
            match vrs.first() {
                None => Ok(()),
                Some(vr) => Err(FmuError(format!(
                    "{function}: value reference {vr} is no {type_name} variable: this FMU has Float64 variables and one UInt32 (substeps); see modelDescription.xml"
                ))),
            }
        })
    }
}

/// Getters and setters `(instance, vrs, nvrs, values, nvalues)` of types without variables.
macro_rules! no_variables {
    ($($get:ident, $set:ident, $t:ty, $type_name:literal;)*) => {$(
        #[doc = concat!("`", stringify!($get), "`: this FMU has no ", $type_name, " variable.")]
        ///
        /// # Safety
        /// FMI 3.0's contract for the arguments.
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            instance: Fmi3Instance,
            value_references: *const Fmi3ValueReference,
            n_value_references: usize,
            _values: *mut $t,
            _n_values: usize,
        ) -> Fmi3Status {
            // SAFETY: per FMI 3.0.
            unsafe { no_variable_of(instance, stringify!($get), $type_name, value_references, n_value_references) }
        }

        #[doc = concat!("`", stringify!($set), "`: this FMU has no ", $type_name, " variable.")]
        ///
        /// # Safety
        /// FMI 3.0's contract for the arguments.
        #[no_mangle]
        pub unsafe extern "C" fn $set(
            instance: Fmi3Instance,
            value_references: *const Fmi3ValueReference,
            n_value_references: usize,
            _values: *const $t,
            _n_values: usize,
        ) -> Fmi3Status {
            // SAFETY: per FMI 3.0.
            unsafe { no_variable_of(instance, stringify!($set), $type_name, value_references, n_value_references) }
        }
    )*};
}

no_variables! {
    fmi3GetFloat32, fmi3SetFloat32, f32, "Float32";
    fmi3GetInt8, fmi3SetInt8, i8, "Int8";
    fmi3GetUInt8, fmi3SetUInt8, u8, "UInt8";
    fmi3GetInt16, fmi3SetInt16, i16, "Int16";
    fmi3GetUInt16, fmi3SetUInt16, u16, "UInt16";
    fmi3GetInt32, fmi3SetInt32, i32, "Int32";
    fmi3GetInt64, fmi3SetInt64, i64, "Int64";
    fmi3GetUInt64, fmi3SetUInt64, u64, "UInt64";
    fmi3GetBoolean, fmi3SetBoolean, Fmi3Boolean, "Boolean";
    fmi3GetString, fmi3SetString, Fmi3String, "String";
}

/// `fmi3GetBinary`: this FMU has no Binary variable.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    _value_sizes: *mut usize,
    _values: *mut Fmi3Binary,
    _n_values: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        no_variable_of(
            instance,
            "fmi3GetBinary",
            "Binary",
            value_references,
            n_value_references,
        )
    }
}

/// `fmi3SetBinary`: this FMU has no Binary variable.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    _value_sizes: *const usize,
    _values: *const Fmi3Binary,
    _n_values: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        no_variable_of(
            instance,
            "fmi3SetBinary",
            "Binary",
            value_references,
            n_value_references,
        )
    }
}

/// `fmi3GetClock`: this FMU has no clock.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    _values: *mut Fmi3Clock,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        no_variable_of(
            instance,
            "fmi3GetClock",
            "Clock",
            value_references,
            n_value_references,
        )
    }
}

/// `fmi3SetClock`: this FMU has no clock.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    instance: Fmi3Instance,
    value_references: *const Fmi3ValueReference,
    n_value_references: usize,
    _values: *const Fmi3Clock,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        no_variable_of(
            instance,
            "fmi3SetClock",
            "Clock",
            value_references,
            n_value_references,
        )
    }
}

// ---------------------------------------------------------------------------------------
// Variable dependencies, FMU state, derivatives
// ---------------------------------------------------------------------------------------

/// `fmi3GetNumberOfVariableDependencies`: refused (providesPerElementDependencies is
/// false).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(
    instance: Fmi3Instance,
    _value_reference: Fmi3ValueReference,
    _n_dependencies: *mut usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3GetNumberOfVariableDependencies: this FMU gives no per-element dependencies",
        )
    }
}

/// `fmi3GetVariableDependencies`: refused (providesPerElementDependencies is false).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetVariableDependencies(
    instance: Fmi3Instance,
    _dependent: Fmi3ValueReference,
    _element_indices_of_dependent: *mut usize,
    _independents: *mut Fmi3ValueReference,
    _element_indices_of_independents: *mut usize,
    _dependency_kinds: *mut Fmi3DependencyKind,
    _n_dependencies: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3GetVariableDependencies: this FMU gives no per-element dependencies",
        )
    }
}

/// `fmi3GetFMUState`: a copy of the whole state (parameters, torques, the arm's angles
/// and rates, time, mode) into a new state, or into `*FMUState` if it is one already.
///
/// # Safety
/// FMI 3.0's contract for the arguments: `fmu_state` points to null or to a state this FMU
/// made and did not free.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetFMUState(
    instance: Fmi3Instance,
    fmu_state: *mut Fmi3FmuState,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            let slot = fmu_state
                .as_mut()
                .ok_or_else(|| FmuError("fmi3GetFMUState: FMUState is a null pointer".into()))?;
            match slot.cast::<Snapshot>().as_mut() {
                Some(existing) if existing.magic == SNAPSHOT_MAGIC => {
                    existing.model = i.model.clone();
                }
                Some(_) => {
                    return Err(FmuError(
                        "fmi3GetFMUState: *FMUState is not a state of this FMU: pass a pointer to null for a new state".into(),
                    ))
                }
                None => {
                    let snapshot = Box::new(Snapshot {
                        magic: SNAPSHOT_MAGIC,
                        model: i.model.clone(),
                    });
                    *slot = Box::into_raw(snapshot).cast();
                }
            }
            Ok(())
        })
    }
}

/// `fmi3SetFMUState`: the instance takes the state back exactly.
///
/// # Safety
/// FMI 3.0's contract for the arguments: `fmu_state` is a state this FMU made and did not
/// free.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetFMUState(
    instance: Fmi3Instance,
    fmu_state: Fmi3FmuState,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| match fmu_state.cast::<Snapshot>().as_ref() {
            Some(s) if s.magic == SNAPSHOT_MAGIC => {
                if !s.model.same_kind(&i.model) {
                    return Err(FmuError(
                        "fmi3SetFMUState: the state is of another FMU (another arm, or a controller)".into(),
                    ));
                }
                i.model = s.model.clone();
                Ok(())
            }
            Some(_) => Err(FmuError(
                "fmi3SetFMUState: FMUState is not a state of this FMU".into(),
            )),
            None => Err(FmuError(
                "fmi3SetFMUState: FMUState is a null pointer".into(),
            )),
        })
    }
}

/// `fmi3FreeFMUState`: frees `*FMUState` and sets it to null (null is ignored).
///
/// # Safety
/// FMI 3.0's contract for the arguments: `*fmu_state` is null or a state this FMU made
/// and did not free.
#[no_mangle]
pub unsafe extern "C" fn fmi3FreeFMUState(
    instance: Fmi3Instance,
    fmu_state: *mut Fmi3FmuState,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |_| {
            let Some(slot) = fmu_state.as_mut() else {
                return Ok(());
            };
            let ptr = slot.cast::<Snapshot>();
            match ptr.as_mut() {
                None => Ok(()),
                Some(s) if s.magic == SNAPSHOT_MAGIC => {
                    s.magic = 0;
                    drop(Box::from_raw(ptr));
                    *slot = std::ptr::null_mut();
                    Ok(())
                }
                Some(_) => Err(FmuError(
                    "fmi3FreeFMUState: FMUState is not a state of this FMU".into(),
                )),
            }
        })
    }
}

/// `fmi3SerializedFMUStateSize`: refused (canSerializeFMUState is false).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializedFMUStateSize(
    instance: Fmi3Instance,
    _fmu_state: Fmi3FmuState,
    _size: *mut usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3SerializedFMUStateSize: this FMU cannot serialise its state (use fmi3GetFMUState)",
        )
    }
}

/// `fmi3SerializeFMUState`: refused (canSerializeFMUState is false).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SerializeFMUState(
    instance: Fmi3Instance,
    _fmu_state: Fmi3FmuState,
    _serialized_state: *mut Fmi3Byte,
    _size: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3SerializeFMUState: this FMU cannot serialise its state (use fmi3GetFMUState)",
        )
    }
}

/// `fmi3DeserializeFMUState`: refused (canSerializeFMUState is false).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3DeserializeFMUState(
    instance: Fmi3Instance,
    _serialized_state: *const Fmi3Byte,
    _size: usize,
    _fmu_state: *mut Fmi3FmuState,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3DeserializeFMUState: this FMU cannot serialise its state (use fmi3GetFMUState)",
        )
    }
}

/// `fmi3GetDirectionalDerivative`: refused (providesDirectionalDerivatives is false).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3GetDirectionalDerivative(
    instance: Fmi3Instance,
    _unknowns: *const Fmi3ValueReference,
    _n_unknowns: usize,
    _knowns: *const Fmi3ValueReference,
    _n_knowns: usize,
    _seed: *const f64,
    _n_seed: usize,
    _sensitivity: *mut f64,
    _n_sensitivity: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3GetDirectionalDerivative: this FMU gives no derivatives",
        )
    }
}

/// `fmi3GetAdjointDerivative`: refused (providesAdjointDerivatives is false).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3GetAdjointDerivative(
    instance: Fmi3Instance,
    _unknowns: *const Fmi3ValueReference,
    _n_unknowns: usize,
    _knowns: *const Fmi3ValueReference,
    _n_knowns: usize,
    _seed: *const f64,
    _n_seed: usize,
    _sensitivity: *mut f64,
    _n_sensitivity: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3GetAdjointDerivative: this FMU gives no derivatives",
        )
    }
}

// ---------------------------------------------------------------------------------------
// Configuration mode, clocks, discrete states (none)
// ---------------------------------------------------------------------------------------

/// `fmi3EnterConfigurationMode`: refused (no structural parameters).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3EnterConfigurationMode: this FMU has no structural parameters",
        )
    }
}

/// `fmi3ExitConfigurationMode`: refused (no structural parameters).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3ExitConfigurationMode: this FMU has no structural parameters",
        )
    }
}

/// `fmi3GetIntervalDecimal`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetIntervalDecimal(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _intervals: *mut f64,
    _qualifiers: *mut Fmi3IntervalQualifier,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3GetIntervalDecimal: this FMU has no clocks") }
}

/// `fmi3GetIntervalFraction`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetIntervalFraction(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _counters: *mut u64,
    _resolutions: *mut u64,
    _qualifiers: *mut Fmi3IntervalQualifier,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3GetIntervalFraction: this FMU has no clocks") }
}

/// `fmi3GetShiftDecimal`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetShiftDecimal(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _shifts: *mut f64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3GetShiftDecimal: this FMU has no clocks") }
}

/// `fmi3GetShiftFraction`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetShiftFraction(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _counters: *mut u64,
    _resolutions: *mut u64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3GetShiftFraction: this FMU has no clocks") }
}

/// `fmi3SetIntervalDecimal`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetIntervalDecimal(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _intervals: *const f64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3SetIntervalDecimal: this FMU has no clocks") }
}

/// `fmi3SetIntervalFraction`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetIntervalFraction(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _counters: *const u64,
    _resolutions: *const u64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3SetIntervalFraction: this FMU has no clocks") }
}

/// `fmi3SetShiftDecimal`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetShiftDecimal(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _shifts: *const f64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3SetShiftDecimal: this FMU has no clocks") }
}

/// `fmi3SetShiftFraction`: refused (no clocks).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3SetShiftFraction(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _counters: *const u64,
    _resolutions: *const u64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe { refuse(instance, "fmi3SetShiftFraction: this FMU has no clocks") }
}

/// `fmi3EvaluateDiscreteStates`: refused (no discrete states).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3EvaluateDiscreteStates: this FMU has no discrete states",
        )
    }
}

/// `fmi3UpdateDiscreteStates`: refused (no event mode).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3UpdateDiscreteStates(
    instance: Fmi3Instance,
    _discrete_states_need_update: *mut Fmi3Boolean,
    _terminate_simulation: *mut Fmi3Boolean,
    _nominals_of_continuous_states_changed: *mut Fmi3Boolean,
    _values_of_continuous_states_changed: *mut Fmi3Boolean,
    _next_event_time_defined: *mut Fmi3Boolean,
    _next_event_time: *mut f64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3UpdateDiscreteStates: this FMU has no event mode",
        )
    }
}

// ---------------------------------------------------------------------------------------
// Model exchange (not offered)
// ---------------------------------------------------------------------------------------

/// Model-exchange functions `(instance, array, n)` and `(instance)`: refused.
macro_rules! no_model_exchange {
    ($($name:ident ( $($arg:ident : $t:ty),* );)*) => {$(
        #[doc = concat!("`", stringify!($name), "`: refused, the FMU is co-simulation only.")]
        ///
        /// # Safety
        /// FMI 3.0's contract for the arguments.
        #[no_mangle]
        pub unsafe extern "C" fn $name(instance: Fmi3Instance $(, $arg: $t)*) -> Fmi3Status {
            $(let _ = $arg;)*
            // SAFETY: per FMI 3.0.
            unsafe { refuse(instance, concat!(stringify!($name), ": this FMU is for co-simulation only")) }
        }
    )*};
}

no_model_exchange! {
    fmi3EnterContinuousTimeMode();
    fmi3CompletedIntegratorStep(_no_set_fmu_state_prior: Fmi3Boolean, _enter_event_mode: *mut Fmi3Boolean, _terminate_simulation: *mut Fmi3Boolean);
    fmi3SetTime(_time: f64);
    fmi3SetContinuousStates(_states: *const f64, _n: usize);
    fmi3GetContinuousStateDerivatives(_derivatives: *mut f64, _n: usize);
    fmi3GetEventIndicators(_indicators: *mut f64, _n: usize);
    fmi3GetContinuousStates(_states: *mut f64, _n: usize);
    fmi3GetNominalsOfContinuousStates(_nominals: *mut f64, _n: usize);
    fmi3GetNumberOfEventIndicators(_n: *mut usize);
    fmi3GetNumberOfContinuousStates(_n: *mut usize);
}

// ---------------------------------------------------------------------------------------
// Co-simulation
// ---------------------------------------------------------------------------------------

/// `fmi3EnterStepMode`: nothing to do in step mode (the FMU has no event mode), refused
/// elsewhere.
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3EnterStepMode(instance: Fmi3Instance) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            if i.model.mode() == crate::instance::Mode::Step {
                Ok(())
            } else {
                Err(FmuError(format!(
                    "fmi3EnterStepMode in state {:?}: this FMU has no event mode; it is in step mode after fmi3ExitInitializationMode",
                    i.model.mode()
                )))
            }
        })
    }
}

/// `fmi3GetOutputDerivatives`: refused (maxOutputDerivativeOrder is 0).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3GetOutputDerivatives(
    instance: Fmi3Instance,
    _value_references: *const Fmi3ValueReference,
    _n_value_references: usize,
    _orders: *const i32,
    _values: *mut f64,
    _n_values: usize,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3GetOutputDerivatives: this FMU gives no output derivatives",
        )
    }
}

/// `fmi3DoStep`: the arm holds the torques over the step and advances (a controller commits
/// its sample); never returns early
/// and never asks for event handling or termination.
///
/// # Safety
/// FMI 3.0's contract for the arguments: the four out-pointers are null or writable.
#[no_mangle]
#[allow(clippy::too_many_arguments)]
pub unsafe extern "C" fn fmi3DoStep(
    instance: Fmi3Instance,
    current_communication_point: f64,
    communication_step_size: f64,
    _no_set_fmu_state_prior_to_current_point: Fmi3Boolean,
    event_handling_needed: *mut Fmi3Boolean,
    terminate_simulation: *mut Fmi3Boolean,
    early_return: *mut Fmi3Boolean,
    last_successful_time: *mut f64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        with_instance(instance, |i| {
            let result = i
                .model
                .do_step(current_communication_point, communication_step_size);
            for flag in [event_handling_needed, terminate_simulation, early_return] {
                if let Some(f) = flag.as_mut() {
                    *f = false;
                }
            }
            if let Some(t) = last_successful_time.as_mut() {
                *t = i.model.time();
            }
            result
        })
    }
}

/// `fmi3ActivateModelPartition`: refused (scheduled execution is not offered).
///
/// # Safety
/// FMI 3.0's contract for the arguments.
#[no_mangle]
pub unsafe extern "C" fn fmi3ActivateModelPartition(
    instance: Fmi3Instance,
    _clock_reference: Fmi3ValueReference,
    _activation_time: f64,
) -> Fmi3Status {
    // SAFETY: per FMI 3.0.
    unsafe {
        refuse(
            instance,
            "fmi3ActivateModelPartition: this FMU is for co-simulation only",
        )
    }
}
