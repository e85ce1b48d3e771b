//! With the feature `import`: FMI 2.0's printf-like logger, which an FMI 2.0 FMU calls and
//! stable Rust cannot define, compiled from C (`src/import/logger2.c`).
fn main() {
    println!("cargo:rerun-if-changed=src/import/logger2.c");
    if std::env::var_os("CARGO_FEATURE_IMPORT").is_some() {
        cc::Build::new()
            .file("src/import/logger2.c")
            .warnings(true)
            .compile("cosim_fmi2_logger");
    }
}
