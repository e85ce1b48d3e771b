//! The C types of FMI 2.0 (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`) that the FMU's
//! FMI 2.0 functions ([`crate::api2`]) and the FMI 2.0 importer use.

use std::ffi::{c_char, c_void};

/// `fmi2Component`: an instance.
pub type Fmi2Component = *mut c_void;
/// `fmi2ComponentEnvironment`: the importer's pointer, passed back to its callbacks.
pub type Fmi2ComponentEnvironment = *mut c_void;
/// `fmi2FMUstate`.
pub type Fmi2FmuState = *mut c_void;
/// `fmi2ValueReference`.
pub type Fmi2ValueReference = u32;
/// `fmi2Boolean` (an `int`: 0 false, 1 true).
pub type Fmi2Boolean = i32;
/// `fmi2String`.
pub type Fmi2String = *const c_char;

/// `fmi2True`.
pub const FMI2_TRUE: Fmi2Boolean = 1;
/// `fmi2False`.
pub const FMI2_FALSE: Fmi2Boolean = 0;

/// `fmi2Status`.
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Fmi2Status {
    /// `fmi2OK`.
    Ok = 0,
    /// `fmi2Warning`.
    Warning = 1,
    /// `fmi2Discard`.
    Discard = 2,
    /// `fmi2Error`.
    Error = 3,
    /// `fmi2Fatal`.
    Fatal = 4,
    /// `fmi2Pending`.
    Pending = 5,
}

/// `fmi2Type`: `fmi2ModelExchange` (0) or `fmi2CoSimulation` (1), passed as an `int`.
pub type Fmi2Type = i32;
/// `fmi2CoSimulation`.
pub const FMI2_CO_SIMULATION: Fmi2Type = 1;

/// `fmi2StatusKind` (an `int`).
pub type Fmi2StatusKind = i32;

/// `fmi2CallbackLogger`: printf-like, `message` a format and its arguments after it.
pub type Fmi2CallbackLogger = Option<
    unsafe extern "C" fn(
        Fmi2ComponentEnvironment,
        Fmi2String,
        Fmi2Status,
        Fmi2String,
        Fmi2String,
        ...
    ),
>;
/// `fmi2CallbackAllocateMemory`.
pub type Fmi2CallbackAllocateMemory = Option<unsafe extern "C" fn(usize, usize) -> *mut c_void>;
/// `fmi2CallbackFreeMemory`.
pub type Fmi2CallbackFreeMemory = Option<unsafe extern "C" fn(*mut c_void)>;
/// `fmi2StepFinished` (asynchronous steps, which the FMU does not do).
pub type Fmi2StepFinished = Option<unsafe extern "C" fn(Fmi2ComponentEnvironment, Fmi2Status)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
#[derive(Clone, Copy, Debug)]
pub struct Fmi2CallbackFunctions {
    /// `logger`.
    pub logger: Fmi2CallbackLogger,
    /// `allocateMemory`.
    pub allocate_memory: Fmi2CallbackAllocateMemory,
    /// `freeMemory`.
    pub free_memory: Fmi2CallbackFreeMemory,
    /// `stepFinished`.
    pub step_finished: Fmi2StepFinished,
    /// `componentEnvironment`.
    pub component_environment: Fmi2ComponentEnvironment,
}

/// The types of the FMI 2.0 functions an importer looks up by name.
pub mod fns {
    use super::*;

    /// `fmi2Instantiate`.
    pub type Instantiate = unsafe extern "C" fn(
        Fmi2String,
        Fmi2Type,
        Fmi2String,
        Fmi2String,
        *const Fmi2CallbackFunctions,
        Fmi2Boolean,
        Fmi2Boolean,
    ) -> Fmi2Component;
    /// `fmi2FreeInstance`.
    pub type Free = unsafe extern "C" fn(Fmi2Component);
    /// `fmi2SetupExperiment`.
    pub type SetupExperiment =
        unsafe extern "C" fn(Fmi2Component, Fmi2Boolean, f64, f64, Fmi2Boolean, f64) -> Fmi2Status;
    /// `fmi2EnterInitializationMode`, `fmi2ExitInitializationMode`, `fmi2Reset`,
    /// `fmi2Terminate`.
    pub type Plain = unsafe extern "C" fn(Fmi2Component) -> Fmi2Status;
    /// `fmi2DoStep`.
    pub type DoStep = unsafe extern "C" fn(Fmi2Component, f64, f64, Fmi2Boolean) -> Fmi2Status;
    /// `fmi2GetReal`.
    pub type GetReal = unsafe extern "C" fn(
        Fmi2Component,
        *const Fmi2ValueReference,
        usize,
        *mut f64,
    ) -> Fmi2Status;
    /// `fmi2SetReal`.
    pub type SetReal = unsafe extern "C" fn(
        Fmi2Component,
        *const Fmi2ValueReference,
        usize,
        *const f64,
    ) -> Fmi2Status;
    /// `fmi2GetFMUstate`.
    pub type GetState = unsafe extern "C" fn(Fmi2Component, *mut Fmi2FmuState) -> Fmi2Status;
    /// `fmi2SetFMUstate`.
    pub type SetState = unsafe extern "C" fn(Fmi2Component, Fmi2FmuState) -> Fmi2Status;
    /// `fmi2FreeFMUstate`.
    pub type FreeState = unsafe extern "C" fn(Fmi2Component, *mut Fmi2FmuState) -> Fmi2Status;
}
