//! FMU states at every fidelity level through the raw host (tests/abi_common/host.rs): get/set
//! and serialize/deserialize continue bit for bit, in the same instance and in a fresh one, from
//! every call state; every truncation and every single-byte change of a level-0 state, a wrong
//! format version and another FMU's GUID are rejected with fmi2Error and leave the instance
//! usable. (tests/abi_host.rs has the level-0 basics: reuse of a state, buffer checks.)

mod abi_common;

use abi_common::host::*;
use fmi_sys::fmi2 as f;
use fouling_heat_exchanger::variables::{fnv1a64, guid};

/// Output bits after each of `n` steps of 60 s from `t`, with the gas velocity changed halfway
/// (so inputs set after a restore count too).
fn continuation(fmu: &Fmu, t: f64, n: u32) -> Vec<Vec<u64>> {
    let mut rows = fmu.trajectory(t, 60.0, n / 2);
    assert_eq!(fmu.set_real(&[vr("gas_velocity")], &[4.5]), OK);
    let t = t + 60.0 * f64::from(n / 2);
    rows.extend(fmu.trajectory(t, 60.0, n - n / 2));
    rows
}

/// At `fidelity`: a stepped instance, its state, and the continuation from it, then the same
/// continuation after restoring the state in the instance, after a serialize/deserialize round
/// trip in the instance, and in a fresh instance (at fidelity 0) from the bytes alone.
fn continues_bit_for_bit(fidelity: i32, steps: u32) {
    let fmu = Fmu::at_fidelity(&format!("level{fidelity}"), fidelity);
    assert_eq!(fmu.set_real(&[vr("dust_concentration")], &[180e-6]), OK);
    fmu.trajectory(0.0, 60.0, 3);
    let state = fmu.get_state();
    let bytes = fmu.serialize(state);
    let expected = continuation(&fmu, 180.0, steps);

    assert_eq!(fmu.set_state(state), OK);
    assert_eq!(continuation(&fmu, 180.0, steps), expected, "get/set");

    let restored = fmu.restore(&bytes);
    assert_eq!(
        continuation(&fmu, 180.0, steps),
        expected,
        "serialize/deserialize"
    );

    let fresh = Fmu::new("fresh");
    let in_fresh = fresh.restore(&bytes);
    assert_eq!(
        continuation(&fresh, 180.0, steps),
        expected,
        "fresh instance"
    );
    assert_eq!(fresh.serialize(in_fresh), bytes, "same bytes again");
    fresh.free_state(in_fresh);
    fmu.free_state(restored);
    fmu.free_state(state);
}

#[test]
fn level_0_continues_bit_for_bit() {
    continues_bit_for_bit(0, 20);
}

#[test]
fn level_1_continues_bit_for_bit() {
    continues_bit_for_bit(1, 10);
}

/// Level 2 holds its trajectory tables in the state (about 0.5 MB); one initialization only.
#[test]
fn level_2_continues_bit_for_bit() {
    continues_bit_for_bit(2, 4);
}

#[test]
fn level_2_state_is_large_but_bounded() {
    let fmu = Fmu::at_fidelity("size", 2);
    let state = fmu.get_state();
    let size = fmu.serialize(state).len();
    assert!((10_000..8_000_000).contains(&size), "{size} bytes");
    fmu.free_state(state);
}

/// A state taken before initialization, in initialization mode, after termination and after
/// a refused step restores that call state: the next calls are the ones legal there.
#[test]
fn states_of_every_call_state_restore_their_call_state() {
    let fmu = Fmu::new("phases");
    assert_eq!(fmu.set_real(&[vr("gas_velocity")], &[6.0]), OK);
    let instantiated = fmu.get_state();
    // SAFETY: live instance (for every unsafe call below).
    unsafe {
        assert_eq!(lib().fmi2SetupExperiment(fmu.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib().fmi2EnterInitializationMode(fmu.c), OK);
    }
    let init_mode = fmu.get_state();
    // SAFETY: as above.
    unsafe { assert_eq!(lib().fmi2ExitInitializationMode(fmu.c), OK) };
    let expected = fmu.trajectory(0.0, 60.0, 5);
    // SAFETY: as above.
    unsafe { assert_eq!(lib().fmi2Terminate(fmu.c), OK) };
    let terminated = fmu.get_state();

    let fresh = Fmu::new("phases_fresh");
    for (state, name) in [(instantiated, "instantiated"), (init_mode, "init mode")] {
        let (status, copy) = fresh.deserialize(&fmu.serialize(state));
        assert_eq!(status, OK, "{name}");
        assert_eq!(fresh.set_state(copy), OK, "{name}");
        // SAFETY: live instance.
        unsafe {
            if name == "instantiated" {
                assert_eq!(lib().fmi2SetupExperiment(fresh.c, 0, 0.0, 0.0, 0, 0.0), OK);
                assert_eq!(lib().fmi2EnterInitializationMode(fresh.c), OK);
            } else {
                assert_eq!(
                    lib().fmi2SetupExperiment(fresh.c, 0, 0.0, 0.0, 0, 0.0),
                    ERROR
                );
            }
            assert_eq!(lib().fmi2ExitInitializationMode(fresh.c), OK, "{name}");
        }
        assert_eq!(fresh.trajectory(0.0, 60.0, 5), expected, "{name}");
        fresh.free_state(copy);
    }
    assert_eq!(fresh.set_state(terminated), OK);
    assert_eq!(fresh.do_step(300.0, 60.0), ERROR, "terminated");
    fresh.assert_last_error(&["illegal call sequence", "Terminated"]);
    assert_eq!(fresh.get_real(&output_refs()), fmu.get_real(&output_refs()));
    for state in [instantiated, init_mode, terminated] {
        fmu.free_state(state);
    }
}

/// The serialized level-0 state after a few steps.
fn small_state() -> (Fmu, Vec<u8>) {
    let fmu = Fmu::initialized("damage", 0.0);
    fmu.trajectory(0.0, 60.0, 3);
    let state = fmu.get_state();
    let bytes = fmu.serialize(state);
    fmu.free_state(state);
    (fmu, bytes)
}

/// Deserializing `bytes` fails with fmi2Error, no state, and a logged reason.
fn rejected(fmu: &Fmu, bytes: &[u8], what: &str) {
    let (status, state) = fmu.deserialize(bytes);
    assert_eq!(status, ERROR, "{what}");
    assert!(state.is_null(), "{what}");
    fmu.assert_last_error(&["fmi2DeSerializeFMUstate: state rejected"]);
}

#[test]
fn every_single_byte_change_of_a_small_state_is_rejected() {
    let (fmu, good) = small_state();
    assert!(good.len() < 20_000, "{} bytes: a small state", good.len());
    for at in 0..good.len() {
        for mask in [0x01u8, 0x80, 0xff] {
            let mut bytes = good.clone();
            bytes[at] ^= mask;
            rejected(&fmu, &bytes, &format!("byte {at} ^ {mask:#x}"));
        }
    }
    assert_eq!(fmu.do_step(180.0, 60.0), OK, "instance unharmed");
}

#[test]
fn every_truncation_and_extension_of_a_small_state_is_rejected() {
    let (fmu, good) = small_state();
    for len in 0..good.len() {
        rejected(&fmu, &good[..len], &format!("first {len} bytes"));
    }
    for extra in [&[0u8][..], &[0; 7], b"FHXSTATE"] {
        rejected(&fmu, &[good.as_slice(), extra].concat(), "extended");
    }
    rejected(&fmu, &[good.as_slice(), &good].concat(), "twice");
    assert_eq!(fmu.do_step(180.0, 60.0), OK, "instance unharmed");
}

/// Bytes with `version` and the GUID hash of `guid`, everything else (length, checksum, payload)
/// intact: only the header field under test is wrong.
fn with_header(good: &[u8], version: u16, guid: &str) -> Vec<u8> {
    let mut bytes = good.to_vec();
    bytes[8..10].copy_from_slice(&version.to_le_bytes());
    let hash = fnv1a64(0xcbf2_9ce4_8422_2325, guid.as_bytes());
    bytes[10..18].copy_from_slice(&hash.to_le_bytes());
    bytes
}

#[test]
fn other_format_versions_and_other_guids_are_rejected_with_the_reason() {
    let (fmu, good) = small_state();
    let version = u16::from_le_bytes([good[8], good[9]]);
    assert_eq!(
        with_header(&good, version, &guid()),
        good,
        "the header layout is understood"
    );
    for other in [0, version + 1, u16::MAX] {
        rejected(&fmu, &with_header(&good, other, &guid()), "version");
        fmu.assert_last_error(&["state format version"]);
    }
    let other_guid = "{00000000-0000-0000-0000-000000000000}";
    rejected(&fmu, &with_header(&good, version, other_guid), "GUID");
    fmu.assert_last_error(&["another GUID"]);
    let mut magic = good.clone();
    magic[..8].copy_from_slice(b"FHXSTATF");
    rejected(&fmu, &magic, "magic");
    fmu.assert_last_error(&["magic"]);
}

#[test]
fn null_and_zero_length_buffers_are_rejected() {
    let fmu = Fmu::initialized("null", 0.0);
    let mut state: f::fmi2FMUstate = std::ptr::null_mut();
    // SAFETY: live instance; NULL buffers and out pointers on purpose.
    unsafe {
        let status = lib().fmi2DeSerializeFMUstate(fmu.c, std::ptr::null(), 100, &mut state);
        assert_eq!(status, ERROR);
        fmu.assert_last_error(&["serializedState is NULL"]);
        let status = lib().fmi2DeSerializeFMUstate(fmu.c, std::ptr::null(), 0, &mut state);
        assert_eq!(status, ERROR);
        fmu.assert_last_error(&["too few"]);
        let bytes = [0u8; 64];
        let status =
            lib().fmi2DeSerializeFMUstate(fmu.c, bytes.as_ptr().cast(), 64, std::ptr::null_mut());
        assert_eq!(status, ERROR);
        fmu.assert_last_error(&["FMUstate is NULL"]);
        let mut size = 0;
        let status = lib().fmi2SerializedFMUstateSize(fmu.c, std::ptr::null_mut(), &mut size);
        assert_eq!(status, ERROR);
    }
    assert!(state.is_null());
}
