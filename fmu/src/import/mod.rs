//! An FMI 3.0 co-simulation FMU as a [`Plant`] (the cargo feature `import`): one instance
//! per lane, torques in, joint angles and rates out, by the study's mapping table
//! ([`FmuMap`]; by default the names of cosim's own FMU: `tau[i]`, `q[i]`, `qd[i]`, and
//! `q0[i]`, `qd0[i]` for the initial state; `gravity[1..3]` if present). What
//! `--plant-fmu` and `[study.fmu]` run in every worker's plant.
//!
//! [`FmuPlant::open`] extracts the FMU and [`FmuPlant::open_dir`] reads it: its
//! `modelDescription.xml` is checked before anything is loaded (FMI 3.0, co-simulation,
//! every mapped variable present with the right type, causality and variability, as many
//! joints as the arm: [`map`]), then the binary `binaries/x86_64-linux/<modelIdentifier>.so`
//! is loaded. [`inspect`] does the checks alone, so that a run refuses a wrong FMU before
//! it starts a process.
//!
//! A lane's first episode initialises its instance (`fmi3Reset`, the initial state as
//! parameters, initialisation mode). Where the FMU can get and set its state
//! (`canGetAndSetFMUState`), the state right after initialisation is saved, and a later
//! episode from the same initial state and gravity restores it (`fmi3SetFMUState`)
//! instead: exact, and cheaper than initialising. [`FmuPlant::reset_method`] says which is
//! used. A control period is `substeps` calls of `fmi3DoStep`. A lane whose FMU refuses a
//! call reads NaN until it is reset, as a bad lane of the built-in plants does (the
//! episode counts it as diverged), and the plant logs why (the call, the lane, the time
//! and what the FMU's logger said).

mod calls;
mod description;
mod map;

pub use description::{parse_description, Description, Variable};
pub use map::{map, FmuMap, Mapping, Names};

use crate::fmi3::*;
use cosim_bus::PlantStatus;
use cosim_plant::Plant;
use std::ffi::c_char;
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

/// The FMU's functions, and the library they point into.
struct Api {
    calls: calls::Calls,
    // Last: the functions above point into it.
    _lib: libloading::Library,
}

/// A lane's state right after initialisation, and what it was initialised from (the bits
/// of `q0`, `qd0` and gravity).
struct Saved {
    key: Vec<u64>,
    state: calls::State,
}

/// One lane: an instance, its time, its saved initial state, and what its instance's
/// callbacks point to.
struct Lane {
    ptr: calls::Ptr,
    time: f64,
    failed: bool,
    saved: Option<Saved>,
    _env: calls::LaneEnv,
}

/// How a lane is put back at its initial state between episodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ResetMethod {
    /// `fmi3SetFMUState` to the state saved after the lane's first initialisation from
    /// the same initial state (`canGetAndSetFMUState="true"`).
    RestoreState,
    /// `fmi3Reset`, the initial state as parameters, initialisation mode, every episode.
    Reinitialise,
}

impl ResetMethod {
    /// In words, for logs.
    pub fn describe(self) -> &'static str {
        match self {
            ResetMethod::RestoreState => "reset by restoring its saved state (fmi3SetFMUState)",
            ResetMethod::Reinitialise => "reset by re-initialisation (fmi3Reset)",
        }
    }
}

/// At most this many lane failures are logged by one plant (the rest are counted).
const LOGGED_FAILURES: u32 = 20;

/// An FMI 3.0 co-simulation FMU as a plant; see the module docs.
pub struct FmuPlant {
    name: String,
    dof: usize,
    substeps: u32,
    description: Description,
    mapping: Mapping,
    resources: PathBuf,
    api: Api,
    lanes: Vec<Lane>,
    gravity: [f64; 3],
    /// Joint angles and rates, lane-major (NaN for a failed lane).
    q: Vec<f64>,
    qd: Vec<f64>,
    /// Lane failures seen (the first [`LOGGED_FAILURES`] are logged).
    failures: u32,
    /// Why the last lane failed, in words.
    last_failure: Option<String>,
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

/// Most files an FMU's zip may hold.
pub const MAX_FMU_ENTRIES: usize = 100_000;
/// Most bytes an FMU may extract to (4 GiB): checked against the zip's directory before
/// anything is written, so that a zip bomb is refused instead of filling the disk.
pub const MAX_FMU_BYTES: u64 = 4 << 30;
/// Most bytes of a `modelDescription.xml` (64 MiB), checked before it is read.
pub const MAX_DESCRIPTION_BYTES: u64 = 64 << 20;

/// The prefix of an extracted FMU's directory: `cosim-fmu-<pid>-<n>`.
const EXTRACTED_PREFIX: &str = "cosim-fmu-";

/// Removes the extracted FMUs under `tmp` of processes that no longer run: a plant process
/// killed (SIGKILL, a crash) cannot remove its own, and its replacement, extracting again,
/// removes it. A directory whose process id is alive (or reused) is left alone.
fn remove_orphans(tmp: &Path) {
    let Ok(entries) = std::fs::read_dir(tmp) else {
        return;
    };
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(rest) = name.to_str().and_then(|n| n.strip_prefix(EXTRACTED_PREFIX)) else {
            continue;
        };
        let Some(pid) = rest.split('-').next().and_then(|p| p.parse::<u32>().ok()) else {
            continue;
        };
        if pid != std::process::id() && !Path::new("/proc").join(pid.to_string()).exists() {
            let _ = std::fs::remove_dir_all(entry.path());
        }
    }
}

/// Removes the extracted FMUs of processes that no longer run, under the system's
/// temporary directory, as every extraction first does: what a coordinator does once its
/// workers have stopped, so that a plant killed last, with no replacement to remove its
/// extraction, leaves none behind.
pub fn remove_dead_extractions() {
    remove_orphans(&std::env::temp_dir());
}

/// Extracts the FMU (a zip) at `fmu` into a new temporary directory (zip entries that
/// would leave it are refused by the zip crate), first removing the extractions of dead
/// processes ([`remove_orphans`]).
fn extract(fmu: &Path) -> Result<Extracted, ImportError> {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    remove_orphans(&std::env::temp_dir());
    let file = std::fs::File::open(fmu)
        .map_err(|e| ImportError(format!("cannot open the FMU {}: {e}", fmu.display())))?;
    let mut zip = zip::ZipArchive::new(file).map_err(|e| {
        ImportError(format!(
            "{} is not an FMU: an FMU is a zip file ({e})",
            fmu.display()
        ))
    })?;
    if zip.len() > MAX_FMU_ENTRIES {
        return fail(format!(
            "{} holds {} files: more than an FMU needs (at most {MAX_FMU_ENTRIES}); it is refused",
            fmu.display(),
            zip.len()
        ));
    }
    let mut total: u64 = 0;
    for i in 0..zip.len() {
        let size = zip
            .by_index_raw(i)
            .map(|f| f.size())
            .map_err(|e| ImportError(format!("{} is not a readable zip: {e}", fmu.display())))?;
        total = total.saturating_add(size);
    }
    if total > MAX_FMU_BYTES {
        return fail(format!(
            "{} would extract to {total} bytes, more than an FMU may (at most {MAX_FMU_BYTES}); it is refused before anything is written",
            fmu.display()
        ));
    }
    let dir = std::env::temp_dir().join(format!(
        "{EXTRACTED_PREFIX}{}-{}",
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

/// What [`inspect`] found: the FMU's model name and how its lanes will be reset.
#[derive(Clone, Debug, PartialEq)]
pub struct Inspection {
    /// `modelName`.
    pub model_name: String,
    /// How lanes are reset between episodes.
    pub reset: ResetMethod,
    /// Whether the FMU takes gravity (mapped gravity parameters).
    pub gravity: bool,
}

/// Checks the FMU file `fmu` as a plant of `dof` joints mapped by `table`, without loading
/// its binary: a zip with a model description that [`map`] accepts and a binary for this
/// platform. What a run does before it starts any process.
pub fn inspect(fmu: &Path, dof: usize, table: &FmuMap) -> Result<Inspection, ImportError> {
    let extracted = extract(fmu)?;
    let (description, mapping, _) = read_dir(&extracted.0, dof, table)?;
    Ok(Inspection {
        model_name: description.model_name.clone(),
        reset: reset_method(&description),
        gravity: mapping.gravity.is_some(),
    })
}

fn reset_method(d: &Description) -> ResetMethod {
    if d.can_get_and_set_state {
        ResetMethod::RestoreState
    } else {
        ResetMethod::Reinitialise
    }
}

/// The description, mapping and binary path of the FMU extracted at `dir`, checked.
fn read_dir(
    dir: &Path,
    dof: usize,
    table: &FmuMap,
) -> Result<(Description, Mapping, PathBuf), ImportError> {
    if dof == 0 || dof > cosim_model::MAX_JOINTS {
        return fail(format!(
            "a plant of {dof} joints: give 1 to {}",
            cosim_model::MAX_JOINTS
        ));
    }
    let md = dir.join("modelDescription.xml");
    if let Ok(meta) = std::fs::metadata(&md) {
        if meta.len() > MAX_DESCRIPTION_BYTES {
            return fail(format!(
                "{} is {} bytes: more than a model description may be (at most {MAX_DESCRIPTION_BYTES}); it is not read",
                md.display(),
                meta.len()
            ));
        }
    }
    let xml = std::fs::read_to_string(&md).map_err(|e| {
        ImportError(format!(
            "cannot read {}: {e}: an FMU holds its modelDescription.xml at the top",
            md.display()
        ))
    })?;
    let description = parse_description(&xml)?;
    let mapping = map(&description, dof, table)?;
    let id = description.cs_model_identifier.clone().unwrap_or_default();
    if id.is_empty() || id.contains(['/', '\\']) || id.starts_with('.') {
        return fail(format!(
            "the FMU `{}` has modelIdentifier {id:?}: it must name its binary (a file name, no path)",
            description.model_name
        ));
    }
    // FMI 2.0 names the platform `linux64`, FMI 3.0 `x86_64-linux`.
    let platform = if description.fmi_version == "2.0" {
        "linux64"
    } else {
        "x86_64-linux"
    };
    let binary: PathBuf = dir.join("binaries").join(platform).join(format!("{id}.so"));
    if !binary.is_file() {
        return fail(format!(
            "the FMU `{}` has no binary for this platform: {} is missing (an FMU for x86_64 Linux is needed)",
            description.model_name,
            binary.display()
        ));
    }
    Ok((description, mapping, binary))
}

thread_local! {
    /// The last message the FMU's logger gave on this thread, with its instance's lane.
    static LAST_MESSAGE: std::cell::RefCell<Option<(usize, String)>> =
        const { std::cell::RefCell::new(None) };
}

/// The FMU's logger (`fmi3LogMessageCallback`): keeps the last message, with the lane its
/// instance serves (the instance environment is the lane's number).
unsafe extern "C" fn log_message(
    environment: Fmi3InstanceEnvironment,
    status: Fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    // SAFETY: FMI strings are NUL-terminated and live for the call.
    let text = |p: *const c_char| unsafe { crate::ffi::text_lossy(p) };
    let line = format!("{status:?} [{}] {}", text(category), text(message));
    last_message_store(environment as usize, line);
}

impl FmuPlant {
    /// The FMU file `fmu` (a zip), extracted into a temporary directory that is removed
    /// when the plant is dropped, as a plant of `dof` joints mapped by `table`, stepping
    /// `substeps` times per control period (see [`FmuPlant::open_dir`]).
    pub fn open(
        fmu: &Path,
        dof: usize,
        table: &FmuMap,
        substeps: u32,
    ) -> Result<Self, ImportError> {
        let extracted = extract(fmu)?;
        let mut plant = Self::open_dir(&extracted.0, dof, table, substeps)?;
        plant._extracted = Some(extracted);
        Ok(plant)
    }

    /// The FMU extracted at `dir`, as a plant of `dof` joints mapped by `table`, stepping
    /// `substeps` (at least 1) times per control period.
    pub fn open_dir(
        dir: &Path,
        dof: usize,
        table: &FmuMap,
        substeps: u32,
    ) -> Result<Self, ImportError> {
        if substeps == 0 || substeps > cosim_bus::MAX_SUBSTEPS {
            return fail(format!(
                "{substeps} FMU steps per control period: give 1 to {}",
                cosim_bus::MAX_SUBSTEPS
            ));
        }
        let (description, mapping, binary) = read_dir(dir, dof, table)?;
        // SAFETY: loading runs the library's initialisers: the FMU's binary is trusted as
        // the plant it claims to be (as every FMI importer trusts it).
        let lib = unsafe { libloading::Library::new(&binary) }
            .map_err(|e| ImportError(format!("cannot load {}: {e}", binary.display())))?;
        let calls = calls::Calls::load(
            &lib,
            &binary,
            &description.fmi_version,
            description.can_get_and_set_state,
        )?;
        let api = Api { calls, _lib: lib };
        let resources = dir.join("resources");
        Ok(Self {
            name: format!(
                "{} (FMU, {})",
                description.model_name,
                reset_method(&description).describe()
            ),
            dof,
            substeps,
            description,
            mapping,
            resources,
            api,
            lanes: Vec::new(),
            gravity: [0.0; 3],
            q: Vec::new(),
            qd: Vec::new(),
            failures: 0,
            last_failure: None,
            _extracted: None,
        })
    }

    /// How this plant's lanes are reset between episodes.
    pub fn reset_method(&self) -> ResetMethod {
        if self.api.calls.has_state() {
            ResetMethod::RestoreState
        } else {
            ResetMethod::Reinitialise
        }
    }

    /// A new instance for lane `lane` and what its callbacks point to, or why not.
    fn instantiate(&self, lane: usize) -> Result<(calls::Ptr, calls::LaneEnv), ImportError> {
        let (ptr, env) = self
            .api
            .calls
            .instantiate(lane, &self.description.token, &self.resources);
        if ptr.is_null() {
            return fail(format!(
                "the FMU `{}` refused to instantiate (FMI {}'s instantiate returned null){}",
                self.description.model_name,
                self.description.fmi_version,
                last_message(lane)
            ));
        }
        Ok((ptr, env))
    }

    fn set(&self, ptr: calls::Ptr, vrs: &[u32], values: &[f64]) -> calls::Call {
        self.api.calls.set(ptr, vrs, values)
    }

    fn get(&self, ptr: calls::Ptr, vrs: &[u32], values: &mut [f64]) -> calls::Call {
        self.api.calls.get(ptr, vrs, values)
    }

    /// Marks lane `l` failed at `call` and logs why (the first [`LOGGED_FAILURES`]).
    fn lane_failed(&mut self, l: usize, call: &str) {
        self.lanes[l].failed = true;
        self.failures += 1;
        let why = format!(
            "FMU `{}`, lane {l}: {call} failed at t = {} s; the lane counts as diverged until its next episode{}",
            self.description.model_name,
            self.lanes[l].time,
            last_message(l),
        );
        if self.failures <= LOGGED_FAILURES {
            let more = if self.failures == LOGGED_FAILURES {
                " (further lane failures of this plant are not logged)"
            } else {
                ""
            };
            tracing::warn!("{why}{more}");
        }
        self.last_failure = Some(why);
    }

    /// Why the last lane that failed did, in words (the call, the lane, the time and
    /// what the FMU's logger said), and how many lanes failed so far.
    pub fn last_failure(&self) -> Option<(&str, u32)> {
        self.last_failure.as_deref().map(|w| (w, self.failures))
    }

    /// Reads lane `l`'s state into `q`, `qd` (NaN if it failed or cannot be read).
    fn read_lane(&mut self, l: usize) {
        let r = l * self.dof..(l + 1) * self.dof;
        let ptr = self.lanes[l].ptr;
        let mut q = [0.0; cosim_model::MAX_JOINTS];
        let mut qd = [0.0; cosim_model::MAX_JOINTS];
        let (q, qd) = (&mut q[..self.dof], &mut qd[..self.dof]);
        let read = if self.lanes[l].failed {
            Ok(())
        } else {
            self.get(ptr, &self.mapping.q, q)
                .and_then(|()| self.get(ptr, &self.mapping.qd, qd))
        };
        if let Err(call) = read {
            self.lane_failed(l, call);
        }
        if self.lanes[l].failed {
            self.q[r.clone()].fill(f64::NAN);
            self.qd[r].fill(f64::NAN);
        } else {
            self.q[r.clone()].copy_from_slice(q);
            self.qd[r].copy_from_slice(qd);
        }
    }

    /// Frees lane `lane`'s saved state and instance.
    fn free_lane(&self, lane: Lane) {
        if let Some(saved) = lane.saved {
            // SAFETY: a state the lane's live instance made, freed once.
            unsafe { self.api.calls.free_state(lane.ptr, saved.state) };
        }
        // SAFETY: a live instance, freed once.
        unsafe { self.api.calls.free(lane.ptr) };
    }

    fn free_lanes(&mut self) {
        let lanes = std::mem::take(&mut self.lanes);
        for lane in lanes {
            self.free_lane(lane);
        }
    }

    /// Initialises lane `lane`'s instance at `q0`, `qd0` and the episode's gravity, and
    /// saves the state if the FMU can: the call that failed, if one did.
    fn initialise(
        &mut self,
        lane: usize,
        q0: &[f64],
        qd0: &[f64],
        key: Vec<u64>,
    ) -> Result<(), &'static str> {
        let ptr = self.lanes[lane].ptr;
        let m = &self.mapping;
        self.api.calls.reset(ptr)?;
        self.set(ptr, &m.q0, q0)?;
        self.set(ptr, &m.qd0, qd0)?;
        if let Some(g) = m.gravity {
            self.set(ptr, &g, &self.gravity)?;
        }
        self.api.calls.initialise(ptr)?;
        if self.api.calls.has_state() {
            if let Some(old) = self.lanes[lane].saved.take() {
                // SAFETY: a state this live instance made, freed once.
                unsafe { self.api.calls.free_state(ptr, old.state) };
            }
            let state = self.api.calls.get_state(ptr)?;
            if !state.is_null() {
                self.lanes[lane].saved = Some(Saved { key, state });
            }
        }
        Ok(())
    }
}

/// Keeps `text` as the last message of the FMU's logger, for `lane`.
fn last_message_store(lane: usize, text: String) {
    LAST_MESSAGE.with(|m| *m.borrow_mut() = Some((lane, text)));
}

/// `; the FMU said: ...` with the last message its logger gave for `lane`, if any.
fn last_message(lane: usize) -> String {
    LAST_MESSAGE.with(|m| match m.borrow_mut().take() {
        Some((l, text)) if l == lane => format!("; the FMU said: {text}"),
        _ => String::new(),
    })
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
                self.free_lane(lane);
            }
        }
        while self.lanes.len() < lanes {
            let (ptr, env) = self.instantiate(self.lanes.len()).map_err(|e| {
                tracing::error!("{e}");
                PlantStatus::Internal
            })?;
            self.lanes.push(Lane {
                ptr,
                time: 0.0,
                failed: true,
                saved: None,
                _env: env,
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

    /// Puts lane `lane` at `q0`, `qd0` under the episode's gravity: its saved state if it
    /// was initialised from the same, else a new initialisation.
    fn reset_lane(&mut self, lane: usize, q0: &[f64], qd0: &[f64]) {
        if lane >= self.lanes.len() || q0.len() < self.dof || qd0.len() < self.dof {
            return;
        }
        let (q0, qd0) = (&q0[..self.dof], &qd0[..self.dof]);
        let key: Vec<u64> = q0
            .iter()
            .chain(qd0)
            .chain(&self.gravity)
            .map(|v| v.to_bits())
            .collect();
        self.lanes[lane].time = 0.0;
        let ptr = self.lanes[lane].ptr;
        let restored = match &self.lanes[lane].saved {
            Some(saved) if saved.key == key => self.api.calls.set_state(ptr, saved.state).is_ok(),
            _ => false,
        };
        let result = if restored {
            Ok(())
        } else {
            self.initialise(lane, q0, qd0, key)
        };
        self.lanes[lane].failed = false;
        if let Err(call) = result {
            self.lane_failed(lane, call);
        }
        self.read_lane(lane);
    }

    /// Holds each lane's torques over `dt`: `substeps` calls of `fmi3DoStep`.
    fn step(&mut self, tau: &[f64], dt: f64) {
        let dof = self.dof;
        let h = dt / f64::from(self.substeps);
        // Restoring a saved state goes back in time: promise it only when none is used.
        let no_set_prior = !self.api.calls.has_state();
        for l in 0..self.lanes.len() {
            if self.lanes[l].failed {
                continue;
            }
            let ptr = self.lanes[l].ptr;
            let result = match tau.get(l * dof..(l + 1) * dof) {
                Some(torques) if torques.iter().all(|v| v.is_finite()) => {
                    let mut result = self.set(ptr, &self.mapping.tau, torques);
                    for _ in 0..self.substeps {
                        if result.is_err() {
                            break;
                        }
                        let t = self.lanes[l].time;
                        result = self.api.calls.do_step(ptr, t, h, no_set_prior);
                        if result.is_ok() {
                            self.lanes[l].time = t + h;
                        }
                    }
                    result
                }
                _ => Err("the torques (non-finite, never sent to the FMU)"),
            };
            if let Err(call) = result {
                self.lane_failed(l, call);
            }
            self.read_lane(l);
        }
    }

    fn read_state(&self, q: &mut [f64], qd: &mut [f64]) {
        let n = self.lanes.len() * self.dof;
        q[..n].copy_from_slice(&self.q[..n]);
        qd[..n].copy_from_slice(&self.qd[..n]);
    }
}
