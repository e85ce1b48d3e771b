//! The FMI 3.0 C types the API uses (`fmi3PlatformTypes.h` and `fmi3FunctionTypes.h` of
//! the FMI 3.0 standard), written out: the header is small, and the crates that bind it
//! generate the bindings with bindgen at build time (see `docs/fmi.md`).

use std::ffi::{c_char, c_void};

/// `fmi3Instance`.
pub type Fmi3Instance = *mut c_void;
/// `fmi3InstanceEnvironment`.
pub type Fmi3InstanceEnvironment = *mut c_void;
/// `fmi3FMUState`.
pub type Fmi3FmuState = *mut c_void;
/// `fmi3ValueReference`.
pub type Fmi3ValueReference = u32;
/// `fmi3Boolean` (C99 `bool`).
pub type Fmi3Boolean = bool;
/// `fmi3String`.
pub type Fmi3String = *const c_char;
/// `fmi3Byte`.
pub type Fmi3Byte = u8;
/// `fmi3Binary`.
pub type Fmi3Binary = *const Fmi3Byte;
/// `fmi3Clock` (C99 `bool`).
pub type Fmi3Clock = bool;

/// `fmi3Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi3Status {
    /// `fmi3OK`.
    Ok = 0,
    /// `fmi3Warning`.
    Warning = 1,
    /// `fmi3Discard`.
    Discard = 2,
    /// `fmi3Error`.
    Error = 3,
    /// `fmi3Fatal`.
    Fatal = 4,
}

/// `fmi3DependencyKind` (passed as a C enum: an `int`).
pub type Fmi3DependencyKind = i32;
/// `fmi3IntervalQualifier` (a C enum: an `int`).
pub type Fmi3IntervalQualifier = i32;

/// `fmi3LogMessageCallback`.
pub type Fmi3LogMessageCallback = Option<
    unsafe extern "C" fn(
        instance_environment: Fmi3InstanceEnvironment,
        status: Fmi3Status,
        category: Fmi3String,
        message: Fmi3String,
    ),
>;

/// `fmi3IntermediateUpdateCallback` (never called: the FMU gives no intermediate updates).
pub type Fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        instance_environment: Fmi3InstanceEnvironment,
        intermediate_update_time: f64,
        intermediate_variable_set_requested: Fmi3Boolean,
        intermediate_variable_get_requested: Fmi3Boolean,
        intermediate_step_finished: Fmi3Boolean,
        can_return_early: Fmi3Boolean,
        early_return_requested: *mut Fmi3Boolean,
        early_return_time: *mut f64,
    ),
>;

/// `fmi3ClockUpdateCallback` (scheduled execution, which the FMU does not offer).
pub type Fmi3ClockUpdateCallback =
    Option<unsafe extern "C" fn(instance_environment: Fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` and `fmi3UnlockPreemptionCallback`.
pub type Fmi3PreemptionCallback = Option<unsafe extern "C" fn()>;

/// The types of the FMI 3.0 functions an importer looks up by name (`fmi3InstantiateCoSimulation`,
/// `fmi3FreeInstance`, `fmi3EnterInitializationMode`, the argument-less calls, `fmi3DoStep`,
/// `fmi3GetFloat64`, `fmi3SetFloat64`, `fmi3SetUInt32`, the FMU-state calls, `fmi3GetVersion`).
pub mod fns {
    use super::*;

    /// `fmi3InstantiateCoSimulation`.
    pub type Instantiate = unsafe extern "C" fn(
        Fmi3String,
        Fmi3String,
        Fmi3String,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        Fmi3Boolean,
        *const Fmi3ValueReference,
        usize,
        Fmi3InstanceEnvironment,
        Fmi3LogMessageCallback,
        Fmi3IntermediateUpdateCallback,
    ) -> Fmi3Instance;
    /// `fmi3FreeInstance`.
    pub type Free = unsafe extern "C" fn(Fmi3Instance);
    /// `fmi3EnterInitializationMode`.
    pub type EnterInit =
        unsafe extern "C" fn(Fmi3Instance, Fmi3Boolean, f64, f64, Fmi3Boolean, f64) -> Fmi3Status;
    /// A call with the instance alone (`fmi3ExitInitializationMode`, `fmi3Terminate`, `fmi3Reset`).
    pub type Plain = unsafe extern "C" fn(Fmi3Instance) -> Fmi3Status;
    /// `fmi3DoStep`.
    pub type DoStep = unsafe extern "C" fn(
        Fmi3Instance,
        f64,
        f64,
        Fmi3Boolean,
        *mut Fmi3Boolean,
        *mut Fmi3Boolean,
        *mut Fmi3Boolean,
        *mut f64,
    ) -> Fmi3Status;
    /// `fmi3GetFloat64`.
    pub type GetF64 = unsafe extern "C" fn(
        Fmi3Instance,
        *const Fmi3ValueReference,
        usize,
        *mut f64,
        usize,
    ) -> Fmi3Status;
    /// `fmi3SetFloat64`.
    pub type SetF64 = unsafe extern "C" fn(
        Fmi3Instance,
        *const Fmi3ValueReference,
        usize,
        *const f64,
        usize,
    ) -> Fmi3Status;
    /// `fmi3SetUInt32`.
    pub type SetU32 = unsafe extern "C" fn(
        Fmi3Instance,
        *const Fmi3ValueReference,
        usize,
        *const u32,
        usize,
    ) -> Fmi3Status;
    /// `fmi3GetFMUState`.
    pub type GetState = unsafe extern "C" fn(Fmi3Instance, *mut Fmi3FmuState) -> Fmi3Status;
    /// `fmi3SetFMUState`.
    pub type SetState = unsafe extern "C" fn(Fmi3Instance, Fmi3FmuState) -> Fmi3Status;
    /// `fmi3FreeFMUState`.
    pub type FreeState = unsafe extern "C" fn(Fmi3Instance, *mut Fmi3FmuState) -> Fmi3Status;
    /// `fmi3GetVersion`.
    pub type Version = unsafe extern "C" fn() -> *const c_char;
}
