//! N instances stepped at once in N threads (N = 4..8) give bit for bit the outputs of the same
//! instances run one after another, at fidelity 0 and 1 and in one level-2 case. Each instance
//! has its own inputs, so an instance reading another's data would show; a barrier makes the
//! threads step at the same time. (tests/abi_host.rs has the 4-thread level-0 case with equal
//! inputs.)

mod abi_common;

use abi_common::host::*;
use std::sync::Barrier;

/// The inputs of instance `i`: gas velocity and temperature, dust concentration.
fn inputs(i: usize) -> [f64; 3] {
    let i = i as f64;
    [2.0 + 0.5 * i, 343.15 + 5.0 * i, (100.0 + 10.0 * i) * 1e-6]
}

fn input_refs() -> [u32; 3] {
    [
        vr("gas_velocity"),
        vr("gas_temperature"),
        vr("dust_concentration"),
    ]
}

/// Output bits after each step, the inputs of instance `i` changed every 10 steps.
fn run(fmu: &Fmu, i: usize, t0: f64, steps: u32, barrier: Option<&Barrier>) -> Vec<Vec<u64>> {
    let mut rows = Vec::new();
    for block in 0..steps.div_ceil(10) {
        let mut values = inputs(i);
        values[0] += 0.1 * f64::from(block % 3);
        assert_eq!(fmu.set_real(&input_refs(), &values), OK);
        if let Some(barrier) = barrier {
            barrier.wait();
        }
        let t = t0 + 60.0 * f64::from(block * 10);
        rows.extend(fmu.trajectory(t, 60.0, (steps - block * 10).min(10)));
    }
    rows
}

/// `make(i)` gives instance `i` ready to step from `t0`.
fn concurrent_equals_sequential(n: usize, t0: f64, steps: u32, make: impl Fn(usize) -> Fmu + Sync) {
    let sequential: Vec<_> = (0..n).map(|i| run(&make(i), i, t0, steps, None)).collect();
    let barrier = Barrier::new(n);
    let concurrent: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..n)
            .map(|i| {
                let (make, barrier) = (&make, &barrier);
                scope.spawn(move || run(&make(i), i, t0, steps, Some(barrier)))
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for i in 0..n {
        assert_eq!(concurrent[i], sequential[i], "instance {i} of {n}");
    }
    assert_ne!(sequential[0], sequential[1], "the inputs make a difference");
}

#[test]
fn level_0_in_4_to_8_threads() {
    for n in [4, 6, 8] {
        concurrent_equals_sequential(n, 0.0, 60, |i| {
            Fmu::at_fidelity(&format!("level0_{n}_{i}"), 0)
        });
    }
}

#[test]
fn level_1_in_8_threads() {
    concurrent_equals_sequential(8, 0.0, 30, |i| Fmu::at_fidelity(&format!("level1_{i}"), 1));
}

/// Level 2 initializes once; each thread's instance starts from that instance's state bytes.
#[test]
fn level_2_in_4_threads_from_one_initialization() {
    let template = Fmu::at_fidelity("level2", 2);
    let state = template.get_state();
    let bytes = template.serialize(state);
    template.free_state(state);
    concurrent_equals_sequential(4, 0.0, 10, |i| {
        let fmu = Fmu::new(&format!("level2_{i}"));
        let copy = fmu.restore(&bytes);
        fmu.free_state(copy);
        fmu
    });
}
