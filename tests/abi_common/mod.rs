//! Shared by the ABI tests: where cargo put the FMU's cdylib, and loading it with the standard's
//! bindings (`fmi-sys`, libloading underneath).

use fmi_sys::fmi2::Fmi2Binding;
use std::path::PathBuf;

/// The cdylib cargo built for this test run. Building the tests builds the library's cdylib too,
/// into the deps/ folder that holds the test executable (it is copied up to target/<profile>/ only
/// by `cargo build`, so a copy there may be stale).
pub fn library_path() -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    exe.parent()
        .expect("target/<profile>/deps")
        .join("libfouling_heat_exchanger.so")
}

/// The FMU library with every function of fmi2Functions.h looked up by its C name.
pub fn load_library() -> Fmi2Binding {
    // SAFETY: loading the FMU library runs no initialization code of its own.
    unsafe { Fmi2Binding::new(library_path()) }
        .unwrap_or_else(|e| panic!("{}: {e}", library_path().display()))
}

pub mod host;
