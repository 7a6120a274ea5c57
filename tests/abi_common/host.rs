//! The raw host of the ABI tests: an [`Fmu`] instance over the cdylib (`fmi-sys`'s libloading
//! bindings), with a recording logger that formats every message with `snprintf` (as C hosts run
//! `vsnprintf`) and keeps the environment pointer it was called with. Shared by tests/abi_host.rs,
//! tests/abi_fuzz.rs, tests/abi_states.rs and the other raw-host tests; each uses a part of it.
#![allow(dead_code)]

use fmi_sys::fmi2::{self as f, Fmi2Binding};
use fouling_heat_exchanger::variables::{self, Causality, VARIABLES};
use std::ffi::{c_char, c_int, c_void, CStr, CString};
use std::sync::{Mutex, OnceLock};

extern "C" {
    pub fn snprintf(buffer: *mut c_char, size: usize, format: *const c_char, ...) -> c_int;
}

pub const OK: f::fmi2Status = f::fmi2Status_fmi2OK;
pub const WARNING: f::fmi2Status = f::fmi2Status_fmi2Warning;
pub const DISCARD: f::fmi2Status = f::fmi2Status_fmi2Discard;
pub const ERROR: f::fmi2Status = f::fmi2Status_fmi2Error;
pub const CO_SIMULATION: f::fmi2Type = f::fmi2Type_fmi2CoSimulation;

pub fn lib() -> &'static Fmi2Binding {
    static LIB: OnceLock<Fmi2Binding> = OnceLock::new();
    LIB.get_or_init(super::load_library)
}

/// One message as the host received it.
#[derive(Clone, Debug)]
pub struct Entry {
    pub environment: usize,
    pub instance: String,
    pub status: f::fmi2Status,
    pub category: String,
    /// The format string as passed.
    pub message: String,
    /// What printf makes of it.
    pub printed: String,
}

#[derive(Default)]
pub struct Log(pub Mutex<Vec<Entry>>);

pub fn text(ptr: *const c_char) -> String {
    // SAFETY: the FMU passes NUL-terminated strings alive during the callback.
    unsafe { CStr::from_ptr(ptr) }
        .to_string_lossy()
        .into_owned()
}

unsafe extern "C" fn record(
    environment: *mut c_void,
    instance: f::fmi2String,
    status: f::fmi2Status,
    category: f::fmi2String,
    message: f::fmi2String,
) {
    let mut buffer = vec![0 as c_char; 16 * 1024];
    // SAFETY: the message is the format; the FMU promises it needs no arguments.
    unsafe { snprintf(buffer.as_mut_ptr(), buffer.len(), message) };
    let entry = Entry {
        environment: environment as usize,
        instance: text(instance),
        status,
        category: text(category),
        message: text(message),
        printed: text(buffer.as_ptr()),
    };
    // SAFETY: the environment is the `Log` of the `Fmu` that owns the instance.
    let log = unsafe { &*environment.cast::<Log>() };
    log.0.lock().unwrap().push(entry);
}

/// `record` as the variadic logger type. Stable Rust cannot define a variadic function; on the C
/// ABIs of Linux a call through the variadic type with only the fixed arguments reaches a
/// non-variadic function with the same fixed arguments unchanged.
pub fn recording_logger() -> f::fmi2CallbackLogger {
    type Fixed = unsafe extern "C" fn(
        *mut c_void,
        f::fmi2String,
        f::fmi2Status,
        f::fmi2String,
        f::fmi2String,
    );
    type Variadic = unsafe extern "C" fn(
        *mut c_void,
        f::fmi2String,
        f::fmi2Status,
        f::fmi2String,
        f::fmi2String,
        ...
    );
    // SAFETY: see above.
    Some(unsafe { std::mem::transmute::<Fixed, Variadic>(record as Fixed) })
}

pub fn vr(name: &str) -> u32 {
    variables::by_name(name)
        .unwrap_or_else(|| panic!("{name}"))
        .value_reference
}

pub fn output_refs() -> Vec<u32> {
    VARIABLES
        .iter()
        .filter(|v| v.causality == Causality::Output)
        .map(|v| v.value_reference)
        .collect()
}

/// An instance with its own log; freed on drop.
pub struct Fmu {
    pub c: f::fmi2Component,
    pub log: Box<Log>,
    _callbacks: Box<f::fmi2CallbackFunctions>,
}

// SAFETY: an FMI instance may be used from any thread as long as one thread at a time does.
unsafe impl Send for Fmu {}

/// Callbacks without a logger (fmi2Instantiate must refuse them).
pub fn no_logger() -> f::fmi2CallbackFunctions {
    f::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

pub fn callbacks(log: &Log) -> Box<f::fmi2CallbackFunctions> {
    Box::new(f::fmi2CallbackFunctions {
        logger: recording_logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: (log as *const Log).cast_mut().cast(),
    })
}

/// `fmi2Instantiate` with these arguments; `Err` holds the log when it returns NULL.
pub fn instantiate(name: &str, fmu_type: f::fmi2Type, guid: &str) -> Result<Fmu, Vec<Entry>> {
    instantiate_logging(name, fmu_type, guid, false)
}

/// [`instantiate`] with `loggingOn` as given.
pub fn instantiate_logging(
    name: &str,
    fmu_type: f::fmi2Type,
    guid: &str,
    logging_on: bool,
) -> Result<Fmu, Vec<Entry>> {
    let log = Box::new(Log::default());
    let callbacks = callbacks(&log);
    let (name, guid) = (CString::new(name).unwrap(), CString::new(guid).unwrap());
    let resources = c"file:///tmp/fouling%20resources/";
    // SAFETY: every pointer is alive during the call; the callbacks outlive the instance.
    let c = unsafe {
        lib().fmi2Instantiate(
            name.as_ptr(),
            fmu_type,
            guid.as_ptr(),
            resources.as_ptr(),
            &*callbacks,
            0,
            c_int::from(logging_on),
        )
    };
    if c.is_null() {
        return Err(log.0.lock().unwrap().clone());
    }
    Ok(Fmu {
        c,
        log,
        _callbacks: callbacks,
    })
}

impl Fmu {
    pub fn new(name: &str) -> Fmu {
        instantiate(name, CO_SIMULATION, &variables::guid()).unwrap()
    }

    /// Instantiated, set up at `start`, initialized: ready to step.
    pub fn initialized(name: &str, start: f64) -> Fmu {
        let fmu = Fmu::new(name);
        fmu.initialize(start);
        fmu
    }

    pub fn initialize(&self, start: f64) {
        // SAFETY: a live instance of this FMU (for every unsafe call on `self.c` below).
        unsafe {
            assert_eq!(lib().fmi2SetupExperiment(self.c, 0, 0.0, start, 0, 0.0), OK);
            assert_eq!(lib().fmi2EnterInitializationMode(self.c), OK);
            assert_eq!(
                lib().fmi2ExitInitializationMode(self.c),
                OK,
                "{:?}",
                self.last()
            );
        }
    }

    /// Instantiated with `fidelity` set, then set up at 0 and initialized.
    pub fn at_fidelity(name: &str, fidelity: i32) -> Fmu {
        let fmu = Fmu::new(name);
        assert_eq!(fmu.set_integer(&[vr("fidelity")], &[fidelity]), OK);
        fmu.initialize(0.0);
        fmu
    }

    pub fn set_integer(&self, refs: &[u32], values: &[i32]) -> f::fmi2Status {
        assert_eq!(refs.len(), values.len());
        // SAFETY: live instance; arrays of the given length.
        unsafe { lib().fmi2SetInteger(self.c, refs.as_ptr(), refs.len(), values.as_ptr()) }
    }

    pub fn set_real(&self, refs: &[u32], values: &[f64]) -> f::fmi2Status {
        assert_eq!(refs.len(), values.len());
        // SAFETY: live instance; arrays of the given length.
        unsafe { lib().fmi2SetReal(self.c, refs.as_ptr(), refs.len(), values.as_ptr()) }
    }

    pub fn try_get_real(&self, refs: &[u32]) -> (f::fmi2Status, Vec<f64>) {
        let mut values = vec![f64::NAN; refs.len()];
        // SAFETY: live instance; arrays of the given length.
        let status =
            unsafe { lib().fmi2GetReal(self.c, refs.as_ptr(), refs.len(), values.as_mut_ptr()) };
        (status, values)
    }

    pub fn get_real(&self, refs: &[u32]) -> Vec<f64> {
        let (status, values) = self.try_get_real(refs);
        assert_eq!(status, OK, "{:?}", self.last());
        values
    }

    pub fn do_step(&self, t: f64, h: f64) -> f::fmi2Status {
        // SAFETY: live instance.
        unsafe { lib().fmi2DoStep(self.c, t, h, 1) }
    }

    /// Bits of every output after each of `n` steps of `h` from `t`.
    pub fn trajectory(&self, t: f64, h: f64, n: u32) -> Vec<Vec<u64>> {
        (0..n)
            .map(|i| {
                let now = t + f64::from(i) * h;
                let status = self.do_step(now, t + f64::from(i + 1) * h - now);
                assert!(status == OK || status == WARNING, "{:?}", self.last());
                let values = self.get_real(&output_refs());
                values.into_iter().map(f64::to_bits).collect()
            })
            .collect()
    }

    pub fn messages(&self) -> Vec<Entry> {
        self.log.0.lock().unwrap().clone()
    }

    pub fn last(&self) -> Entry {
        self.messages().pop().expect("a message")
    }

    /// The last message, which must be an error containing every one of `parts`.
    pub fn assert_last_error(&self, parts: &[&str]) {
        let entry = self.last();
        assert_eq!(entry.status, ERROR, "{entry:?}");
        assert_eq!(entry.category, "logStatusError");
        for part in parts {
            assert!(entry.printed.contains(part), "{part:?} not in {entry:?}");
        }
    }

    pub fn get_state(&self) -> f::fmi2FMUstate {
        let mut state: f::fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: live instance; `state` is a valid out pointer.
        assert_eq!(unsafe { lib().fmi2GetFMUstate(self.c, &mut state) }, OK);
        assert!(!state.is_null());
        state
    }

    pub fn set_state(&self, state: f::fmi2FMUstate) -> f::fmi2Status {
        // SAFETY: live instance; `state` from this FMU.
        unsafe { lib().fmi2SetFMUstate(self.c, state) }
    }

    pub fn free_state(&self, mut state: f::fmi2FMUstate) {
        // SAFETY: live instance; `state` from this FMU, freed once.
        assert_eq!(unsafe { lib().fmi2FreeFMUstate(self.c, &mut state) }, OK);
        assert!(state.is_null());
    }

    pub fn serialize(&self, state: f::fmi2FMUstate) -> Vec<u8> {
        let mut size = 0usize;
        // SAFETY: live instance; valid out pointer and a buffer of `size` bytes.
        unsafe {
            assert_eq!(
                lib().fmi2SerializedFMUstateSize(self.c, state, &mut size),
                OK
            );
            let mut bytes = vec![0u8; size];
            let status =
                lib().fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr().cast(), size);
            assert_eq!(status, OK);
            bytes
        }
    }

    /// Deserializes `bytes` (which must be accepted) and restores the state; returns it.
    pub fn restore(&self, bytes: &[u8]) -> f::fmi2FMUstate {
        let (status, state) = self.deserialize(bytes);
        assert_eq!(status, OK, "{:?}", self.messages());
        assert_eq!(self.set_state(state), OK);
        state
    }

    pub fn deserialize(&self, bytes: &[u8]) -> (f::fmi2Status, f::fmi2FMUstate) {
        let mut state: f::fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: live instance; `bytes` alive; valid out pointer.
        let status = unsafe {
            lib().fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut state)
        };
        (status, state)
    }
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: the instance is live and not used after this.
        unsafe { lib().fmi2FreeInstance(self.c) };
    }
}
