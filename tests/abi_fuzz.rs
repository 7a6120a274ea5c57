//! Call-sequence fuzzing of the cdylib through the raw host (tests/abi_common/host.rs): random
//! sequences of fmi2 calls, legal and illegal, with random arguments (NULL pointers, unknown and
//! wrong-type value references, NaN, ±inf, huge and out-of-range values, h ≤ 0, wrong
//! communication points, FMU states got, set, freed, serialized and deserialized from mutated
//! bytes). An oracle written from the standard's state machine (FMI 2.0, 4.2.4), independent of
//! the FMU's own table, predicts every status:
//!
//! - a call illegal in the current state is fmi2Error with "illegal call sequence" logged;
//! - every fmi2Error and fmi2Discard comes with a log line of its status and category, named
//!   after the function; every log line carries the declared category, the instance name and
//!   the host's environment pointer; no status is ever fmi2Fatal or fmi2Pending;
//! - a legal call with valid arguments succeeds and does what the standard says: a step advances
//!   the time by h (`fmi2LastSuccessfulTime`), a get returns what was set (or the start value
//!   after a reset, or what a restored FMU state held), outputs stay finite;
//! - any byte sequence other than one the FMU serialized is rejected by fmi2DeSerializeFMUstate.
//!
//! A watchdog aborts the process when one call takes longer than [`CALL_LIMIT`] (no hang).
//!
//! The suite runs [`DEFAULT_CASES`] cases; `FUZZ_CASES=100000 FUZZ_SEED=7 cargo test --release
//! --test abi_fuzz` runs more (each case is seeded by FUZZ_SEED and its index, and a failure names
//! both, so it can be replayed with `FUZZ_FIRST=<index> FUZZ_CASES=1`).

mod abi_common;

use abi_common::host::*;
use fmi_sys::fmi2 as f;
use fouling_heat_exchanger::fmi2::LOG_CATEGORIES;
use fouling_heat_exchanger::variables::{self, BaseType, Causality, Variability, VARIABLES};
use std::collections::HashMap;
use std::ffi::{c_int, CString};
use std::sync::Mutex;
use std::time::{Duration, Instant};

const DEFAULT_CASES: u64 = 2000;
const CALLS_PER_CASE: usize = 100;
/// Longest single call before the watchdog calls it a hang (debug build, level 1 at most).
const CALL_LIMIT: Duration = Duration::from_secs(30);
const FATAL: f::fmi2Status = f::fmi2Status_fmi2Fatal;

fn env_u64(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name}={v} is no number"))
        })
        .unwrap_or(default)
}

// ---- a seeded PRNG (SplitMix64) ---------------------------------------------------------------

struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, p: f64) -> bool {
        self.unit() < p
    }
    fn unit(&mut self) -> f64 {
        (self.next() >> 11) as f64 / (1u64 << 53) as f64
    }
    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[self.below(items.len())]
    }
}

// ---- the watchdog -----------------------------------------------------------------------------

/// The call in progress and when it began.
static CURRENT: Mutex<Option<(Instant, String)>> = Mutex::new(None);

/// How often each (function, status) pair occurred, for the summary line: the fuzzing reaches
/// deep states (steps, restored states, deserialized bytes) and not only refusals.
static SEEN: Mutex<Option<HashMap<(String, f::fmi2Status), u64>>> = Mutex::new(None);

fn start_watchdog() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::thread::spawn(|| loop {
            std::thread::sleep(Duration::from_millis(500));
            if let Some((since, what)) = CURRENT.lock().unwrap().as_ref() {
                if since.elapsed() > CALL_LIMIT {
                    eprintln!("abi_fuzz: {what} has run for {:?}: hang", since.elapsed());
                    std::process::abort();
                }
            }
        });
    });
}

/// Runs one FMU call under the watchdog.
fn timed<T>(what: impl FnOnce() -> String, call: impl FnOnce() -> T) -> T {
    *CURRENT.lock().unwrap() = Some((Instant::now(), what()));
    let result = call();
    *CURRENT.lock().unwrap() = None;
    result
}

/// `p`, or NULL when `null` (a NULL argument on purpose).
fn or_null<T>(p: *const T, null: bool) -> *const T {
    if null {
        std::ptr::null()
    } else {
        p
    }
}

/// [`or_null`] for out pointers.
fn or_null_mut<T>(p: *mut T, null: bool) -> *mut T {
    if null {
        std::ptr::null_mut()
    } else {
        p
    }
}

// ---- the oracle -------------------------------------------------------------------------------

/// The states of the standard's co-simulation state machine an instance can be in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum S {
    Instantiated,
    InitMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
}

use S::*;

const LIVE: &[S] = &[
    Instantiated,
    InitMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
];
const READABLE: &[S] = &[InitMode, StepComplete, StepFailed, Terminated, Error];
const WRITABLE: &[S] = &[Instantiated, InitMode, StepComplete];
const STATUS: &[S] = &[StepComplete, StepFailed, Terminated];

/// What the host knows about the instance (or about a saved FMU state of it).
#[derive(Clone, Debug)]
struct Known {
    state: S,
    time: f64,
    start: f64,
    stop: Option<f64>,
    /// Every non-output variable's value, as f64 (Integer and Boolean exactly representable).
    values: HashMap<u32, f64>,
}

impl Known {
    fn fresh() -> Known {
        Known {
            state: Instantiated,
            time: 0.0,
            start: 0.0,
            stop: None,
            values: VARIABLES
                .iter()
                .filter(|v| v.causality != Causality::Output)
                .map(|v| {
                    (
                        v.value_reference,
                        v.start.expect("non-outputs have a start"),
                    )
                })
                .collect(),
        }
    }
}

/// The standard's rule for setting a variable in a state (FMI 2.0, 4.2.4).
fn may_set(v: &variables::Variable, s: S) -> bool {
    match (v.causality, v.variability) {
        (Causality::Output, _) => false,
        (Causality::Parameter, Variability::Fixed) => matches!(s, Instantiated | InitMode),
        _ => WRITABLE.contains(&s),
    }
}

/// An FMU state the host holds, with what restoring it must give.
struct Held {
    ptr: f::fmi2FMUstate,
    known: Known,
}

/// A case: one instance, its oracle, its saved states, its serialized bytes.
struct Case<'a> {
    rng: &'a mut Rng,
    fmu: Fmu,
    name: String,
    known: Known,
    held: Vec<Held>,
    bytes: Vec<(Vec<u8>, Known)>,
    /// Log entries already checked.
    seen: usize,
    calls: u64,
    trace: Vec<String>,
}

/// A value reference of each base type, of outputs and of non-outputs, and some unknown ones.
fn refs_of(base: BaseType) -> Vec<u32> {
    VARIABLES
        .iter()
        .filter(|v| v.base_type() == base)
        .map(|v| v.value_reference)
        .collect()
}

const UNKNOWN_REFS: &[u32] = &[9999, u32::MAX, 0x8000_0000];

impl Case<'_> {
    fn trace(&mut self, line: String) {
        self.trace.push(line);
    }

    /// Checks the log lines that arrived since the last check, and returns them.
    fn new_entries(&mut self) -> Vec<Entry> {
        let all = self.fmu.messages();
        let new = all[self.seen..].to_vec();
        self.seen = all.len();
        let environment = &*self.fmu.log as *const Log as usize;
        let declared: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
        for e in &new {
            assert_eq!(e.environment, environment, "{e:?}");
            assert_eq!(e.instance, self.name, "{e:?}");
            assert!(declared.contains(&e.category.as_str()), "{e:?}");
            assert_eq!(
                e.message.replace("%%", "%"),
                e.printed,
                "printf prints the text as it is: {e:?}"
            );
        }
        new
    }

    /// Checks a status against the expectation and the log lines it must come with.
    fn expect(&mut self, call: &str, status: f::fmi2Status, expected: &[f::fmi2Status]) {
        let entries = self.new_entries();
        self.trace(format!("{call} -> {status} (expected {expected:?})"));
        *SEEN
            .lock()
            .unwrap()
            .get_or_insert_with(HashMap::new)
            .entry((call.to_string(), status))
            .or_default() += 1;
        assert!(status != FATAL && status != f::fmi2Status_fmi2Pending);
        assert!(
            expected.contains(&status),
            "{call}: status {status}, expected one of {expected:?}; state {:?}; log {entries:?}",
            self.known.state
        );
        if status == ERROR || status == DISCARD {
            let last = entries
                .last()
                .unwrap_or_else(|| panic!("{call}: status {status} without a log line"));
            assert_eq!(last.status, status, "{last:?}");
            // Discards are filed with the errors (logStatusError), as declared.
            assert_eq!(last.category, "logStatusError");
            assert!(last.printed.starts_with(&format!("{call}:")), "{last:?}");
        }
    }

    /// The expectation for a call allowed in `states`: fmi2Error with "illegal call sequence"
    /// outside them (returns false), else `legal` (returns true).
    fn gate(
        &mut self,
        call: &str,
        states: &[S],
        status: f::fmi2Status,
        legal: &[f::fmi2Status],
    ) -> bool {
        if states.contains(&self.known.state) {
            self.expect(call, status, legal);
            true
        } else {
            self.expect(call, status, &[ERROR]);
            let last = self.fmu.last();
            assert!(
                last.printed.contains("illegal call sequence"),
                "{call} in {:?}: {last:?}",
                self.known.state
            );
            false
        }
    }

    fn c(&self) -> f::fmi2Component {
        self.fmu.c
    }

    // ---- random arguments ----

    fn real_value(&mut self, v: Option<&variables::Variable>) -> f64 {
        let lo = v.and_then(|v| v.min).unwrap_or(-1e3);
        let hi = v.and_then(|v| v.max).unwrap_or(1e3);
        match self.rng.below(10) {
            0 => self.rng.pick(&[f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
            1 => self.rng.pick(&[
                1e308,
                -1e308,
                f64::MAX,
                f64::MIN_POSITIVE,
                -0.0,
                1e-300,
                5e-324,
            ]),
            2 => lo - 1.0 - lo.abs(),
            3 => hi + 1.0 + hi.abs(),
            4 => self.rng.pick(&[lo, hi]),
            _ => lo + (hi.min(lo + 1e6) - lo) * self.rng.unit(),
        }
    }

    fn int_value(&mut self, v: Option<&variables::Variable>) -> i32 {
        if v.is_some_and(|v| v.name == "fidelity") {
            // Level 2 initializes for seconds in a debug build: left to tests/abi_states.rs.
            return self.rng.pick(&[0, 0, 0, 1, 3, -1, i32::MAX]);
        }
        let lo = v.and_then(|v| v.min).unwrap_or(0.0).clamp(-1e3, 1e3) as i64;
        let hi = v.and_then(|v| v.max).unwrap_or(10.0).clamp(-1e3, 1e3) as i64;
        let value = match self.rng.below(6) {
            0 => self
                .rng
                .pick(&[i64::from(i32::MIN), i64::from(i32::MAX), lo - 1, hi + 1]),
            _ => lo + self.rng.below((hi - lo + 1) as usize) as i64,
        };
        value as i32
    }

    /// 0 to 3 references: mostly of `base`, sometimes of another type or unknown.
    fn refs(&mut self, base: BaseType) -> Vec<u32> {
        let n = self.rng.below(4);
        (0..n)
            .map(|_| match self.rng.below(12) {
                0 => self.rng.pick(UNKNOWN_REFS),
                1 => {
                    let other =
                        self.rng
                            .pick(&[BaseType::Real, BaseType::Integer, BaseType::Boolean]);
                    self.rng.pick(&refs_of(other))
                }
                _ => self.rng.pick(&refs_of(base)),
            })
            .collect()
    }

    /// Whether `vrs` are all known and of `base`.
    fn all_of(vrs: &[u32], base: BaseType) -> bool {
        vrs.iter()
            .all(|&vr| variables::by_value_reference(vr).is_some_and(|v| v.base_type() == base))
    }

    // ---- the calls ----

    fn setup_experiment(&mut self) {
        let start = self
            .rng
            .pick(&[0.0, 0.0, 100.0, -50.0, 1e6, f64::NAN, f64::INFINITY]);
        let stop_defined = self.rng.chance(0.4);
        let stop = self
            .rng
            .pick(&[start + 3600.0, start + 300.0, start - 1.0, f64::NAN, start]);
        let status = timed(
            || format!("fmi2SetupExperiment({start}, {stop_defined}, {stop})"),
            // SAFETY: live instance.
            || unsafe {
                lib().fmi2SetupExperiment(self.c(), 0, 0.0, start, c_int::from(stop_defined), stop)
            },
        );
        let valid = start.is_finite() && (!stop_defined || (stop.is_finite() && stop >= start));
        let legal = if valid { [OK] } else { [ERROR] };
        if self.gate("fmi2SetupExperiment", &[Instantiated], status, &legal) && valid {
            self.known.start = start;
            self.known.stop = stop_defined.then_some(stop);
        }
    }

    fn enter_initialization(&mut self) {
        // SAFETY: live instance.
        let status = unsafe { lib().fmi2EnterInitializationMode(self.c()) };
        if self.gate(
            "fmi2EnterInitializationMode",
            &[Instantiated],
            status,
            &[OK],
        ) {
            self.known.state = InitMode;
        }
    }

    fn exit_initialization(&mut self) {
        let status = timed(
            || "fmi2ExitInitializationMode".into(),
            // SAFETY: live instance.
            || unsafe { lib().fmi2ExitInitializationMode(self.c()) },
        );
        // Random parameters may be inconsistent (e.g. particle sizes): then Error, with why.
        if self.gate(
            "fmi2ExitInitializationMode",
            &[InitMode],
            status,
            &[OK, ERROR],
        ) {
            if status == OK {
                self.known.state = StepComplete;
                self.known.time = self.known.start;
            } else {
                self.known.state = Error;
            }
        }
    }

    fn do_step(&mut self) {
        let time = self.known.time;
        let h = match self.rng.below(8) {
            0 => self
                .rng
                .pick(&[0.0, -60.0, -0.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY]),
            1 => self
                .rng
                .pick(&[1e300, 1e9, 5e-324, f64::MIN_POSITIVE, 1e-6]),
            _ => self.rng.pick(&[60.0, 1.0, 0.25, 600.0, 3600.0]),
        };
        let off = 1e-3 * time.abs().max(1.0).max(h.abs().min(1e300));
        let current = match self.rng.below(6) {
            0 => self
                .rng
                .pick(&[time + off, time - off, f64::NAN, f64::INFINITY]),
            _ => time,
        };
        let status = timed(
            || format!("fmi2DoStep({current}, {h}) at {time}"),
            // SAFETY: live instance.
            || unsafe { lib().fmi2DoStep(self.c(), current, h, self.rng.below(2) as c_int) },
        );
        // The documented tolerance of time comparisons: 1e-9 × max(1 s, |t|, h).
        let past_stop = self
            .known
            .stop
            .is_some_and(|stop| time + h > stop + 1e-9 * stop.abs().max(1.0).max(h));
        let valid = h.is_finite() && h > 0.0 && current == time && !past_stop;
        let legal: &[_] = if valid {
            &[OK, WARNING, DISCARD]
        } else {
            &[ERROR]
        };
        if !self.gate("fmi2DoStep", &[StepComplete], status, legal) || !valid {
            return;
        }
        if status == DISCARD {
            self.known.state = StepFailed;
            return;
        }
        self.known.time = time + h;
        let mut reported = f64::NAN;
        // SAFETY: live instance; valid out pointer.
        let s = unsafe {
            lib().fmi2GetRealStatus(
                self.c(),
                f::fmi2StatusKind_fmi2LastSuccessfulTime,
                &mut reported,
            )
        };
        self.expect("fmi2GetRealStatus", s, &[OK]);
        assert_eq!(
            reported.to_bits(),
            self.known.time.to_bits(),
            "time advanced by h"
        );
        let outputs = self.fmu.get_real(&output_refs());
        self.new_entries();
        assert!(
            outputs.iter().all(|x| x.is_finite()),
            "after fmi2DoStep({current}, {h}) -> {status}: {outputs:?}"
        );
    }

    fn terminate(&mut self) {
        // SAFETY: live instance.
        let status = unsafe { lib().fmi2Terminate(self.c()) };
        if self.gate("fmi2Terminate", &[StepComplete, StepFailed], status, &[OK]) {
            self.known.state = Terminated;
        }
    }

    fn reset(&mut self) {
        // SAFETY: live instance.
        let status = unsafe { lib().fmi2Reset(self.c()) };
        if self.gate("fmi2Reset", LIVE, status, &[OK]) {
            self.known = Known::fresh();
        }
    }

    fn get_values(&mut self) {
        let base = self
            .rng
            .pick(&[BaseType::Real, BaseType::Integer, BaseType::Boolean]);
        let vrs = self.refs(base);
        let n = vrs.len();
        let null_refs = n > 0 && self.rng.chance(0.05);
        let null_values = n > 0 && self.rng.chance(0.05);
        let vr_ptr = or_null(vrs.as_ptr(), null_refs);
        let mut reals = vec![f64::NAN; n];
        let mut ints = vec![-7; n];
        let (name, status) = timed(
            || format!("get {base:?} {vrs:?}"),
            // SAFETY: live instance; arrays of n elements, or NULL on purpose.
            || unsafe {
                match base {
                    BaseType::Real => {
                        let p = or_null_mut(reals.as_mut_ptr(), null_values);
                        ("fmi2GetReal", lib().fmi2GetReal(self.c(), vr_ptr, n, p))
                    }
                    BaseType::Integer => {
                        let p = or_null_mut(ints.as_mut_ptr(), null_values);
                        (
                            "fmi2GetInteger",
                            lib().fmi2GetInteger(self.c(), vr_ptr, n, p),
                        )
                    }
                    _ => {
                        let p = or_null_mut(ints.as_mut_ptr(), null_values);
                        (
                            "fmi2GetBoolean",
                            lib().fmi2GetBoolean(self.c(), vr_ptr, n, p),
                        )
                    }
                }
            },
        );
        let valid = !null_refs && !null_values && Self::all_of(&vrs, base);
        // Outputs before a successful initialization come from a trial one, which inconsistent
        // random parameters make fail: then fmi2Error, with why.
        let wants_output = vrs.iter().any(|&vr| !self.known.values.contains_key(&vr));
        let trial = wants_output && matches!(self.known.state, InitMode | Error);
        let legal: &[_] = match (valid, trial) {
            (true, false) => &[OK],
            (true, true) => &[OK, ERROR],
            _ => &[ERROR],
        };
        if !self.gate(name, READABLE, status, legal) || status != OK {
            return;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            let got = match base {
                BaseType::Real => reals[i],
                _ => f64::from(ints[i]),
            };
            match self.known.values.get(&vr) {
                Some(&want) => assert_eq!(
                    got.to_bits(),
                    want.to_bits(),
                    "{} read {got}, the host set {want}",
                    variables::by_value_reference(vr).unwrap().name
                ),
                None => assert!(got.is_finite(), "output {vr} = {got}"),
            }
        }
    }

    fn set_values(&mut self) {
        let base = self.rng.pick(&[
            BaseType::Real,
            BaseType::Real,
            BaseType::Integer,
            BaseType::Boolean,
        ]);
        let vrs = self.refs(base);
        let n = vrs.len();
        let targets: Vec<_> = vrs
            .iter()
            .map(|&vr| variables::by_value_reference(vr))
            .collect();
        let reals: Vec<f64> = targets.iter().map(|v| self.real_value(*v)).collect();
        let ints: Vec<i32> = targets
            .iter()
            .map(|v| match base {
                BaseType::Boolean => self.rng.pick(&[0, 1, 1, -3, 2]),
                _ => self.int_value(*v),
            })
            .collect();
        let null_refs = n > 0 && self.rng.chance(0.05);
        let null_values = n > 0 && self.rng.chance(0.05);
        let vr_ptr = or_null(vrs.as_ptr(), null_refs);
        let (name, status) = timed(
            || format!("set {base:?} {vrs:?} {reals:?} {ints:?}"),
            // SAFETY: live instance; arrays of n elements, or NULL on purpose.
            || unsafe {
                match base {
                    BaseType::Real => {
                        let p = or_null(reals.as_ptr(), null_values);
                        ("fmi2SetReal", lib().fmi2SetReal(self.c(), vr_ptr, n, p))
                    }
                    BaseType::Integer => {
                        let p = or_null(ints.as_ptr(), null_values);
                        (
                            "fmi2SetInteger",
                            lib().fmi2SetInteger(self.c(), vr_ptr, n, p),
                        )
                    }
                    _ => {
                        let p = or_null(ints.as_ptr(), null_values);
                        (
                            "fmi2SetBoolean",
                            lib().fmi2SetBoolean(self.c(), vr_ptr, n, p),
                        )
                    }
                }
            },
        );
        let state = self.known.state;
        let values: Vec<f64> = (0..n)
            .map(|i| match base {
                BaseType::Real => reals[i],
                BaseType::Integer => f64::from(ints[i]),
                _ => f64::from(u8::from(ints[i] != 0)),
            })
            .collect();
        let valid = !null_refs
            && !null_values
            && targets.iter().zip(&values).all(|(v, &x)| {
                v.is_some_and(|v| {
                    v.base_type() == base
                        && may_set(v, state)
                        && variables::check_value(v, x).is_ok()
                })
            });
        let legal = if valid { [OK] } else { [ERROR] };
        if self.gate(name, WRITABLE, status, &legal) && valid {
            for (vr, x) in vrs.iter().zip(values) {
                self.known.values.insert(*vr, x);
            }
        }
    }

    fn strings(&mut self) {
        let vrs = self.refs(BaseType::Real);
        let mut out = vec![std::ptr::null(); vrs.len()];
        let get = self.rng.chance(0.5);
        // SAFETY: live instance; arrays of vrs.len() elements (never read: no String variables).
        let status = unsafe {
            if get {
                lib().fmi2GetString(self.c(), vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
            } else {
                lib().fmi2SetString(self.c(), vrs.as_ptr(), vrs.len(), out.as_ptr())
            }
        };
        let (name, states) = if get {
            ("fmi2GetString", READABLE)
        } else {
            ("fmi2SetString", WRITABLE)
        };
        let legal = if vrs.is_empty() { [OK] } else { [ERROR] };
        self.gate(name, states, status, &legal);
    }

    fn debug_logging(&mut self) {
        let pool = [
            "logEvents",
            "logStatusError",
            "logAll",
            "logBogus",
            "log%s%n",
            "",
        ];
        let names: Vec<CString> = (0..self.rng.below(4))
            .map(|_| CString::new(self.rng.pick(&pool)).unwrap())
            .collect();
        let mut ptrs: Vec<f::fmi2String> = names.iter().map(|n| n.as_ptr()).collect();
        let null_entry = !ptrs.is_empty() && self.rng.chance(0.1);
        if null_entry {
            ptrs[0] = std::ptr::null();
        }
        let null_array = !ptrs.is_empty() && self.rng.chance(0.05);
        let array = or_null(ptrs.as_ptr(), null_array);
        let on = self.rng.below(2) as c_int;
        // SAFETY: live instance; array of ptrs.len() strings (or NULL on purpose).
        let status = unsafe { lib().fmi2SetDebugLogging(self.c(), on, ptrs.len(), array) };
        let declared: Vec<&str> = LOG_CATEGORIES.iter().map(|c| c.0).collect();
        let valid = !null_entry
            && !null_array
            && names
                .iter()
                .all(|n| declared.contains(&n.to_str().unwrap()));
        let legal = if valid { [OK] } else { [ERROR] };
        self.gate("fmi2SetDebugLogging", LIVE, status, &legal);
    }

    fn status_query(&mut self) {
        let kind = self.rng.pick(&[0u32, 1, 2, 3, 4, 99]);
        let null = self.rng.chance(0.05);
        let which = self.rng.below(5);
        let (mut st, mut real, mut int, mut flag) = (99u32, f64::NAN, -1, -1);
        let mut text: f::fmi2String = std::ptr::null();
        // SAFETY: live instance; valid out pointers, or NULL on purpose.
        let (name, status, answers) = unsafe {
            let c = self.c();
            macro_rules! out {
                ($v:ident) => {
                    if null {
                        std::ptr::null_mut()
                    } else {
                        &mut $v
                    }
                };
            }
            match which {
                0 => ("fmi2GetStatus", lib().fmi2GetStatus(c, kind, out!(st)), 0),
                1 => (
                    "fmi2GetRealStatus",
                    lib().fmi2GetRealStatus(c, kind, out!(real)),
                    2,
                ),
                2 => (
                    "fmi2GetIntegerStatus",
                    lib().fmi2GetIntegerStatus(c, kind, out!(int)),
                    99,
                ),
                3 => (
                    "fmi2GetBooleanStatus",
                    lib().fmi2GetBooleanStatus(c, kind, out!(flag)),
                    3,
                ),
                _ => (
                    "fmi2GetStringStatus",
                    lib().fmi2GetStringStatus(c, kind, out!(text)),
                    99,
                ),
            }
        };
        let legal: &[_] = if null || kind > 3 {
            &[ERROR]
        } else if kind == answers {
            &[OK]
        } else {
            &[DISCARD]
        };
        if !self.gate(name, STATUS, status, legal) || status != OK {
            return;
        }
        let failed = self.known.state == StepFailed;
        match which {
            0 => assert_eq!(st, if failed { DISCARD } else { OK }),
            1 => assert_eq!(real.to_bits(), self.known.time.to_bits()),
            _ => assert_eq!(flag, c_int::from(failed)),
        }
    }

    fn unsupported(&mut self) {
        let refs = [self.rng.pick(&refs_of(BaseType::Real))];
        let mut out = [0.0; 4];
        let mut flags = [0; 2];
        let c = self.c();
        // SAFETY: live instance; arrays as long as said (the FMU reads none of them).
        let (name, status) = unsafe {
            match self.rng.below(8) {
                0 => (
                    "fmi2GetDirectionalDerivative",
                    lib().fmi2GetDirectionalDerivative(
                        c,
                        refs.as_ptr(),
                        1,
                        refs.as_ptr(),
                        1,
                        out.as_ptr(),
                        out.as_mut_ptr(),
                    ),
                ),
                1 => (
                    "fmi2SetRealInputDerivatives",
                    lib().fmi2SetRealInputDerivatives(
                        c,
                        refs.as_ptr(),
                        1,
                        [1].as_ptr(),
                        out.as_ptr(),
                    ),
                ),
                2 => ("fmi2CancelStep", lib().fmi2CancelStep(c)),
                3 => ("fmi2EnterEventMode", lib().fmi2EnterEventMode(c)),
                4 => ("fmi2SetTime", lib().fmi2SetTime(c, f64::NAN)),
                5 => (
                    "fmi2CompletedIntegratorStep",
                    lib().fmi2CompletedIntegratorStep(c, 1, &mut flags[0], &mut flags[1]),
                ),
                6 => (
                    "fmi2GetContinuousStates",
                    lib().fmi2GetContinuousStates(c, std::ptr::null_mut(), 3),
                ),
                _ => (
                    "fmi2GetEventIndicators",
                    lib().fmi2GetEventIndicators(c, out.as_mut_ptr(), 4),
                ),
            }
        };
        self.expect(name, status, &[ERROR]);
    }

    fn get_state(&mut self) {
        let reuse = !self.held.is_empty() && self.rng.chance(0.3);
        let index = self.rng.below(self.held.len().max(1));
        let mut ptr = if reuse {
            self.held[index].ptr
        } else {
            std::ptr::null_mut()
        };
        let null_out = self.rng.chance(0.05);
        let out = if null_out {
            std::ptr::null_mut()
        } else {
            &mut ptr
        };
        // SAFETY: live instance; `ptr` is NULL or a held state of this FMU.
        let status = unsafe { lib().fmi2GetFMUstate(self.c(), out) };
        let legal = if null_out { [ERROR] } else { [OK] };
        if !self.gate("fmi2GetFMUstate", LIVE, status, &legal) || null_out {
            return;
        }
        let known = self.known.clone();
        if reuse {
            assert_eq!(ptr, self.held[index].ptr, "reused");
            self.held[index].known = known;
        } else {
            assert!(!ptr.is_null());
            self.held.push(Held { ptr, known });
        }
    }

    fn set_state(&mut self) {
        let index = (!self.held.is_empty() && self.rng.chance(0.9))
            .then(|| self.rng.below(self.held.len()));
        let ptr = index.map_or(std::ptr::null_mut(), |i| self.held[i].ptr);
        // SAFETY: live instance; `ptr` is NULL or a held state of this FMU.
        let status = unsafe { lib().fmi2SetFMUstate(self.c(), ptr) };
        let legal = if index.is_some() { [OK] } else { [ERROR] };
        if self.gate("fmi2SetFMUstate", LIVE, status, &legal) {
            if let Some(i) = index {
                self.known = self.held[i].known.clone();
            }
        }
    }

    fn free_state(&mut self) {
        let index = (!self.held.is_empty() && self.rng.chance(0.9))
            .then(|| self.rng.below(self.held.len()));
        let mut ptr = index.map_or(std::ptr::null_mut(), |i| self.held[i].ptr);
        let null_out = self.rng.chance(0.05);
        let out = if null_out {
            std::ptr::null_mut()
        } else {
            &mut ptr
        };
        // SAFETY: live instance; `*out` is NULL or a held state of this FMU, freed once.
        let status = unsafe { lib().fmi2FreeFMUstate(self.c(), out) };
        let legal = if null_out { [ERROR] } else { [OK] };
        if self.gate("fmi2FreeFMUstate", LIVE, status, &legal) && !null_out {
            assert!(ptr.is_null(), "FreeFMUstate sets the pointer to NULL");
            if let Some(i) = index {
                self.held.swap_remove(i);
            }
        }
    }

    fn serialize(&mut self) {
        if self.held.is_empty() || !LIVE.contains(&self.known.state) {
            return;
        }
        let i = self.rng.below(self.held.len());
        let ptr = self.held[i].ptr;
        let mut size = 0usize;
        // SAFETY: live instance; `ptr` is a held state; valid out pointer.
        let status = unsafe { lib().fmi2SerializedFMUstateSize(self.c(), ptr, &mut size) };
        self.expect("fmi2SerializedFMUstateSize", status, &[OK]);
        let wrong = self.rng.chance(0.1);
        let given = if wrong { size - 1 } else { size };
        let mut bytes = vec![0u8; size];
        // SAFETY: as above; the buffer holds `size` >= `given` bytes.
        let status =
            unsafe { lib().fmi2SerializeFMUstate(self.c(), ptr, bytes.as_mut_ptr().cast(), given) };
        self.expect(
            "fmi2SerializeFMUstate",
            status,
            if wrong { &[ERROR] } else { &[OK] },
        );
        if !wrong {
            self.bytes.push((bytes, self.held[i].known.clone()));
        }
    }

    /// The bytes of a serialized state, changed at random (or not at all).
    fn mutated(&mut self, good: &[u8]) -> Vec<u8> {
        let mut b = good.to_vec();
        match self.rng.below(10) {
            0 => return b,
            1 => b.truncate(self.rng.below(good.len())),
            2 => b.extend((0..1 + self.rng.below(8)).map(|_| self.rng.next() as u8)),
            3 => b[8..10].copy_from_slice(&2u16.to_le_bytes()),
            4 => b[10..18].copy_from_slice(&self.rng.next().to_le_bytes()),
            5 => {
                b = (0..self.rng.below(64))
                    .map(|_| self.rng.next() as u8)
                    .collect()
            }
            6 => {
                let at = self.rng.below(b.len());
                b[at] = self.rng.next() as u8;
            }
            _ => {
                for _ in 0..1 + self.rng.below(3) {
                    let at = self.rng.below(b.len());
                    b[at] ^= 1 << self.rng.below(8);
                }
            }
        }
        b
    }

    fn deserialize(&mut self) {
        if self.bytes.is_empty() {
            return;
        }
        let (good, known) = self.bytes[self.rng.below(self.bytes.len())].clone();
        let bytes = self.mutated(&good);
        let mut ptr: f::fmi2FMUstate = std::ptr::null_mut();
        let status = timed(
            || format!("fmi2DeSerializeFMUstate of {} bytes", bytes.len()),
            // SAFETY: live instance; `bytes` alive; valid out pointer.
            || unsafe {
                lib().fmi2DeSerializeFMUstate(
                    self.c(),
                    bytes.as_ptr().cast(),
                    bytes.len(),
                    &mut ptr,
                )
            },
        );
        let intact = bytes == good;
        let legal = if intact { [OK] } else { [ERROR] };
        if self.gate("fmi2DeSerializeFMUstate", LIVE, status, &legal) && intact {
            assert!(!ptr.is_null());
            self.held.push(Held { ptr, known });
        } else {
            assert!(ptr.is_null(), "nothing made of rejected bytes");
        }
    }

    fn null_component(&mut self) {
        let null = std::ptr::null_mut();
        // SAFETY: NULL is what is being tested.
        let status = unsafe {
            match self.rng.below(4) {
                0 => lib().fmi2DoStep(null, 0.0, 1.0, 0),
                1 => lib().fmi2GetReal(null, std::ptr::null(), 0, std::ptr::null_mut()),
                2 => lib().fmi2SetFMUstate(null, std::ptr::null_mut()),
                _ => lib().fmi2Reset(null),
            }
        };
        assert_eq!(status, ERROR, "NULL component");
        assert!(self.new_entries().is_empty(), "no logger to reach");
    }

    /// One random call; mostly the ones that move the state machine forward.
    fn step(&mut self) {
        self.calls += 1;
        match self.rng.below(40) {
            0..=2 => self.setup_experiment(),
            3..=5 => self.enter_initialization(),
            6..=8 => self.exit_initialization(),
            9..=16 => self.do_step(),
            17 => self.terminate(),
            // A reset ends the history built so far: rarer than the rest.
            18 if self.rng.chance(0.3) => self.reset(),
            18 => self.do_step(),
            19..=22 => self.get_values(),
            23..=27 => self.set_values(),
            28 => self.strings(),
            29 => self.debug_logging(),
            30 => self.status_query(),
            31 => self.unsupported(),
            32 => self.get_state(),
            33 => self.set_state(),
            34 => self.free_state(),
            35 => self.serialize(),
            36..=37 => self.deserialize(),
            _ => self.null_component(),
        }
    }

    fn finish(mut self) -> u64 {
        for held in std::mem::take(&mut self.held) {
            self.fmu.free_state(held.ptr);
        }
        self.calls
    }
}

/// fmi2Instantiate with a random defect, which must give NULL with the reason logged.
fn bad_instantiation(rng: &mut Rng) {
    let log = Box::new(Log::default());
    let callbacks = callbacks(&log);
    let guid = CString::new(variables::guid()).unwrap();
    let other = c"{00000000-0000-0000-0000-000000000000}";
    let (name, fmu_type, guid) = match rng.below(4) {
        0 => (c"x".as_ptr(), CO_SIMULATION, other.as_ptr()),
        1 => (c"x".as_ptr(), f::fmi2Type_fmi2ModelExchange, guid.as_ptr()),
        2 => (c"".as_ptr(), CO_SIMULATION, guid.as_ptr()),
        _ => (c"x".as_ptr(), CO_SIMULATION, std::ptr::null()),
    };
    // SAFETY: valid or NULL strings; the callbacks are alive during the call.
    let c =
        unsafe { lib().fmi2Instantiate(name, fmu_type, guid, std::ptr::null(), &*callbacks, 0, 1) };
    assert!(c.is_null());
    let entries = log.0.lock().unwrap();
    assert_eq!(entries.len(), 1, "{entries:?}");
    assert_eq!(entries[0].status, ERROR);
    assert!(entries[0].printed.starts_with("fmi2Instantiate: "));
}

fn run_case(seed: u64, index: u64) -> u64 {
    let mut rng = Rng(seed ^ index.wrapping_mul(0x2545_f491_4f6c_dd1d));
    if rng.chance(0.1) {
        bad_instantiation(&mut rng);
    }
    let name = rng
        .pick(&["fuzz", "fuzz%s%d", "%n%n%n", "100%"])
        .to_string();
    let fmu = instantiate_logging(&name, CO_SIMULATION, &variables::guid(), rng.chance(0.5))
        .expect("instantiate");
    let mut case = Case {
        rng: &mut rng,
        fmu,
        name,
        known: Known::fresh(),
        held: Vec::new(),
        bytes: Vec::new(),
        seen: 0,
        calls: 0,
        trace: Vec::new(),
    };
    case.new_entries();
    for _ in 0..CALLS_PER_CASE {
        let outcome = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| case.step()));
        if let Err(panic) = outcome {
            let tail = case.trace.len().saturating_sub(12);
            eprintln!(
                "abi_fuzz: case {index} of seed {seed} failed; its last calls:\n  {}",
                case.trace[tail..].join("\n  ")
            );
            let start = Known::fresh();
            let mut changed: Vec<String> = case
                .known
                .values
                .iter()
                .filter(|(vr, x)| start.values[vr].to_bits() != x.to_bits())
                .map(|(vr, x)| {
                    format!("{} = {x}", variables::by_value_reference(*vr).unwrap().name)
                })
                .collect();
            changed.sort();
            eprintln!(
                "  state {:?}, t = {}, values set: {}",
                case.known.state,
                case.known.time,
                changed.join(", ")
            );
            std::panic::resume_unwind(panic);
        }
    }
    case.finish()
}

#[test]
fn random_call_sequences_are_answered_as_the_standard_says() {
    start_watchdog();
    let seed = env_u64("FUZZ_SEED", 0x5eed);
    let first = env_u64("FUZZ_FIRST", 0);
    let cases = env_u64("FUZZ_CASES", DEFAULT_CASES);
    let began = Instant::now();
    let calls: u64 = (first..first + cases).map(|i| run_case(seed, i)).sum();
    eprintln!(
        "abi_fuzz: {cases} cases, {calls} calls, seed {seed:#x}, in {:.1?}",
        began.elapsed()
    );
    let seen = SEEN.lock().unwrap().take().unwrap_or_default();
    let mut counts: Vec<_> = seen.into_iter().collect();
    counts.sort();
    for ((call, status), n) in &counts {
        eprintln!("  {call} -> {status}: {n}");
    }
    let count = |call: &str, status| seen_count(&counts, call, status);
    for (call, status) in (cases >= 100)
        .then_some([
            ("fmi2DoStep", OK),
            ("fmi2SetFMUstate", OK),
            ("fmi2DeSerializeFMUstate", OK),
            ("fmi2DeSerializeFMUstate", ERROR),
            ("fmi2GetReal", OK),
            ("fmi2SetReal", OK),
        ])
        .into_iter()
        .flatten()
    {
        assert!(
            count(call, status) * 100 >= cases,
            "{call} -> {status} seen {} times in {cases} cases: the fuzzing stays shallow",
            count(call, status)
        );
    }
}

fn seen_count(counts: &[((String, f::fmi2Status), u64)], call: &str, status: f::fmi2Status) -> u64 {
    counts
        .iter()
        .find(|((c, s), _)| c == call && *s == status)
        .map_or(0, |(_, n)| *n)
}

/// Found by this fuzzing: a gas velocity of 5e-324 m/s (subnormal, inside the declared [0, 30])
/// gave `pressure_drop` = inf (the Reynolds number underflowed to 0 in `Re^-0.316`). Fixed in
/// `physics::exchanger::pressure_drop` (f·V² as one power of V); this test keeps it fixed.
#[test]
fn subnormal_gas_velocity_gives_finite_outputs() {
    let fmu = Fmu::new("subnormal");
    assert_eq!(fmu.set_real(&[vr("gas_velocity")], &[5e-324]), OK);
    fmu.initialize(0.0);
    assert_eq!(fmu.do_step(0.0, 60.0), OK);
    let outputs = fmu.get_real(&output_refs());
    assert!(outputs.iter().all(|x| x.is_finite()), "{outputs:?}");
}
