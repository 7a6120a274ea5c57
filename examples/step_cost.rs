//! Level 0's cost per step through the Rust API, as a process of its own, for whole-process
//! timers and instruction counters (docs/fidelity.md "Cost of a level-0 step"):
//!
//!     cargo build --release --example step_cost
//!     target/release/examples/step_cost held 2000000       # prints ns per step
//!     valgrind --tool=callgrind target/release/examples/step_cost varying 20000
//!
//! `held`: the paper's inputs set again before every step, as hosts do (the model reuses its
//! operating point); `varying`: exhaust velocity and temperature change every step. 60-s steps,
//! defaults otherwise; `settling` as a third argument switches gravity settling on.

use fouling_heat_exchanger::Model;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let varying = match args.get(1).map(String::as_str) {
        Some("held") | None => false,
        Some("varying") => true,
        Some(other) => {
            eprintln!("usage: step_cost held|varying [STEPS] [settling]; not {other:?}");
            std::process::exit(2);
        }
    };
    let steps: usize = args.get(2).and_then(|s| s.parse().ok()).unwrap_or(200_000);
    let mut model = Model::new();
    model.params.gravity_settling = args.get(3).is_some_and(|s| s == "settling");
    model.initialize(0.0).expect("defaults initialize");
    let start = std::time::Instant::now();
    for k in 0..steps {
        if varying {
            let hour = (k % 1440) as f64 / 60.0;
            model.inputs.gas_velocity = 3.0 + 0.5 * (hour * 1.7).sin();
            model.inputs.gas_temperature = 350.0 + 5.0 * (hour * 0.3).sin();
        }
        model.mark_inputs_changed();
        model.step(60.0).expect("a step at these inputs");
    }
    let elapsed = start.elapsed().as_secs_f64();
    println!(
        "{:.0} ns per step over {steps} steps; deposit {:.6e} kg, energy {:.6e} J",
        elapsed * 1e9 / steps as f64,
        model.outputs.deposited_mass,
        model.outputs.recovered_energy
    );
}
