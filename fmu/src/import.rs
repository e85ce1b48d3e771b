//! An FMI 3.0 co-simulation FMU as a [`Plant`] (the cargo feature `import`): one instance
//! per lane, torques in, joint angles and rates out, by the default names of cosim's own
//! FMU (`tau[i]`, `q[i]`, `qd[i]`, and `q0[i]`, `qd0[i]` for the initial state; `gravity[1..3]`
//! if present). The start of `--plant-fmu` (issue 23); not yet on the command line.
//!
//! [`FmuPlant::open_dir`] reads an extracted FMU: its `modelDescription.xml` is checked
//! before anything is loaded (FMI 3.0, co-simulation, every mapped variable present with
//! the right type, causality and variability, as many joints as the arm), then the binary
//! `binaries/x86_64-linux/<modelIdentifier>.so` is loaded. A lane is reset by
//! re-initialisation (`fmi3Reset`, the initial state as parameters, initialisation mode);
//! a lane whose FMU refuses a step reads NaN until it is reset, as a bad lane of the
//! built-in plants does.

use crate::fmi3::*;
use cosim_bus::PlantStatus;
use cosim_plant::Plant;
use quick_xml::events::Event;
use quick_xml::Reader;
use std::collections::HashMap;
use std::ffi::{c_void, CString};
use std::path::{Path, PathBuf};

/// Why an FMU cannot be a plant: what is wrong, naming the file or variable.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportError(pub String);

impl std::fmt::Display for ImportError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for ImportError {}

fn fail<T>(message: impl Into<String>) -> Result<T, ImportError> {
    Err(ImportError(message.into()))
}

/// A variable of the model description.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    /// Its type element (`Float64`, `UInt32`, ...).
    pub kind: String,
    /// `valueReference`.
    pub vr: u32,
    /// `causality` (default `local`).
    pub causality: String,
    /// `variability` (default `continuous` for Float64, `discrete` otherwise).
    pub variability: String,
}

/// What the plant needs of `modelDescription.xml`.
#[derive(Clone, Debug, PartialEq)]
pub struct Description {
    /// `fmiVersion`.
    pub fmi_version: String,
    /// `modelName`.
    pub model_name: String,
    /// `instantiationToken`.
    pub token: String,
    /// The `CoSimulation` element's `modelIdentifier`, if there is one.
    pub cs_model_identifier: Option<String>,
    /// The variables by name.
    pub variables: HashMap<String, Variable>,
}

/// Parses `modelDescription.xml`.
pub fn parse_description(xml: &str) -> Result<Description, ImportError> {
    let mut reader = Reader::from_str(xml);
    let mut d = Description {
        fmi_version: String::new(),
        model_name: String::new(),
        token: String::new(),
        cs_model_identifier: None,
        variables: HashMap::new(),
    };
    let mut depth_path: Vec<Vec<u8>> = Vec::new();
    loop {
        let event = reader.read_event().map_err(|e| {
            ImportError(format!(
                "modelDescription.xml is not well-formed XML at byte {}: {e}",
                reader.buffer_position()
            ))
        })?;
        let (element, empty) = match &event {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(_) => {
                depth_path.pop();
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let tag = element.local_name().as_ref().to_vec();
        let mut attrs = HashMap::new();
        for attr in element.attributes() {
            let attr = attr.map_err(|e| {
                ImportError(format!("modelDescription.xml: a malformed attribute: {e}"))
            })?;
            let value = attr
                .decode_and_unescape_value(reader.decoder())
                .map_err(|e| {
                    ImportError(format!("modelDescription.xml: a malformed attribute: {e}"))
                })?;
            attrs.insert(
                String::from_utf8_lossy(attr.key.local_name().as_ref()).into_owned(),
                value.into_owned(),
            );
        }
        let get = |k: &str| attrs.get(k).cloned();
        match (depth_path.len(), tag.as_slice()) {
            (0, b"fmiModelDescription") => {
                d.fmi_version = get("fmiVersion").unwrap_or_default();
                d.model_name = get("modelName").unwrap_or_default();
                d.token = get("instantiationToken").unwrap_or_default();
            }
            (1, b"CoSimulation") => d.cs_model_identifier = get("modelIdentifier"),
            (2, _) if depth_path[1] == b"ModelVariables" => {
                let kind = String::from_utf8_lossy(&tag).into_owned();
                let name = get("name").ok_or_else(|| {
                    ImportError(format!(
                        "modelDescription.xml: a {kind} variable without a name"
                    ))
                })?;
                let vr = get("valueReference")
                    .and_then(|v| v.trim().parse::<u32>().ok())
                    .ok_or_else(|| {
                        ImportError(format!(
                            "modelDescription.xml: variable `{name}` has no valid valueReference"
                        ))
                    })?;
                let variability = get("variability").unwrap_or_else(|| {
                    if kind.starts_with("Float") {
                        "continuous".into()
                    } else {
                        "discrete".into()
                    }
                });
                let variable = Variable {
                    kind,
                    vr,
                    causality: get("causality").unwrap_or_else(|| "local".into()),
                    variability,
                };
                d.variables.insert(name, variable);
            }
            _ => {}
        }
        if !empty {
            depth_path.push(tag);
        }
    }
    if d.fmi_version.is_empty() {
        return fail("modelDescription.xml has no fmiModelDescription element with an fmiVersion: it is not an FMU's model description");
    }
    Ok(d)
}

/// The value references the plant uses, by joint.
#[derive(Clone, Debug, PartialEq)]
pub struct Mapping {
    /// `tau[i]`: inputs.
    pub tau: Vec<u32>,
    /// `q[i]`: outputs.
    pub q: Vec<u32>,
    /// `qd[i]`: outputs.
    pub qd: Vec<u32>,
    /// `q0[i]`: parameters.
    pub q0: Vec<u32>,
    /// `qd0[i]`: parameters.
    pub qd0: Vec<u32>,
    /// `gravity[1..3]`: tunable or fixed parameters, if the FMU has them.
    pub gravity: Option<[u32; 3]>,
}

/// Checks the description for a plant of `dof` joints by the default names, and maps them.
pub fn map_default(d: &Description, dof: usize) -> Result<Mapping, ImportError> {
    if d.fmi_version != "3.0" {
        return fail(format!(
            "the FMU `{}` is FMI {}: only FMI 3.0 co-simulation FMUs can be plants so far",
            d.model_name, d.fmi_version
        ));
    }
    if d.cs_model_identifier.is_none() {
        return fail(format!(
            "the FMU `{}` offers no co-simulation (no CoSimulation element): only co-simulation FMUs can be plants so far",
            d.model_name
        ));
    }
    let one = |name: String, causality: &[&str], what: &str| -> Result<u32, ImportError> {
        let v = d.variables.get(&name).ok_or_else(|| {
            ImportError(format!(
                "the FMU `{}` has no variable `{name}` ({what}); the arm has {dof} joints",
                d.model_name
            ))
        })?;
        if v.kind != "Float64" {
            return fail(format!(
                "`{name}` of the FMU `{}` is a {}: it must be a Float64 ({what})",
                d.model_name, v.kind
            ));
        }
        if !causality.contains(&v.causality.as_str()) {
            return fail(format!(
                "`{name}` of the FMU `{}` has causality `{}`: it must be {} ({what})",
                d.model_name,
                v.causality,
                causality.join(" or ")
            ));
        }
        if causality == ["input"] && v.variability != "continuous" {
            return fail(format!(
                "`{name}` of the FMU `{}` has variability `{}`: a torque input must be continuous",
                d.model_name, v.variability
            ));
        }
        Ok(v.vr)
    };
    let joints = |base: &str, causality: &[&str], what: &str| -> Result<Vec<u32>, ImportError> {
        (1..=dof)
            .map(|i| one(format!("{base}[{i}]"), causality, what))
            .collect()
    };
    let extra = format!("{}[{}]", "tau", dof + 1);
    if d.variables.contains_key(&extra) {
        return fail(format!(
            "the FMU `{}` has an input `{extra}`: it has more joints than the arm's {dof}",
            d.model_name
        ));
    }
    let gravity = if d.variables.contains_key("gravity[1]") {
        let g = |k: usize| one(format!("gravity[{k}]"), &["parameter"], "gravity");
        Some([g(1)?, g(2)?, g(3)?])
    } else {
        None
    };
    Ok(Mapping {
        tau: joints("tau", &["input"], "a joint torque")?,
        q: joints("q", &["output"], "a joint angle")?,
        qd: joints("qd", &["output"], "a joint rate")?,
        q0: joints("q0", &["parameter"], "an initial joint angle")?,
        qd0: joints("qd0", &["parameter"], "an initial joint rate")?,
        gravity,
    })
}

use crate::fmi3::fns::*;

/// The FMI 3.0 functions the plant calls.
struct Api {
    instantiate: Instantiate,
    free: Free,
    enter_init: EnterInit,
    exit_init: Plain,
    reset: Plain,
    do_step: DoStep,
    get_f64: GetF64,
    set_f64: SetF64,
    // Last: the functions above point into it.
    _lib: libloading::Library,
}

/// One lane: an instance and its time.
struct Lane {
    ptr: Fmi3Instance,
    time: f64,
    failed: bool,
}

/// An FMI 3.0 co-simulation FMU as a plant; see the module docs.
pub struct FmuPlant {
    name: String,
    dof: usize,
    description: Description,
    mapping: Mapping,
    resources: CString,
    api: Api,
    lanes: Vec<Lane>,
    gravity: [f64; 3],
    /// Joint angles and rates, lane-major (NaN for a failed lane).
    q: Vec<f64>,
    qd: Vec<f64>,
    /// The directory [`FmuPlant::open`] extracted the FMU into (last: removed after the
    /// instances are freed and the library unloaded).
    _extracted: Option<Extracted>,
}

impl std::fmt::Debug for FmuPlant {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FmuPlant")
            .field("name", &self.name)
            .field("lanes", &self.lanes.len())
            .finish()
    }
}

/// An FMU extracted into a directory of its own under the system's temporary directory,
/// removed on drop.
#[derive(Debug)]
struct Extracted(PathBuf);

impl Drop for Extracted {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.0);
    }
}

/// Extracts the FMU (a zip) at `fmu` into a new temporary directory (zip entries that
/// would leave it are refused by the zip crate).
fn extract(fmu: &Path) -> Result<Extracted, ImportError> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    let file = std::fs::File::open(fmu)
        .map_err(|e| ImportError(format!("cannot open the FMU {}: {e}", fmu.display())))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| {
        ImportError(format!(
            "{} is not an FMU: an FMU is a zip file ({e})",
            fmu.display()
        ))
    })?;
    let dir = std::env::temp_dir().join(format!(
        "cosim-fmu-{}-{}",
        std::process::id(),
        NEXT.fetch_add(1, Ordering::Relaxed)
    ));
    let extracted = Extracted(dir);
    zip.extract(&extracted.0).map_err(|e| {
        ImportError(format!(
            "cannot extract the FMU {} into {}: {e}",
            fmu.display(),
            extracted.0.display()
        ))
    })?;
    Ok(extracted)
}

impl FmuPlant {
    /// The FMU file `fmu` (a zip), extracted into a temporary directory that is removed
    /// when the plant is dropped, as a plant of `dof` joints (see [`FmuPlant::open_dir`]).
    pub fn open(fmu: &Path, dof: usize) -> Result<Self, ImportError> {
        let extracted = extract(fmu)?;
        let mut plant = Self::open_dir(&extracted.0, dof)?;
        plant._extracted = Some(extracted);
        Ok(plant)
    }

    /// The FMU extracted at `dir`, as a plant of `dof` joints.
    pub fn open_dir(dir: &Path, dof: usize) -> Result<Self, ImportError> {
        if dof == 0 || dof > cosim_model::MAX_JOINTS {
            return fail(format!(
                "a plant of {dof} joints: give 1 to {}",
                cosim_model::MAX_JOINTS
            ));
        }
        let md = dir.join("modelDescription.xml");
        let xml = std::fs::read_to_string(&md).map_err(|e| {
            ImportError(format!(
                "cannot read {}: {e}: an FMU holds its modelDescription.xml at the top",
                md.display()
            ))
        })?;
        let description = parse_description(&xml)?;
        let mapping = map_default(&description, dof)?;
        let id = description.cs_model_identifier.clone().unwrap_or_default();
        let binary: PathBuf = dir.join("binaries/x86_64-linux").join(format!("{id}.so"));
        if !binary.is_file() {
            return fail(format!(
                "the FMU `{}` has no binary for this platform: {} is missing (an FMU for x86_64 Linux is needed)",
                description.model_name,
                binary.display()
            ));
        }
        // SAFETY: loading runs the library's initialisers: the FMU's binary is trusted as
        // the plant it claims to be (as every FMI importer trusts it).
        let lib = unsafe { libloading::Library::new(&binary) }
            .map_err(|e| ImportError(format!("cannot load {}: {e}", binary.display())))?;
        macro_rules! f {
            ($name:literal) => {
                // SAFETY: the symbol is the FMI 3.0 function of that name and type.
                *unsafe { lib.get(concat!($name, "\0").as_bytes()) }.map_err(|e| {
                    ImportError(format!(
                        "{} does not export {}: {e}",
                        binary.display(),
                        $name
                    ))
                })?
            };
        }
        let api = Api {
            instantiate: f!("fmi3InstantiateCoSimulation"),
            free: f!("fmi3FreeInstance"),
            enter_init: f!("fmi3EnterInitializationMode"),
            exit_init: f!("fmi3ExitInitializationMode"),
            reset: f!("fmi3Reset"),
            do_step: f!("fmi3DoStep"),
            get_f64: f!("fmi3GetFloat64"),
            set_f64: f!("fmi3SetFloat64"),
            _lib: lib,
        };
        let mut resources = dir.join("resources").display().to_string();
        resources.push('/');
        let resources = CString::new(resources)
            .map_err(|_| ImportError(format!("{}: a path with a NUL byte", dir.display())))?;
        Ok(Self {
            name: format!("{} (FMU)", description.model_name),
            dof,
            description,
            mapping,
            resources,
            api,
            lanes: Vec::new(),
            gravity: [0.0; 3],
            q: Vec::new(),
            qd: Vec::new(),
            _extracted: None,
        })
    }

    /// A new instance, or why not.
    fn instantiate(&self, lane: usize) -> Result<Fmi3Instance, ImportError> {
        let name = CString::new(format!("lane{lane}")).unwrap_or_default();
        let token = CString::new(self.description.token.clone()).unwrap_or_default();
        // SAFETY: FMI 3.0 arguments: NUL-terminated strings that outlive the call, no
        // logger (errors are seen as statuses and NaN lanes).
        let ptr = unsafe {
            (self.api.instantiate)(
                name.as_ptr(),
                token.as_ptr(),
                self.resources.as_ptr(),
                false,
                false,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut::<c_void>(),
                None,
                None,
            )
        };
        if ptr.is_null() {
            return fail(format!(
                "the FMU `{}` refused to instantiate (fmi3InstantiateCoSimulation returned null)",
                self.description.model_name
            ));
        }
        Ok(ptr)
    }

    fn set(&self, ptr: Fmi3Instance, vrs: &[u32], values: &[f64]) -> bool {
        // SAFETY: a live instance; slices of their lengths.
        let s = unsafe {
            (self.api.set_f64)(ptr, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
        };
        s == Fmi3Status::Ok
    }

    fn get(&self, ptr: Fmi3Instance, vrs: &[u32], values: &mut [f64]) -> bool {
        // SAFETY: a live instance; slices of their lengths.
        let s = unsafe {
            (self.api.get_f64)(
                ptr,
                vrs.as_ptr(),
                vrs.len(),
                values.as_mut_ptr(),
                values.len(),
            )
        };
        s == Fmi3Status::Ok
    }

    /// Reads lane `l`'s state into `q`, `qd` (NaN if it failed or cannot be read).
    fn read_lane(&mut self, l: usize) {
        let r = l * self.dof..(l + 1) * self.dof;
        let ptr = self.lanes[l].ptr;
        let mut q = [0.0; cosim_model::MAX_JOINTS];
        let mut qd = [0.0; cosim_model::MAX_JOINTS];
        let (q, qd) = (&mut q[..self.dof], &mut qd[..self.dof]);
        let ok = !self.lanes[l].failed
            && self.get(ptr, &self.mapping.q, q)
            && self.get(ptr, &self.mapping.qd, qd);
        if ok {
            self.q[r.clone()].copy_from_slice(q);
            self.qd[r].copy_from_slice(qd);
        } else {
            self.lanes[l].failed = true;
            self.q[r.clone()].fill(f64::NAN);
            self.qd[r].fill(f64::NAN);
        }
    }

    fn free_lanes(&mut self) {
        for lane in self.lanes.drain(..) {
            // SAFETY: a live instance, freed once.
            unsafe { (self.api.free)(lane.ptr) };
        }
    }
}

impl Drop for FmuPlant {
    fn drop(&mut self) {
        self.free_lanes();
    }
}

impl Plant for FmuPlant {
    fn dof(&self) -> usize {
        self.dof
    }

    fn name(&self) -> String {
        self.name.clone()
    }

    fn set_lanes(&mut self, lanes: usize) -> Result<(), PlantStatus> {
        if cosim_bus::check_lane_count(lanes).is_err() {
            return Err(PlantStatus::BadLanes);
        }
        while self.lanes.len() > lanes {
            if let Some(lane) = self.lanes.pop() {
                // SAFETY: a live instance, freed once.
                unsafe { (self.api.free)(lane.ptr) };
            }
        }
        while self.lanes.len() < lanes {
            let ptr = self
                .instantiate(self.lanes.len())
                .map_err(|_| PlantStatus::Internal)?;
            self.lanes.push(Lane {
                ptr,
                time: 0.0,
                failed: true,
            });
        }
        self.q = vec![f64::NAN; lanes * self.dof];
        self.qd = vec![f64::NAN; lanes * self.dof];
        Ok(())
    }

    fn set_gravity(&mut self, gravity: [f64; 3]) -> Result<(), PlantStatus> {
        if !gravity.iter().all(|g| g.is_finite()) {
            return Err(PlantStatus::BadSpec);
        }
        if self.mapping.gravity.is_none() && gravity != [0.0; 3] {
            return Err(PlantStatus::GravityUnsupported);
        }
        self.gravity = gravity;
        Ok(())
    }

    /// Re-initialises lane `lane`'s instance at `q0`, `qd0` (and the episode's gravity).
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        if lane >= self.lanes.len() || q0.len() < self.dof || qd0.len() < self.dof {
            return;
        }
        let ptr = self.lanes[lane].ptr;
        let (api, m) = (&self.api, &self.mapping);
        // SAFETY: a live instance.
        let mut ok = unsafe { (api.reset)(ptr) } == Fmi3Status::Ok;
        ok = ok && self.set(ptr, &m.q0, &q0[..self.dof]) && self.set(ptr, &m.qd0, &qd0[..self.dof]);
        if let Some(g) = m.gravity {
            ok = ok && self.set(ptr, &g, &self.gravity);
        }
        // SAFETY: a live instance.
        ok = ok
            && unsafe { (api.enter_init)(ptr, false, 0.0, 0.0, false, 0.0) } == Fmi3Status::Ok
            && unsafe { (api.exit_init)(ptr) } == Fmi3Status::Ok;
        self.lanes[lane].failed = !ok;
        self.lanes[lane].time = 0.0;
        self.read_lane(lane);
    }

    fn step(&mut self, tau: &[f64], dt: f64) {
        let dof = self.dof;
        for l in 0..self.lanes.len() {
            if self.lanes[l].failed {
                continue;
            }
            let ptr = self.lanes[l].ptr;
            let t = self.lanes[l].time;
            let ok = match tau.get(l * dof..(l + 1) * dof) {
                Some(torques) if torques.iter().all(|v| v.is_finite()) => {
                    let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
                    self.set(ptr, &self.mapping.tau, torques)
                        // SAFETY: a live instance and four writable out-values.
                        && unsafe {
                            (self.api.do_step)(
                                ptr, t, dt, true, &mut event, &mut terminate, &mut early, &mut last,
                            )
                        } == Fmi3Status::Ok
                        && !terminate
                        && !early
                }
                _ => false,
            };
            self.lanes[l].failed = !ok;
            self.lanes[l].time = t + dt;
            self.read_lane(l);
        }
    }

    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let n = self.lanes.len() * self.dof;
        q[..n].copy_from_slice(&self.q[..n]);
        qd[..n].copy_from_slice(&self.qd[..n]);
    }
}
