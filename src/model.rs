//! The one model type: parameters, inputs, state and outputs, and the step that advances them.
//!
//! Host-free: nothing here knows about FMI. The FMI layer reads and writes fields only through the
//! variable table (`crate::variables`) and calls the methods below.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Parameters (fixed after initialization). Defaults come from the variable table's start values.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub fidelity: i32,
    pub fin_type: i32,
    pub tube_rows: i32,
    pub tubes_per_row: i32,
    pub particle_density: f64,
    pub particle_modulus: f64,
    pub particle_poisson_ratio: f64,
    pub wall_modulus: f64,
    pub wall_poisson_ratio: f64,
    pub friction_coefficient: f64,
    pub damping_factor: f64,
    pub approach_adhesion_energy: f64,
    pub separation_adhesion_energy: f64,
    pub shape_exponent: f64,
    pub contact_time_coefficient: f64,
    pub aspect_ratio: f64,
    pub particle_size_min: f64,
    pub particle_size_max: f64,
    pub turbulence_intensity: f64,
    pub tube_outer_diameter: f64,
    pub fin_side: f64,
    pub fin_thickness: f64,
    pub fin_pitch: f64,
    pub fin_conductivity: f64,
    pub evaporator_length: f64,
    pub condenser_length: f64,
    pub slot_width: f64,
    pub heat_pipe_resistance: f64,
    pub ambient_pressure: f64,
    pub deposit_density: f64,
    pub deposit_conductivity: f64,
    pub removal_coefficient: f64,
}

/// Inputs, held constant over a communication step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Inputs {
    /// Exhaust face velocity, m/s.
    pub gas_velocity: f64,
    /// Exhaust inlet temperature, K.
    pub gas_temperature: f64,
    /// Fresh air inlet temperature, K.
    pub cold_air_temperature: f64,
    /// Fresh air face velocity, m/s.
    pub cold_air_velocity: f64,
    /// Dust mass concentration, kg/m³.
    pub dust_concentration: f64,
}

/// Outputs, valid after initialization and after every step.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Outputs {
    pub deposited_mass: f64,
    pub deposited_mass_center: f64,
    pub deposited_mass_edge: f64,
    pub recovered_heat: f64,
    pub recovered_energy: f64,
    pub gas_outlet_temperature: f64,
    pub cold_air_outlet_temperature: f64,
    pub fouling_resistance: f64,
    pub effectiveness: f64,
    pub sticking_fraction: f64,
    pub critical_velocity: f64,
    pub critical_angle: f64,
    pub pressure_drop: f64,
    pub impact_velocity: f64,
    pub collision_efficiency: f64,
    pub deposition_rate: f64,
    pub deposit_thickness: f64,
    pub blocked_fraction: f64,
}

/// Why the model refused a call. The message names the offending quantity and its value.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelError {
    /// Parameters that are each within bounds but inconsistent together, or not supported.
    InvalidParameters(String),
    /// A step was asked of a model that has not been initialized.
    NotInitialized,
    /// A step size that is not finite and positive.
    InvalidStepSize(f64),
    /// A restored state that does not fit its parameters.
    InvalidState(String),
}

impl fmt::Display for ModelError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelError::InvalidParameters(m) => write!(f, "invalid parameters: {m}"),
            ModelError::NotInitialized => write!(f, "the model is not initialized"),
            ModelError::InvalidStepSize(h) => {
                write!(
                    f,
                    "communication step size {h} s is not finite and positive"
                )
            }
            ModelError::InvalidState(m) => write!(f, "invalid model state: {m}"),
        }
    }
}

impl std::error::Error for ModelError {}

/// Something the host should hear about once, while the model goes on.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelWarning {
    /// The deposit closed the fin gap of a zone: thickness is capped, deposition there stops.
    PassageBlocked { zone: String, time: f64 },
}

impl fmt::Display for ModelWarning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ModelWarning::PassageBlocked { zone, time } => write!(
                f,
                "the fiber deposit blocked the fin passage of zone {zone} at t = {time} s; \
                 deposition there stops and the pressure drop saturates"
            ),
        }
    }
}

/// The model: everything an instance holds. Cloneable and serializable for FMU states.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub params: Parameters,
    pub inputs: Inputs,
    pub outputs: Outputs,
    /// Current simulation time, s.
    time: f64,
    /// Deposit mass per zone of the exchanger, kg (layout set by the fidelity level).
    zone_mass: Vec<f64>,
    /// Zones whose blocking was already reported.
    blocked_reported: Vec<bool>,
    /// Whether the algebraic outputs must be recomputed (inputs changed since the last step).
    outputs_stale: bool,
    /// Derived, parameter-only quantities; `None` before initialization.
    plan: Option<crate::physics::plan::Plan>,
}

impl Default for Model {
    fn default() -> Self {
        Self::new()
    }
}

impl Model {
    /// A new, uninitialized model holding the start values of the variable table.
    pub fn new() -> Self {
        let mut model = Model {
            params: Parameters::default(),
            inputs: Inputs::default(),
            outputs: Outputs::default(),
            time: 0.0,
            zone_mass: Vec::new(),
            blocked_reported: Vec::new(),
            outputs_stale: true,
            plan: None,
        };
        for v in crate::variables::VARIABLES {
            use crate::variables::Access;
            let Some(start) = v.start else { continue };
            match v.access {
                Access::Real { set: Some(set), .. } => set(&mut model, start),
                Access::Integer { set: Some(set), .. } => set(&mut model, start as i32),
                Access::Boolean { set: Some(set), .. } => set(&mut model, start != 0.0),
                _ => {}
            }
        }
        model
    }

    /// Rejects values the model cannot run with although they are inside the declared range.
    pub fn check_supported(name: &str, value: f64) -> Result<(), String> {
        if name == "fidelity" && value != 0.0 {
            return Err(format!(
                "fidelity = {value} is not implemented yet: only level 0 (lumped) is available"
            ));
        }
        Ok(())
    }

    /// Whether [`Model::initialize`] has succeeded.
    pub fn is_initialized(&self) -> bool {
        self.plan.is_some()
    }

    /// Current simulation time, s.
    pub fn time(&self) -> f64 {
        self.time
    }

    /// Marks the algebraic outputs as out of date; the FMI layer calls it after every set.
    pub fn mark_inputs_changed(&mut self) {
        self.outputs_stale = true;
    }
}

// TEMPORARY bodies while the physics is written (replaced before the first landing).
impl Model {
    /// Checks the parameters together, derives the plan and computes the outputs at `start_time`, s.
    pub fn initialize(&mut self, start_time: f64) -> Result<(), ModelError> {
        self.time = start_time;
        self.plan = Some(crate::physics::plan::Plan {});
        self.refresh_outputs();
        Ok(())
    }

    /// Advances the model by `h` seconds with the inputs held constant.
    pub fn step(&mut self, h: f64) -> Result<Option<ModelWarning>, ModelError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(ModelError::InvalidStepSize(h));
        }
        if self.plan.is_none() {
            return Err(ModelError::NotInitialized);
        }
        self.time += h;
        self.outputs.deposited_mass += self.inputs.dust_concentration * h;
        self.outputs.recovered_energy += self.outputs.recovered_heat * h;
        self.outputs_stale = true;
        self.refresh_outputs();
        Ok(None)
    }

    /// Recomputes the algebraic outputs from the current inputs and deposit, if they are stale.
    pub fn refresh_outputs(&mut self) {
        if !self.outputs_stale {
            return;
        }
        self.outputs.recovered_heat =
            1000.0 * (self.inputs.gas_temperature - self.inputs.cold_air_temperature);
        self.outputs_stale = false;
    }

    /// Checks a restored (deserialized) model for consistency with its own parameters.
    pub fn check_restored(&self) -> Result<(), ModelError> {
        Ok(())
    }
}
