//! A minimal FMI 3.0 co-simulation importer for the tests: loads an FMU's shared library
//! with libloading, instantiates it and calls the functions the tests need, collecting
//! what the FMU logs. It is shared by `fmu/tests/api.rs` and `cli/tests/export_fmu.rs`
//! (included with `#[path]`).
#![allow(dead_code, clippy::unwrap_used, missing_docs)]

use cosim_fmu::fmi3::*;
use std::ffi::{c_void, CStr, CString};
use std::path::Path;
use std::sync::Mutex;

use cosim_fmu::fmi3::fns::*;

/// The loaded library and the functions the tests call.
pub struct Fmu {
    pub instantiate: Instantiate,
    pub free: Free,
    pub enter_init: EnterInit,
    pub exit_init: Plain,
    pub terminate: Plain,
    pub reset: Plain,
    pub do_step: DoStep,
    pub get_f64: GetF64,
    pub set_f64: SetF64,
    pub set_u32: SetU32,
    pub get_state: GetState,
    pub set_state: SetState,
    pub free_state: GetState,
    pub version: Version,
    // Last: the functions above point into it.
    _lib: libloading::Library,
}

/// Every function FMI 3.0 declares (`fmi3Functions.h`): an importer may look each up.
pub const FMI3_FUNCTIONS: &[&str] = &[
    "fmi3GetVersion",
    "fmi3SetDebugLogging",
    "fmi3InstantiateModelExchange",
    "fmi3InstantiateCoSimulation",
    "fmi3InstantiateScheduledExecution",
    "fmi3FreeInstance",
    "fmi3EnterInitializationMode",
    "fmi3ExitInitializationMode",
    "fmi3EnterEventMode",
    "fmi3Terminate",
    "fmi3Reset",
    "fmi3GetFloat32",
    "fmi3GetFloat64",
    "fmi3GetInt8",
    "fmi3GetUInt8",
    "fmi3GetInt16",
    "fmi3GetUInt16",
    "fmi3GetInt32",
    "fmi3GetUInt32",
    "fmi3GetInt64",
    "fmi3GetUInt64",
    "fmi3GetBoolean",
    "fmi3GetString",
    "fmi3GetBinary",
    "fmi3GetClock",
    "fmi3SetFloat32",
    "fmi3SetFloat64",
    "fmi3SetInt8",
    "fmi3SetUInt8",
    "fmi3SetInt16",
    "fmi3SetUInt16",
    "fmi3SetInt32",
    "fmi3SetUInt32",
    "fmi3SetInt64",
    "fmi3SetUInt64",
    "fmi3SetBoolean",
    "fmi3SetString",
    "fmi3SetBinary",
    "fmi3SetClock",
    "fmi3GetNumberOfVariableDependencies",
    "fmi3GetVariableDependencies",
    "fmi3GetFMUState",
    "fmi3SetFMUState",
    "fmi3FreeFMUState",
    "fmi3SerializedFMUStateSize",
    "fmi3SerializeFMUState",
    "fmi3DeserializeFMUState",
    "fmi3GetDirectionalDerivative",
    "fmi3GetAdjointDerivative",
    "fmi3EnterConfigurationMode",
    "fmi3ExitConfigurationMode",
    "fmi3GetIntervalDecimal",
    "fmi3GetIntervalFraction",
    "fmi3GetShiftDecimal",
    "fmi3GetShiftFraction",
    "fmi3SetIntervalDecimal",
    "fmi3SetIntervalFraction",
    "fmi3SetShiftDecimal",
    "fmi3SetShiftFraction",
    "fmi3EvaluateDiscreteStates",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3GetContinuousStates",
    "fmi3GetNominalsOfContinuousStates",
    "fmi3GetNumberOfEventIndicators",
    "fmi3GetNumberOfContinuousStates",
    "fmi3EnterStepMode",
    "fmi3GetOutputDerivatives",
    "fmi3DoStep",
    "fmi3ActivateModelPartition",
];

impl Fmu {
    /// Loads the shared library at `path`.
    pub fn load(path: &Path) -> Fmu {
        // SAFETY: the library is cosim's FMU binary, whose initialisers are Rust's own.
        let lib = unsafe { libloading::Library::new(path) }
            .unwrap_or_else(|e| panic!("loading {}: {e}", path.display()));
        macro_rules! f {
            ($name:literal) => {
                // SAFETY: the symbol is the FMI 3.0 function of that name and type.
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }
                    .unwrap_or_else(|e| panic!("{}: {e}", $name))
            };
        }
        Fmu {
            instantiate: f!("fmi3InstantiateCoSimulation"),
            free: f!("fmi3FreeInstance"),
            enter_init: f!("fmi3EnterInitializationMode"),
            exit_init: f!("fmi3ExitInitializationMode"),
            terminate: f!("fmi3Terminate"),
            reset: f!("fmi3Reset"),
            do_step: f!("fmi3DoStep"),
            get_f64: f!("fmi3GetFloat64"),
            set_f64: f!("fmi3SetFloat64"),
            set_u32: f!("fmi3SetUInt32"),
            get_state: f!("fmi3GetFMUState"),
            set_state: f!("fmi3SetFMUState"),
            free_state: f!("fmi3FreeFMUState"),
            version: f!("fmi3GetVersion"),
            _lib: lib,
        }
    }

    /// Whether the library exports `name`.
    pub fn has(&self, name: &str) -> bool {
        let symbol = format!("{name}\0");
        // SAFETY: only looked up, never called.
        unsafe { self._lib.get::<*const c_void>(symbol.as_bytes()) }.is_ok()
    }

    /// `fmi3GetVersion`.
    pub fn version(&self) -> String {
        // SAFETY: a static NUL-terminated string.
        unsafe { CStr::from_ptr((self.version)()) }
            .to_string_lossy()
            .into_owned()
    }
}

/// What the FMU logged.
type Log = Mutex<Vec<String>>;

unsafe extern "C" fn log_message(
    environment: Fmi3InstanceEnvironment,
    _status: Fmi3Status,
    _category: Fmi3String,
    message: Fmi3String,
) {
    // SAFETY: the environment is the Log of the instance; the message a C string.
    let (log, text) = unsafe {
        (
            &*(environment as *const Log),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    log.lock().unwrap().push(text);
}

/// One instance, freed on drop.
pub struct Instance<'a> {
    pub fmu: &'a Fmu,
    pub ptr: Fmi3Instance,
    log: Box<Log>,
}

impl<'a> Instance<'a> {
    /// `fmi3InstantiateCoSimulation`; the FMU's log if it returned null.
    pub fn new(fmu: &'a Fmu, token: &str, resources: &Path) -> Result<Self, Vec<String>> {
        let log: Box<Log> = Box::default();
        let name = CString::new("test").unwrap();
        let token = CString::new(token).unwrap();
        let mut dir = resources.display().to_string();
        dir.push('/');
        let dir = CString::new(dir).unwrap();
        // SAFETY: FMI 3.0 arguments; the log outlives the instance (both are dropped
        // together, the instance first).
        let ptr = unsafe {
            (fmu.instantiate)(
                name.as_ptr(),
                token.as_ptr(),
                dir.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                &*log as *const Log as *mut c_void,
                Some(log_message),
                None,
            )
        };
        if ptr.is_null() {
            return Err(log.lock().unwrap().clone());
        }
        Ok(Self { fmu, ptr, log })
    }

    /// What the FMU logged so far.
    pub fn messages(&self) -> Vec<String> {
        self.log.lock().unwrap().clone()
    }

    pub fn set(&self, vrs: &[u32], values: &[f64]) -> Fmi3Status {
        // SAFETY: slices of their lengths.
        unsafe {
            (self.fmu.set_f64)(
                self.ptr,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    pub fn set_u32(&self, vrs: &[u32], values: &[u32]) -> Fmi3Status {
        // SAFETY: slices of their lengths.
        unsafe {
            (self.fmu.set_u32)(
                self.ptr,
                vrs.as_ptr(),
                vrs.len(),
                values.as_ptr(),
                values.len(),
            )
        }
    }

    pub fn get(&self, vrs: &[u32]) -> Result<Vec<f64>, Fmi3Status> {
        let mut out = vec![0.0; vrs.len()];
        // SAFETY: slices of their lengths.
        let s = unsafe {
            (self.fmu.get_f64)(
                self.ptr,
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        };
        if s == Fmi3Status::Ok {
            Ok(out)
        } else {
            Err(s)
        }
    }

    /// Enter and exit initialisation at `start`.
    pub fn initialise(&self, start: f64) -> Fmi3Status {
        // SAFETY: a live instance.
        unsafe {
            let s = (self.fmu.enter_init)(self.ptr, false, 0.0, start, false, 0.0);
            if s != Fmi3Status::Ok {
                return s;
            }
            (self.fmu.exit_init)(self.ptr)
        }
    }

    pub fn step(&self, t: f64, h: f64) -> Fmi3Status {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        // SAFETY: a live instance and four writable out-values.
        let s = unsafe {
            (self.fmu.do_step)(
                self.ptr,
                t,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        if s == Fmi3Status::Ok {
            assert!(!event && !terminate && !early);
            assert_eq!(last, t + h);
        }
        s
    }

    pub fn reset(&self) -> Fmi3Status {
        // SAFETY: a live instance.
        unsafe { (self.fmu.reset)(self.ptr) }
    }

    pub fn get_state(&self, state: &mut Fmi3FmuState) -> Fmi3Status {
        // SAFETY: a live instance; state is null or one of its states.
        unsafe { (self.fmu.get_state)(self.ptr, state) }
    }

    pub fn set_state(&self, state: Fmi3FmuState) -> Fmi3Status {
        // SAFETY: a live instance and one of its states.
        unsafe { (self.fmu.set_state)(self.ptr, state) }
    }

    pub fn free_state(&self, state: &mut Fmi3FmuState) -> Fmi3Status {
        // SAFETY: a live instance; state is null or one of its states.
        unsafe { (self.fmu.free_state)(self.ptr, state) }
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: a live instance, freed once.
        unsafe { (self.fmu.free)(self.ptr) };
    }
}
