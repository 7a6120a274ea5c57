//! Nothing reaches stdout or stderr: file descriptors 1 and 2 are redirected (dup2) to files
//! around a run of calls that log (events on, errors, refused instantiations, instances without a
//! logger, bad state bytes, unsupported calls), and both files must stay empty. This binary has
//! one test, so the test harness prints nothing while the descriptors are redirected. Also: every
//! message of that run reached the host's callback with a declared category, the instance name
//! and the environment pointer.

mod abi_common;

use abi_common::host::*;
use fouling_heat_exchanger::fmi2::LOG_CATEGORIES;
use fouling_heat_exchanger::variables;
use std::ffi::{c_int, CString};
use std::fs::File;
use std::io::{Read, Seek};
use std::os::fd::AsRawFd;

extern "C" {
    fn dup(fd: c_int) -> c_int;
    fn dup2(old: c_int, new: c_int) -> c_int;
    fn close(fd: c_int) -> c_int;
}

/// Runs `f` with fds 1 and 2 sent to temporary files; returns what was written to each.
fn captured(f: impl FnOnce()) -> (String, String) {
    let mut files = [tempfile(), tempfile()];
    // SAFETY: plain descriptor calls on descriptors this process owns; the originals are saved
    // and restored.
    let saved = unsafe {
        let saved = [dup(1), dup(2)];
        assert!(saved.iter().all(|&fd| fd >= 0));
        assert_eq!(dup2(files[0].as_raw_fd(), 1), 1);
        assert_eq!(dup2(files[1].as_raw_fd(), 2), 2);
        saved
    };
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(f));
    // SAFETY: as above.
    unsafe {
        assert_eq!(dup2(saved[0], 1), 1);
        assert_eq!(dup2(saved[1], 2), 2);
        close(saved[0]);
        close(saved[1]);
    }
    if let Err(panic) = result {
        std::panic::resume_unwind(panic);
    }
    let read = |file: &mut File| {
        let mut text = String::new();
        file.rewind().unwrap();
        file.read_to_string(&mut text).unwrap();
        text
    };
    (read(&mut files[0]), read(&mut files[1]))
}

fn tempfile() -> File {
    let path = std::env::temp_dir().join(format!(
        "abi_stdio_{}_{}",
        std::process::id(),
        rand_suffix()
    ));
    let file = File::options()
        .read(true)
        .write(true)
        .create_new(true)
        .open(&path)
        .unwrap();
    std::fs::remove_file(&path).unwrap();
    file
}

fn rand_suffix() -> u64 {
    use std::sync::atomic::{AtomicU64, Ordering};
    static NEXT: AtomicU64 = AtomicU64::new(0);
    NEXT.fetch_add(1, Ordering::Relaxed)
}

/// Calls that log a lot, of every kind.
fn noisy_run() -> Vec<Fmu> {
    let guid = variables::guid();
    let verbose = instantiate_logging("verbose%s", CO_SIMULATION, &guid, true).unwrap();
    verbose.initialize(0.0);
    verbose.trajectory(0.0, 60.0, 5);
    assert_eq!(verbose.do_step(0.0, -1.0), ERROR);
    assert_eq!(verbose.set_real(&[vr("gas_velocity")], &[f64::NAN]), ERROR);
    assert_eq!(verbose.set_real(&[4242], &[1.0]), ERROR);
    let (status, state) = verbose.deserialize(b"not a state at all, 100% garbage");
    assert_eq!((status, state.is_null()), (ERROR, true));
    let bogus = CString::new("logBogus%n").unwrap();
    // SAFETY: live instance; arrays as long as said.
    unsafe {
        assert_eq!(
            lib().fmi2SetDebugLogging(verbose.c, 1, 1, &bogus.as_ptr()),
            ERROR
        );
        assert_eq!(lib().fmi2CancelStep(verbose.c), ERROR);
        assert_eq!(lib().fmi2SetTime(verbose.c, 0.0), ERROR);
        assert_eq!(lib().fmi2Terminate(verbose.c), OK);
        assert_eq!(lib().fmi2Reset(verbose.c), OK);
    }
    assert!(instantiate("x", CO_SIMULATION, "{wrong}").is_err());
    assert!(instantiate("", CO_SIMULATION, &guid).is_err());
    let no_logger = no_logger();
    let guid_c = CString::new(guid).unwrap();
    // SAFETY: valid strings and callbacks; the instance (if any) would be freed at once.
    unsafe {
        let c = lib().fmi2Instantiate(
            c"silent".as_ptr(),
            CO_SIMULATION,
            guid_c.as_ptr(),
            std::ptr::null(),
            &no_logger,
            0,
            1,
        );
        assert!(c.is_null(), "no logger, no instance");
        assert_eq!(lib().fmi2DoStep(std::ptr::null_mut(), 0.0, 1.0, 0), ERROR);
    }
    let quiet = Fmu::initialized("quiet", 0.0);
    quiet.trajectory(0.0, 60.0, 3);
    vec![verbose, quiet]
}

#[test]
fn nothing_is_printed_and_every_message_reaches_the_callback() {
    let mut instances = Vec::new();
    let (stdout, stderr) = captured(|| {
        instances = noisy_run();
        drop(Fmu::initialized("dropped", 0.0));
    });
    assert_eq!(stdout, "", "the FMU wrote to stdout");
    assert_eq!(stderr, "", "the FMU wrote to stderr");

    let [verbose, quiet] = <[Fmu; 2]>::try_from(instances).ok().unwrap();
    let declared: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
    let messages = verbose.messages();
    assert!(messages.len() >= 12, "{messages:?}");
    for m in &messages {
        assert!(declared.contains(&m.category.as_str()), "{m:?}");
        assert_eq!(m.environment, &*verbose.log as *const Log as usize);
        assert_eq!(m.instance, "verbose%s");
    }
    let categories: Vec<&str> = messages.iter().map(|m| m.category.as_str()).collect();
    assert!(categories.contains(&"logEvents") && categories.contains(&"logStatusError"));
    assert!(messages
        .iter()
        .any(|m| m.printed.contains("\"logBogus%n\"")));
    assert!(quiet.messages().is_empty(), "no events without loggingOn");
}
