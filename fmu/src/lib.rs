//! cosim-fmu: cosim's reduced-coordinate rigid-body arm ([`cosim_plant::RigidArm`], one
//! lane) as an FMI 3.0 co-simulation FMU.
//!
//! The crate is two things:
//! - the FMU's binary (the `cdylib`, `libcosim_fmu.so`, which `cosim export fmu` copies to
//!   `binaries/x86_64-linux/cosim_arm.so`): the FMI 3.0 C API in [`api`]. One binary serves
//!   every arm: it reads the arm from the FMU's `resources/arm.json` at instantiation and
//!   checks the instantiation token against it;
//! - what an FMU of an arm declares ([`layout`]): its variables and value references and
//!   the `modelDescription.xml` text, which `cosim export fmu` writes.
//!
//! The same binary is a tuned controller's FMU ([`controller`]) when its resources hold
//! `controller.json` instead of `arm.json` ([`model::Model`]), and an FMI 2.0 FMU through
//! its FMI 2.0 functions ([`api2`], [`fmi2`]; `layout::model_description_2`).
//!
//! [`instance`] is one arm instance's state machine in safe Rust; [`fmi3`] the C types. With
//! the feature `import`, `import::FmuPlant` runs an FMI 3.0 co-simulation FMU as a
//! [`cosim_plant::Plant`], and `plant::PlantSource` is a study's plant, a built-in engine or
//! an FMU (`--plant-fmu`, `[study.fmu]`). See `docs/fmi.md` for what is supported.
pub mod api;
pub mod api2;
pub mod controller;
mod ffi;
pub mod fmi2;
pub mod fmi3;
#[cfg(feature = "import")]
pub mod import;
pub mod instance;
pub mod layout;
pub mod model;
#[cfg(feature = "import")]
pub mod plant;
