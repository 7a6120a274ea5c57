//! Memory over many lifecycles, through the raw host (tests/abi_common/host.rs): 10,000
//! instantiate/initialize/step/free cycles (with an FMU state got, serialized and freed in each;
//! one in ten building and freeing a level-0 table of its own) and 2,000 reset/rerun cycles of
//! one instance leave the resident set size where it was after a warm-up. One test in this
//! binary, so no other test allocates meanwhile.
//!
//! Tolerance: [`GROWTH_LIMIT`] = 1 MiB after warm-up. glibc's allocator keeps freed memory in
//! its arenas and may grow them once more when a size class first gets fragmented, which moves
//! RSS by some 100 KiB; a leak of even one level-0 instance (its state alone is some kilobytes)
//! per cycle would add tens of MiB over 10,000 cycles, and 1 MiB over 10,000 cycles is 105 bytes
//! per cycle. `LIFECYCLE_CYCLES` changes the count (e.g. 200 under valgrind).
//!
//! Leak check under valgrind (docs/hosts.md, "Host trust"):
//! `LIFECYCLE_CYCLES=200 valgrind --leak-check=full --errors-for-leak-kinds=definite
//! --error-exitcode=1 target/debug/deps/abi_lifecycle-<hash> --test-threads=1` (`cargo test
//! --test abi_lifecycle --no-run` names the binary). Under valgrind the RSS bounds are not
//! checked (memcheck's quarantine of freed blocks grows RSS); its leak summary is the check.

mod abi_common;

use abi_common::host::*;

const GROWTH_LIMIT: u64 = 1 << 20;

fn cycles() -> u32 {
    std::env::var("LIFECYCLE_CYCLES").map_or(10_000, |v| v.parse().expect("a number"))
}

/// Resident set size, bytes (second field of /proc/self/statm, in pages of 4 KiB).
fn rss() -> u64 {
    let statm = std::fs::read_to_string("/proc/self/statm").expect("/proc/self/statm");
    let pages: u64 = statm.split_whitespace().nth(1).unwrap().parse().unwrap();
    pages * 4096
}

/// One instance from instantiation to free: inputs, initialization, steps, an FMU state got,
/// serialized, deserialized and freed, an error logged, termination. Every tenth with parameters
/// of its own, so that it builds level 0's table and frees it with the instance; the others share
/// the table of the test's long-lived instance (as ensemble members do), which saves 10 ms each.
fn lifecycle(i: u32) {
    let fmu = Fmu::new(&format!("cycle{i}"));
    if i % 10 == 0 {
        let density = 100.0 + f64::from(i % 1000);
        assert_eq!(fmu.set_real(&[vr("deposit_density")], &[density]), OK);
    }
    assert_eq!(
        fmu.set_real(&[vr("gas_velocity")], &[3.0 + f64::from(i % 7)]),
        OK
    );
    fmu.initialize(0.0);
    fmu.trajectory(0.0, 60.0, 3);
    let state = fmu.get_state();
    let bytes = fmu.serialize(state);
    let (status, copy) = fmu.deserialize(&bytes);
    assert_eq!(status, OK);
    fmu.free_state(copy);
    fmu.free_state(state);
    assert_eq!(fmu.do_step(0.0, 60.0), ERROR, "wrong time: logged");
    // SAFETY: live instance.
    unsafe { assert_eq!(lib().fmi2Terminate(fmu.c), OK) };
}

/// Reset and run again, with a state kept across the reset.
fn rerun(fmu: &Fmu, i: u32) -> Vec<f64> {
    // SAFETY: live instance.
    unsafe { assert_eq!(lib().fmi2Reset(fmu.c), OK) };
    assert_eq!(fmu.set_real(&[vr("dust_concentration")], &[150e-6]), OK);
    fmu.initialize(0.0);
    fmu.trajectory(0.0, 120.0, 2 + i % 3);
    let state = fmu.get_state();
    assert_eq!(fmu.set_state(state), OK);
    fmu.free_state(state);
    fmu.get_real(&[vr("deposited_mass")])
}

/// Whether valgrind runs this process (it preloads its vgpreload_*.so).
fn under_valgrind() -> bool {
    std::env::var("LD_PRELOAD").is_ok_and(|p| p.contains("vgpreload"))
}

fn mib(bytes: u64) -> f64 {
    bytes as f64 / f64::from(1 << 20)
}

#[test]
fn many_lifecycles_and_reruns_do_not_grow_memory() {
    let n = cycles();
    // Holds the table the cycles at the default parameters share.
    let _shared = Fmu::initialized("shared table", 0.0);
    for i in 0..n / 10 {
        lifecycle(i);
    }
    let before = rss();
    for i in 0..n {
        lifecycle(i);
    }
    let after_cycles = rss();

    let fmu = Fmu::new("rerun");
    let first = rerun(&fmu, 0);
    for i in 0..n / 50 {
        rerun(&fmu, i);
    }
    let after_warm_reruns = rss();
    for i in 0..n / 5 {
        rerun(&fmu, i);
    }
    assert_eq!(rerun(&fmu, 0), first, "a rerun is the first run again");
    let after_reruns = rss();
    eprintln!(
        "abi_lifecycle: RSS {:.2} MiB after warm-up, {:.2} MiB after {n} lifecycles \
         ({:+} KiB), {:.2} MiB after {} reruns ({:+} KiB)",
        mib(before),
        mib(after_cycles),
        (after_cycles as i64 - before as i64) / 1024,
        mib(after_reruns),
        n / 5,
        (after_reruns as i64 - after_warm_reruns as i64) / 1024,
    );
    if under_valgrind() {
        // Memcheck keeps freed blocks in quarantine (--freelist-vol) and pads every block: RSS
        // says nothing there; its leak summary does.
        return;
    }
    assert!(
        after_cycles <= before + GROWTH_LIMIT,
        "{n} lifecycles grew RSS from {before} to {after_cycles} bytes"
    );
    assert!(
        after_reruns <= after_warm_reruns + GROWTH_LIMIT,
        "reruns grew RSS from {after_warm_reruns} to {after_reruns} bytes"
    );
}
