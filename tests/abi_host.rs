//! A raw host over the built cdylib: `fmi-sys`'s libloading bindings of the standard's headers
//! load `libfouling_heat_exchanger.so` (built by cargo next to this test executable, in deps/)
//! and drive call sequences a safe wrapper would not allow: misuse, bad input, FMU states,
//! logging, several instances. The host itself (instances, recording logger) is
//! tests/abi_common/host.rs.

mod abi_common;

use abi_common::host::*;
use fmi_sys::fmi2 as f;
use fouling_heat_exchanger::variables;
use std::ffi::CString;

// ---- the happy path ---------------------------------------------------------------------------

#[test]
fn platform_and_version() {
    // SAFETY: instance-free functions returning static strings.
    unsafe {
        assert_eq!(text(lib().fmi2GetTypesPlatform()), "default");
        assert_eq!(text(lib().fmi2GetVersion()), "2.0");
    }
}

#[test]
fn a_simulation_runs_from_instantiation_to_free() {
    let fmu = Fmu::new("plant");
    let inputs = [
        vr("gas_velocity"),
        vr("gas_temperature"),
        vr("dust_concentration"),
    ];
    assert_eq!(fmu.set_real(&inputs, &[4.0, 363.15, 160e-6]), OK);
    fmu.initialize(100.0);
    let before = fmu.get_real(&[vr("deposited_mass"), vr("recovered_heat")]);
    assert_eq!(before[0], 0.0);
    assert!(before[1] > 0.0, "{before:?}");
    for i in 0..10 {
        let status = fmu.do_step(100.0 + f64::from(i) * 60.0, 60.0);
        assert_eq!(status, OK, "{:?}", fmu.messages());
    }
    let after = fmu.get_real(&[vr("deposited_mass"), vr("recovered_energy")]);
    assert!(after[0] > 0.0 && after[1] > 0.0, "{after:?}");
    let mut time = f64::NAN;
    // SAFETY: live instance, valid out pointers.
    unsafe {
        let kind = f::fmi2StatusKind_fmi2LastSuccessfulTime;
        assert_eq!(lib().fmi2GetRealStatus(fmu.c, kind, &mut time), OK);
        assert_eq!(time, 700.0);
        assert_eq!(lib().fmi2Terminate(fmu.c), OK);
    }
    assert_eq!(fmu.get_real(&[vr("deposited_mass")])[0], after[0]);
}

#[test]
fn integer_and_boolean_paths_work() {
    let fmu = Fmu::new("ints");
    let refs = [vr("fin_type"), vr("tube_rows")];
    // SAFETY: live instance; arrays of length 2 or 0.
    unsafe {
        assert_eq!(
            lib().fmi2SetInteger(fmu.c, refs.as_ptr(), 2, [2, 6].as_ptr()),
            OK
        );
        fmu.initialize(0.0);
        let mut values = [0; 2];
        assert_eq!(
            lib().fmi2GetInteger(fmu.c, refs.as_ptr(), 2, values.as_mut_ptr()),
            OK
        );
        assert_eq!(values, [2, 6]);
        let mut flags = [0; 1];
        let status = lib().fmi2GetBoolean(fmu.c, refs.as_ptr(), 1, flags.as_mut_ptr());
        assert_eq!(status, ERROR, "fin_type is an Integer");
        assert_eq!(
            lib().fmi2GetBoolean(fmu.c, std::ptr::null(), 0, std::ptr::null_mut()),
            OK
        );
        assert_eq!(
            lib().fmi2SetString(fmu.c, std::ptr::null(), 0, std::ptr::null()),
            OK
        );
        let mut s: f::fmi2String = std::ptr::null();
        assert_eq!(lib().fmi2GetString(fmu.c, refs.as_ptr(), 1, &mut s), ERROR);
    }
    fmu.assert_last_error(&["fin_type", "not a String"]);
}

// ---- instantiation --------------------------------------------------------------------------

#[test]
fn wrong_guid_gives_null_with_the_reason() {
    let log = instantiate("x", CO_SIMULATION, "{00000000-0000-0000-0000-000000000000}")
        .err()
        .expect("NULL");
    assert!(
        log[0].printed.contains("does not match this FMU's GUID"),
        "{log:?}"
    );
    assert_eq!(log[0].status, ERROR);
    assert_eq!(log[0].instance, "x");
}

#[test]
fn model_exchange_and_empty_name_give_null() {
    let log = instantiate("x", f::fmi2Type_fmi2ModelExchange, &variables::guid())
        .err()
        .expect("NULL");
    assert!(log[0].printed.contains("co-simulation only"), "{log:?}");
    let log = instantiate("", CO_SIMULATION, &variables::guid())
        .err()
        .expect("NULL");
    assert!(log[0].printed.contains("instanceName"), "{log:?}");
}

#[test]
fn missing_callbacks_or_logger_give_null() {
    let guid = CString::new(variables::guid()).unwrap();
    let no_logger = no_logger();
    // SAFETY: valid strings; NULL or valid callbacks.
    unsafe {
        let c = lib().fmi2Instantiate(
            c"a".as_ptr(),
            CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            std::ptr::null(),
            0,
            0,
        );
        assert!(c.is_null());
        let c = lib().fmi2Instantiate(
            c"a".as_ptr(),
            CO_SIMULATION,
            guid.as_ptr(),
            std::ptr::null(),
            &no_logger,
            0,
            0,
        );
        assert!(c.is_null());
    }
}

#[test]
fn null_component_is_an_error_not_a_crash() {
    let null = std::ptr::null_mut();
    // SAFETY: NULL is what is being tested; the FMU must not dereference it.
    unsafe {
        assert_eq!(lib().fmi2DoStep(null, 0.0, 1.0, 0), ERROR);
        assert_eq!(lib().fmi2Terminate(null), ERROR);
        lib().fmi2FreeInstance(null);
    }
}

// ---- call sequence --------------------------------------------------------------------------

#[test]
fn do_step_before_initialization_is_an_error() {
    let fmu = Fmu::new("early");
    assert_eq!(fmu.do_step(0.0, 1.0), ERROR);
    fmu.assert_last_error(&["fmi2DoStep: illegal call sequence", "Instantiated"]);
    fmu.initialize(0.0);
    assert_eq!(fmu.do_step(0.0, 1.0), OK, "still usable");
}

#[test]
fn terminated_instance_refuses_steps_and_sets_but_resets() {
    let fmu = Fmu::initialized("end", 0.0);
    assert_eq!(fmu.do_step(0.0, 10.0), OK);
    // SAFETY: live instance.
    unsafe { assert_eq!(lib().fmi2Terminate(fmu.c), OK) };
    assert_eq!(fmu.do_step(10.0, 10.0), ERROR);
    assert_eq!(fmu.set_real(&[vr("gas_velocity")], &[1.0]), ERROR);
    // SAFETY: live instance.
    unsafe { assert_eq!(lib().fmi2Reset(fmu.c), OK) };
    fmu.initialize(0.0);
    assert_eq!(fmu.get_real(&[vr("deposited_mass")]), [0.0]);
}

#[test]
fn fixed_parameters_and_outputs_cannot_be_set_after_initialization() {
    let fmu = Fmu::initialized("fixed", 0.0);
    assert_eq!(fmu.set_real(&[vr("fin_pitch")], &[0.01]), ERROR);
    fmu.assert_last_error(&["fin_pitch", "fixed parameter"]);
    assert_eq!(fmu.set_real(&[vr("deposited_mass")], &[1.0]), ERROR);
    fmu.assert_last_error(&["deposited_mass", "output"]);
    assert_eq!(
        fmu.set_real(&[vr("gas_velocity")], &[2.0]),
        OK,
        "inputs can"
    );
}

#[test]
fn failed_initialization_is_an_error_state_with_the_reason() {
    let fmu = Fmu::new("inconsistent");
    assert_eq!(fmu.set_real(&[vr("particle_size_min")], &[5e-4]), OK);
    // SAFETY: live instance.
    unsafe {
        assert_eq!(lib().fmi2EnterInitializationMode(fmu.c), OK);
        assert_eq!(lib().fmi2ExitInitializationMode(fmu.c), ERROR);
    }
    fmu.assert_last_error(&["particle_size_min", "particle_size_max"]);
    assert_eq!(fmu.do_step(0.0, 1.0), ERROR);
    fmu.assert_last_error(&["illegal call sequence", "Error"]);
    // SAFETY: live instance.
    unsafe { assert_eq!(lib().fmi2Reset(fmu.c), OK) };
    fmu.initialize(0.0);
}

// ---- bad input ------------------------------------------------------------------------------

#[test]
fn non_finite_and_out_of_range_inputs_are_refused_and_the_old_value_kept() {
    let fmu = Fmu::initialized("inputs", 0.0);
    let velocity = vr("gas_velocity");
    assert_eq!(fmu.set_real(&[velocity], &[5.0]), OK);
    let expected = fmu.get_real(&output_refs());
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY, -0.5, 30.5] {
        assert_eq!(fmu.set_real(&[velocity], &[bad]), ERROR, "{bad}");
        fmu.assert_last_error(&[
            "gas_velocity",
            &format!("{bad}"),
            "[0, 30]",
            "keeps its value 5",
        ]);
        assert_eq!(fmu.get_real(&[velocity]), [5.0]);
    }
    assert_eq!(fmu.get_real(&output_refs()), expected, "outputs unchanged");
    assert_eq!(fmu.do_step(0.0, 1.0), OK, "instance still usable");
}

#[test]
fn a_refused_set_writes_none_of_its_values() {
    let fmu = Fmu::initialized("atomic", 0.0);
    let refs = [vr("gas_velocity"), vr("gas_temperature")];
    let before = fmu.get_real(&refs);
    assert_eq!(fmu.set_real(&refs, &[7.0, 1000.0]), ERROR);
    assert_eq!(fmu.get_real(&refs), before);
}

#[test]
fn unknown_references_wrong_types_and_null_arrays_are_errors() {
    let fmu = Fmu::initialized("refs", 0.0);
    assert_eq!(fmu.set_real(&[12345], &[1.0]), ERROR);
    fmu.assert_last_error(&["unknown value reference 12345"]);
    assert_eq!(fmu.try_get_real(&[12345]).0, ERROR);
    assert_eq!(fmu.try_get_real(&[vr("fidelity")]).0, ERROR);
    fmu.assert_last_error(&["fidelity", "Integer, not a Real"]);
    let refs = [vr("gas_velocity")];
    // SAFETY: live instance; NULL arrays with n > 0 are what is being tested.
    unsafe {
        assert_eq!(
            lib().fmi2SetReal(fmu.c, std::ptr::null(), 1, [1.0].as_ptr()),
            ERROR
        );
        fmu.assert_last_error(&["vr[] is NULL"]);
        assert_eq!(
            lib().fmi2SetReal(fmu.c, refs.as_ptr(), 1, std::ptr::null()),
            ERROR
        );
        assert_eq!(
            lib().fmi2GetReal(fmu.c, refs.as_ptr(), 1, std::ptr::null_mut()),
            ERROR
        );
        fmu.assert_last_error(&["value[] is NULL"]);
        assert_eq!(
            lib().fmi2SetReal(fmu.c, std::ptr::null(), 0, std::ptr::null()),
            OK
        );
    }
    assert_eq!(fmu.do_step(0.0, 1.0), OK);
}

#[test]
fn communication_point_must_match_and_step_must_be_positive() {
    let fmu = Fmu::initialized("time", 10.0);
    assert_eq!(fmu.do_step(0.0, 1.0), ERROR);
    fmu.assert_last_error(&["communication point 0 s does not match the FMU time 10 s"]);
    for h in [0.0, -1.0, f64::NAN, f64::INFINITY] {
        assert_eq!(fmu.do_step(10.0, h), ERROR, "{h}");
        fmu.assert_last_error(&["communicationStepSize"]);
    }
    assert_eq!(fmu.do_step(10.0 + 1e-12, 1.0), OK, "rounding is tolerated");
    assert_eq!(fmu.do_step(11.0, 0.5), OK);
}

#[test]
fn steps_stop_at_the_stop_time() {
    let fmu = Fmu::new("stop");
    // SAFETY: live instance.
    unsafe {
        assert_eq!(lib().fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 1, 100.0), OK);
        assert_eq!(lib().fmi2EnterInitializationMode(fmu.c), OK);
        assert_eq!(lib().fmi2ExitInitializationMode(fmu.c), OK);
    }
    assert_eq!(fmu.do_step(0.0, 100.0), OK);
    assert_eq!(fmu.do_step(100.0, 1.0), ERROR);
    fmu.assert_last_error(&["passes the stop time 100 s"]);
}

// ---- several instances ----------------------------------------------------------------------

#[test]
fn two_instances_are_independent() {
    let a = Fmu::initialized("a", 0.0);
    let b = Fmu::initialized("b", 0.0);
    assert_eq!(a.set_real(&[vr("gas_velocity")], &[8.0]), OK);
    let b_alone = Fmu::initialized("b_alone", 0.0);
    let from_b = b.trajectory(0.0, 30.0, 20);
    let from_a = a.trajectory(0.0, 30.0, 20);
    assert_ne!(from_a, from_b);
    assert_eq!(from_b, b_alone.trajectory(0.0, 30.0, 20));
    assert_eq!(b.set_real(&[vr("gas_velocity")], &[f64::NAN]), ERROR);
    assert!(
        a.messages().iter().all(|m| m.status != ERROR),
        "b's error went to b's log"
    );
    drop(a);
    assert_eq!(b.do_step(600.0, 30.0), OK);
}

#[test]
fn instances_in_several_threads_at_once_give_the_sequential_results() {
    let reference = Fmu::initialized("reference", 0.0).trajectory(0.0, 10.0, 50);
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..4)
            .map(|i| {
                let fmu = Fmu::initialized(&format!("thread{i}"), 0.0);
                scope.spawn(move || fmu.trajectory(0.0, 10.0, 50))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for result in results {
        assert_eq!(result, reference);
    }
}

// ---- FMU states -----------------------------------------------------------------------------

#[test]
fn get_and_set_state_continue_bit_for_bit() {
    let fmu = Fmu::initialized("states", 0.0);
    fmu.trajectory(0.0, 60.0, 5);
    let state = fmu.get_state();
    let first = fmu.trajectory(300.0, 60.0, 10);
    assert_eq!(fmu.set_state(state), OK);
    assert_eq!(fmu.trajectory(300.0, 60.0, 10), first);
    let other = Fmu::new("other");
    assert_eq!(other.set_state(state), OK);
    assert_eq!(
        other.trajectory(300.0, 60.0, 10),
        first,
        "into another instance"
    );
    fmu.free_state(state);
}

#[test]
fn get_state_reuses_a_given_state() {
    let fmu = Fmu::initialized("reuse", 0.0);
    let mut state = fmu.get_state();
    let first = state;
    assert_eq!(fmu.do_step(0.0, 1.0), OK);
    // SAFETY: live instance; `state` is this FMU's.
    unsafe { assert_eq!(lib().fmi2GetFMUstate(fmu.c, &mut state), OK) };
    assert_eq!(state, first);
    fmu.free_state(state);
}

#[test]
fn serialized_state_continues_bit_for_bit_in_a_fresh_instance() {
    let fmu = Fmu::initialized("serialize", 0.0);
    assert_eq!(fmu.set_real(&[vr("dust_concentration")], &[170e-6]), OK);
    fmu.trajectory(0.0, 120.0, 5);
    let state = fmu.get_state();
    let bytes = fmu.serialize(state);
    assert_eq!(&bytes[..8], b"FHXSTATE");
    let expected = fmu.trajectory(600.0, 120.0, 10);
    let fresh = Fmu::new("fresh");
    let (status, restored) = fresh.deserialize(&bytes);
    assert_eq!(status, OK, "{:?}", fresh.messages());
    assert_eq!(fresh.set_state(restored), OK);
    assert_eq!(fresh.trajectory(600.0, 120.0, 10), expected);
    assert_eq!(fresh.serialize(restored), bytes);
    fresh.free_state(restored);
    fmu.free_state(state);
}

#[test]
fn damaged_state_bytes_are_rejected_with_the_reason() {
    let fmu = Fmu::initialized("damaged", 0.0);
    fmu.trajectory(0.0, 60.0, 3);
    let state = fmu.get_state();
    let good = fmu.serialize(state);
    let flipped = |at: usize| {
        let mut b = good.clone();
        b[at] ^= 0x01;
        b
    };
    let cases: Vec<(Vec<u8>, &str)> = vec![
        (good[..good.len() - 1].to_vec(), "payload but"),
        (good[..20].to_vec(), "too few"),
        (Vec::new(), "too few"),
        (flipped(0), "magic"),
        (flipped(8), "version"),
        (flipped(10), "another GUID"),
        (flipped(good.len() - 1), "checksum"),
        ([good.as_slice(), &[0]].concat(), "payload but"),
    ];
    for (bytes, reason) in cases {
        let (status, restored) = fmu.deserialize(&bytes);
        assert_eq!(status, ERROR, "{reason}");
        assert!(restored.is_null());
        fmu.assert_last_error(&["fmi2DeSerializeFMUstate: state rejected", reason]);
    }
    assert_eq!(fmu.do_step(180.0, 60.0), OK, "instance unharmed");
    fmu.free_state(state);
}

#[test]
fn serialize_checks_its_buffer() {
    let fmu = Fmu::initialized("buffer", 0.0);
    let state = fmu.get_state();
    let size = fmu.serialize(state).len();
    let mut small = vec![0u8; size - 1];
    // SAFETY: live instance; the buffers are as long as said, or NULL on purpose.
    unsafe {
        let status = lib().fmi2SerializeFMUstate(fmu.c, state, small.as_mut_ptr().cast(), size - 1);
        assert_eq!(status, ERROR);
        fmu.assert_last_error(&["fmi2SerializedFMUstateSize gives"]);
        let status = lib().fmi2SerializeFMUstate(fmu.c, state, std::ptr::null_mut(), size);
        assert_eq!(status, ERROR);
        assert_eq!(lib().fmi2SetFMUstate(fmu.c, std::ptr::null_mut()), ERROR);
        fmu.assert_last_error(&["FMUstate is NULL"]);
    }
    fmu.free_state(state);
}

// ---- logging and status ---------------------------------------------------------------------

#[test]
fn logger_gets_the_environment_and_escaped_percent() {
    let fmu = Fmu::initialized("log%s", 0.0);
    let category = c"log%d%%s";
    // SAFETY: live instance; one valid string.
    let status = unsafe { lib().fmi2SetDebugLogging(fmu.c, 1, 1, &category.as_ptr()) };
    assert_eq!(status, ERROR);
    let entry = fmu.last();
    assert_eq!(entry.environment, &*fmu.log as *const Log as usize);
    assert_eq!(entry.instance, "log%s");
    assert!(entry.message.contains("\"log%%d%%%%s\""), "{entry:?}");
    assert!(
        entry.printed.contains("unknown log category \"log%d%%s\""),
        "{entry:?}"
    );
}

#[test]
fn logging_on_at_instantiation_reports_events_with_the_resource_location() {
    let fmu = instantiate_logging("verbose", CO_SIMULATION, &variables::guid(), true).unwrap();
    let entry = fmu.last();
    assert_eq!((entry.status, entry.category.as_str()), (OK, "logEvents"));
    assert_eq!(
        entry.printed,
        "fmi2Instantiate: instantiated, resource location file:///tmp/fouling%20resources/"
    );
}

#[test]
fn debug_logging_switches_events_but_errors_always_reach_the_host() {
    let fmu = Fmu::new("events");
    fmu.initialize(0.0);
    assert!(fmu.messages().is_empty(), "no events without debug logging");
    assert_eq!(fmu.do_step(5.0, 1.0), ERROR);
    assert_eq!(fmu.messages().len(), 1, "errors always");
    let names = [c"logEvents".as_ptr()];
    // SAFETY: live instance; arrays as long as said.
    unsafe {
        assert_eq!(lib().fmi2SetDebugLogging(fmu.c, 1, 1, names.as_ptr()), OK);
        assert_eq!(lib().fmi2Terminate(fmu.c), OK);
    }
    let entry = fmu.last();
    assert_eq!((entry.status, entry.category.as_str()), (OK, "logEvents"));
    assert!(
        entry.printed.starts_with("fmi2Terminate: terminated"),
        "{entry:?}"
    );
    // SAFETY: as above; n = 0 means all categories.
    unsafe { assert_eq!(lib().fmi2SetDebugLogging(fmu.c, 0, 0, std::ptr::null()), OK) };
    let count = fmu.messages().len();
    // SAFETY: live instance.
    unsafe { assert_eq!(lib().fmi2Reset(fmu.c), OK) };
    assert_eq!(fmu.messages().len(), count, "events off again");
}

#[test]
fn status_queries_answer_what_the_standard_allows() {
    let fmu = Fmu::initialized("status", 0.0);
    assert_eq!(fmu.do_step(0.0, 2.5), OK);
    let (mut status, mut flag, mut int) = (99, 99, 99);
    let mut string: f::fmi2String = std::ptr::null();
    // SAFETY: live instance; valid out pointers.
    unsafe {
        assert_eq!(
            lib().fmi2GetStatus(fmu.c, f::fmi2StatusKind_fmi2DoStepStatus, &mut status),
            OK
        );
        assert_eq!(status, OK);
        assert_eq!(
            lib().fmi2GetBooleanStatus(fmu.c, f::fmi2StatusKind_fmi2Terminated, &mut flag),
            OK
        );
        assert_eq!(flag, 0);
        let kind = f::fmi2StatusKind_fmi2LastSuccessfulTime;
        assert_eq!(lib().fmi2GetIntegerStatus(fmu.c, kind, &mut int), DISCARD);
        let kind = f::fmi2StatusKind_fmi2PendingStatus;
        assert_eq!(lib().fmi2GetStringStatus(fmu.c, kind, &mut string), DISCARD);
        assert!(fmu
            .last()
            .printed
            .contains("canRunAsynchronuously is false"));
        assert_eq!(lib().fmi2GetRealStatus(fmu.c, 17, &mut 0.0), ERROR);
        let kind = f::fmi2StatusKind_fmi2DoStepStatus;
        assert_eq!(
            lib().fmi2GetStatus(fmu.c, kind, std::ptr::null_mut()),
            ERROR
        );
    }
}

#[test]
fn unsupported_capabilities_name_their_flag() {
    let fmu = Fmu::initialized("caps", 0.0);
    let refs = [vr("recovered_heat")];
    let mut out = [0.0];
    // SAFETY: live instance; arrays as long as said (the FMU reads none of them).
    unsafe {
        let status = lib().fmi2GetDirectionalDerivative(
            fmu.c,
            refs.as_ptr(),
            1,
            refs.as_ptr(),
            1,
            [1.0].as_ptr(),
            out.as_mut_ptr(),
        );
        assert_eq!(status, ERROR);
        fmu.assert_last_error(&[
            "fmi2GetDirectionalDerivative",
            "providesDirectionalDerivative is false",
        ]);
        let status = lib().fmi2SetRealInputDerivatives(
            fmu.c,
            refs.as_ptr(),
            1,
            [1].as_ptr(),
            [0.0].as_ptr(),
        );
        assert_eq!(status, ERROR);
        fmu.assert_last_error(&["canInterpolateInputs is false"]);
        let status = lib().fmi2GetRealOutputDerivatives(
            fmu.c,
            refs.as_ptr(),
            1,
            [1].as_ptr(),
            out.as_mut_ptr(),
        );
        assert_eq!(status, ERROR);
        fmu.assert_last_error(&["maxOutputDerivativeOrder is 0"]);
        assert_eq!(lib().fmi2CancelStep(fmu.c), ERROR);
        fmu.assert_last_error(&["canRunAsynchronuously is false"]);
        assert_eq!(lib().fmi2EnterEventMode(fmu.c), ERROR);
        fmu.assert_last_error(&["fmi2EnterEventMode", "<ModelExchange>"]);
        assert_eq!(lib().fmi2SetTime(fmu.c, 1.0), ERROR);
        let mut info = f::fmi2EventInfo::default();
        assert_eq!(lib().fmi2NewDiscreteStates(fmu.c, &mut info), ERROR);
        assert_eq!(lib().fmi2GetDerivatives(fmu.c, out.as_mut_ptr(), 1), ERROR);
    }
    assert_eq!(fmu.do_step(0.0, 1.0), OK, "refusals change nothing");
}
