//! The one model type: parameters, inputs, state and outputs, and the step that advances them.
//!
//! Host-free: nothing here knows about FMI. The FMI layer reads and writes fields only through the
//! variable table (`crate::variables`) and calls the methods below.

use crate::physics::contact::ContactProperties;
use crate::physics::deposit::{
    free_zone_step, kern_seaton_factors, kern_seaton_path_mean, kern_seaton_series_factors,
    zone_deposit_step, ZoneStep, LINEAR_ENERGY_RULE_LIMIT, LINEAR_PATH_SPREAD_LIMIT,
};
use crate::physics::exchanger::{BankGeometry, FinType, Layout};
use crate::physics::fouling::growth::removal_at_capacity;
use crate::physics::fouling::heat::RowPassage;
use crate::physics::fouling::{
    outlet_dust_concentration, Conditions, ExchangerDesign, FoulingExchanger, HeatState,
    OperatingPoint, Resolution, Switches, CENTER, EDGE, ZONES,
};
use crate::physics::fouling::{LumpedGrid, MAX_ROWS, MAX_ZONES};
use crate::physics::gas::air_density;
use crate::physics::lumped::ResponseTable;
use crate::physics::particle::SizeDistribution;
use crate::physics::streams::{fan_power, FlowSpec, StreamFlow};
use crate::physics::trajectory::TrajectorySettings;
use crate::variables::SECONDS_PER_HOUR;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::sync::{Arc, Mutex, PoisonError, Weak};

/// Parameters (fixed after initialization). Defaults come from the variable table's start values.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Parameters {
    pub fidelity: i32,
    pub fin_type: i32,
    /// Tube layout: 1 in-line, 2 staggered.
    pub tube_layout: i32,
    /// Which input gives the exhaust flow (1–4, see [`flow_spec`]).
    pub gas_flow_input: i32,
    /// Which input gives the fresh-air flow (1–4, see [`flow_spec`]).
    pub cold_air_flow_input: i32,
    /// Overall exhaust-fan efficiency for `fan_power`, dimensionless.
    pub fan_efficiency: f64,
    pub tube_rows: i32,
    pub tubes_per_row: i32,
    pub size_bins: i32,
    pub angular_zones: i32,
    pub trajectory_count: i32,
    pub trajectory_tolerance: f64,
    pub deposit_removal: bool,
    pub gravity_settling: bool,
    pub extended_tangential: bool,
    pub condensation: bool,
    /// Fiber–wall contact properties (paper Table 1, docs/physics.md §2–4).
    pub contact: ContactProperties,
    pub particle_density: f64,
    pub aspect_ratio: f64,
    pub particle_size_min: f64,
    pub particle_size_max: f64,
    pub turbulence_intensity: f64,
    pub tube_outer_diameter: f64,
    pub fin_side: f64,
    pub fin_thickness: f64,
    pub fin_pitch: f64,
    /// Longitudinal pitch between rows, m.
    pub longitudinal_pitch: f64,
    pub fin_conductivity: f64,
    pub evaporator_length: f64,
    pub condenser_length: f64,
    pub slot_width: f64,
    pub heat_pipe_resistance: f64,
    pub ambient_pressure: f64,
    pub slot_heat_transfer_factor: f64,
    pub deposit_density: f64,
    pub deposit_conductivity: f64,
    pub removal_coefficient: f64,
    /// Roughness height of a covered deposit mat over the fiber size, dimensionless.
    pub deposit_roughness: f64,
    /// Cohesion of fibers resting on a fin, N/m.
    pub settled_cohesion: f64,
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
    /// Exhaust humidity ratio, kg water vapour per kg dry air.
    pub gas_humidity_ratio: f64,
    /// Cleaning: while true, each step starts from a clean exchanger (the deposit is removed).
    pub cleaning: bool,
    /// Exhaust volume flow (actual or normal, as `gas_flow_input` says), m³/h.
    pub gas_inlet_volume_flow: f64,
    /// Exhaust mass flow, kg/s.
    pub gas_inlet_mass_flow: f64,
    /// Fresh-air volume flow (actual or normal, as `cold_air_flow_input` says), m³/h.
    pub cold_air_inlet_volume_flow: f64,
    /// Fresh-air mass flow, kg/s.
    pub cold_air_inlet_mass_flow: f64,
}

impl Inputs {
    /// Whether every input is bit for bit the same as in `other` (-0.0 and 0.0 differ): the key
    /// under which a step reuses the flows its predecessor checked. Every field named in one
    /// pattern, so that a new input cannot be left out of the key (the pattern would not compile).
    pub fn is_identical_to(&self, other: &Inputs) -> bool {
        let bits = |i: &Inputs| {
            let Inputs {
                gas_velocity,
                gas_temperature,
                cold_air_temperature,
                cold_air_velocity,
                dust_concentration,
                gas_humidity_ratio,
                cleaning,
                gas_inlet_volume_flow,
                gas_inlet_mass_flow,
                cold_air_inlet_volume_flow,
                cold_air_inlet_mass_flow,
            } = *i;
            (
                [
                    gas_velocity,
                    gas_temperature,
                    cold_air_temperature,
                    cold_air_velocity,
                    dust_concentration,
                    gas_humidity_ratio,
                    gas_inlet_volume_flow,
                    gas_inlet_mass_flow,
                    cold_air_inlet_volume_flow,
                    cold_air_inlet_mass_flow,
                ]
                .map(f64::to_bits),
                cleaning,
            )
        };
        let ((a, a_cleaning), (b, b_cleaning)) = (bits(self), bits(other));
        // Every difference in one word, without a call to memcmp.
        a_cleaning == b_cleaning && a.iter().zip(&b).fold(0, |d, (x, y)| d | (x ^ y)) == 0
    }
}

/// The stream outputs a system model connects (docs/system.md).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct StreamOutputs {
    /// kg/s
    pub gas_mass_flow: f64,
    /// m³/h at the inlet temperature
    pub gas_volume_flow: f64,
    /// m³/h at normal conditions
    pub gas_normal_volume_flow: f64,
    /// m/s
    pub gas_face_velocity: f64,
    /// kg/s
    pub cold_air_mass_flow: f64,
    /// m/s
    pub cold_air_face_velocity: f64,
    /// W
    pub fan_power: f64,
    /// kg/kg
    pub gas_outlet_humidity_ratio: f64,
    /// kg/s
    pub dust_inlet_mass_flow: f64,
}

/// The [`FlowSpec`] of a stream whose flow-input choice is `choice` (1 face velocity, 2 actual
/// volume flow, 3 normal volume flow, 4 mass flow); volume flows are given in m³/h.
pub fn flow_spec(
    choice: i32,
    face_velocity: f64,
    volume_flow: f64,
    mass_flow: f64,
) -> Option<FlowSpec> {
    let per_second = volume_flow / SECONDS_PER_HOUR;
    match choice {
        1 => Some(FlowSpec::FaceVelocity(face_velocity)),
        2 => Some(FlowSpec::ActualVolumeFlow(per_second)),
        3 => Some(FlowSpec::NormalVolumeFlow(per_second)),
        4 => Some(FlowSpec::MassFlow(mass_flow)),
        _ => None,
    }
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
    pub deposited_mass_front_row: f64,
    pub latent_heat: f64,
    pub condensate_rate: f64,
    /// Area-mean gas-side film coefficient with the deposit over the clean one (j-factor ratio).
    pub gas_film_ratio: f64,
    /// Dust concentration leaving the exchanger, kg per m³ of exhaust at the outlet temperature.
    pub dust_outlet_concentration: f64,
    /// Dust that entered since the start time, kg.
    pub dust_entered_mass: f64,
    /// Dust that left with the exhaust since the start time, kg.
    pub dust_outlet_mass: f64,
    /// Deposit taken away since the start time by wall shear and by cleaning, kg.
    pub dust_removed_mass: f64,
    pub flows: StreamOutputs,
}

/// The exchanger row by row, front row (gas inlet) first: the per-row outputs of the FMI 3.0 FMU
/// ([`crate::variables::ROW_OUTPUTS`]), each with one entry per tube row.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct RowProfile {
    /// Deposit per row, kg (sums to `deposited_mass`).
    pub deposited_mass: Vec<f64>,
    /// Deposit on the central windward zone of each row, kg.
    pub deposited_mass_center: Vec<f64>,
    /// Deposit on the rest of the fins of each row, kg.
    pub deposited_mass_edge: Vec<f64>,
    /// Largest fraction of each row's fin gap closed by the deposit, 0–1.
    pub blocked_fraction: Vec<f64>,
    /// Area-mean fouling resistance of each row, m²·K/W.
    pub fouling_resistance: Vec<f64>,
    /// Exhaust temperature after each row, K.
    pub gas_temperature: Vec<f64>,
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
    /// Inputs that are each within bounds but give a flow outside the physics' range.
    InputOutOfRange(String),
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
            ModelError::InputOutOfRange(m) => write!(f, "input out of range: {m}"),
        }
    }
}

impl std::error::Error for ModelError {}

/// Something the host should hear about once, while the model goes on.
#[derive(Clone, Debug, PartialEq)]
pub enum ModelWarning {
    /// The deposit closed the fin gap of a zone: thickness is capped, deposition there stops.
    /// `zone` names every zone that blocked within the step, separated by "; ", and `time` is the
    /// end of that step.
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
    /// Deposit mass per stored zone, kg: [`ZONES`] per row (central windward, rest), every row
    /// at every level.
    zone_mass: Vec<f64>,
    /// Stored zones whose blocking was already reported.
    blocked_reported: Vec<bool>,
    /// Whether the algebraic outputs must be recomputed (inputs changed since the last step).
    outputs_stale: bool,
    /// Derived, parameter-only quantities; `None` before initialization. Immutable once built and
    /// shared: a clone (an FMU state) copies a pointer, not level 2's megabytes of maps.
    plan: Option<Arc<FoulingExchanger>>,
    /// The operating point and heat rate the last step or refresh ended with, reused while the
    /// inputs stay bit for bit the same (hosts set held inputs again every step). Derived from the
    /// fields above, so not part of a saved state and not compared.
    #[serde(skip)]
    cache: StepCache,
}

/// The operating point of `conditions` and, once known, the heat rate at the deposit the model
/// holds.
#[derive(Clone, Debug)]
struct CachedPoint {
    /// The inputs a step checked (flows valid, face velocities in range) when it made or used
    /// this point, with the flows they gave; `None` for a point only a refresh made.
    checked: Option<(Inputs, (StreamFlow, StreamFlow))>,
    conditions: Conditions,
    op: OperatingPoint,
    /// W
    heat_rate: Option<f64>,
    /// Each row's passage at the deposit the model holds (empty when not known): where the next
    /// step's removal and, at new inputs, its start heat rate start. Independent of the inputs,
    /// so kept when they change.
    passages: Vec<RowPassage>,
    /// A buffer of the same kind, kept so that a step allocates nothing.
    spare: Vec<RowPassage>,
}

/// A [`CachedPoint`] or none. Equal to any other: it is a pure function of the model's state,
/// and a model without it computes the same bits (it only saves the work). Boxed, so that
/// passing it around moves a pointer, not the operating point.
#[derive(Clone, Debug, Default)]
struct StepCache(Option<Box<CachedPoint>>);

impl StepCache {
    /// The cached point if a step checked it at inputs bit for bit `inputs`, with their flows;
    /// otherwise the cache is left as it is.
    fn take_checked(
        &mut self,
        inputs: &Inputs,
    ) -> Option<(Box<CachedPoint>, (StreamFlow, StreamFlow))> {
        let (checked, flows) = self.0.as_ref()?.checked.as_ref()?;
        if !checked.is_identical_to(inputs) {
            return None;
        }
        let flows = *flows;
        self.0.take().map(|point| (point, flows))
    }

    /// The point of `conditions`: the cached one if its conditions are bit for bit these (with
    /// its heat rate), else computed afresh into the same box, reusing the cold-air side when
    /// that is unchanged (heat rate unknown).
    fn take_for(
        &mut self,
        exchanger: &FoulingExchanger,
        conditions: Conditions,
    ) -> Box<CachedPoint> {
        match self.0.take() {
            Some(point) if point.conditions.is_identical_to(&conditions) => point,
            Some(mut point) => {
                // In place; the passages depend on the deposit alone: kept.
                point.op = exchanger.operating_point_after(&conditions, Some(&point.op));
                point.checked = None;
                point.conditions = conditions;
                point.heat_rate = None;
                point
            }
            None => Box::new(CachedPoint {
                checked: None,
                conditions,
                op: exchanger.operating_point(&conditions),
                heat_rate: None,
                passages: Vec::new(),
                spare: Vec::new(),
            }),
        }
    }
}

impl PartialEq for StepCache {
    fn eq(&self, _: &StepCache) -> bool {
        true
    }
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
            cache: StepCache::default(),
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

/// Level 0's tables of the live instances in this process, by the parameters they follow from
/// (their postcard bytes; the table is a function of the parameters alone), each held weakly:
/// an instance initialized with the parameters of a live one (an ensemble, a state restored
/// while its instance lives) shares its table instead of spending ~10 ms building it again, and
/// a table is freed with the last instance that uses it. None is kept beyond that: hosts that
/// unload the library after each run (fmpy does) would otherwise leave it behind on every unload.
static LUMPED_TABLES: Mutex<Vec<(Vec<u8>, Weak<ResponseTable>)>> = Mutex::new(Vec::new());

/// The level-0 table of `params` from [`LUMPED_TABLES`], or built by `build` (outside the lock,
/// so other instances' initialization does not wait) and entered there. Results are the same to
/// the bit either way: the table is a pure function of the parameters.
fn shared_lumped_table(
    params: &Parameters,
    build: &dyn Fn() -> ResponseTable,
) -> Arc<ResponseTable> {
    let lock = || LUMPED_TABLES.lock().unwrap_or_else(PoisonError::into_inner);
    let Ok(key) = postcard::to_allocvec(params) else {
        return Arc::new(build());
    };
    let find = |tables: &[(Vec<u8>, Weak<ResponseTable>)]| {
        tables
            .iter()
            .find(|(k, _)| *k == key)
            .and_then(|(_, table)| table.upgrade())
    };
    if let Some(table) = find(&lock()) {
        return table;
    }
    let built = Arc::new(build());
    let mut tables = lock();
    if let Some(table) = find(&tables) {
        return table; // another thread built it meanwhile
    }
    tables.retain(|(_, table)| table.strong_count() > 0);
    tables.push((key, Arc::downgrade(&built)));
    built
}

/// Level 0's table (docs/fidelity.md "Level 0"): Gauss–Legendre size nodes, face-velocity nodes
/// (uniform in √U over the declared range) and exhaust-temperature nodes (over the declared range).
const LUMPED_SIZE_NODES: usize = 16;
const LUMPED_VELOCITY_NODES: usize = 96;
const LUMPED_TEMPERATURE_NODES: usize = 9;

/// The (min, max) the variable table declares for `name`.
fn declared_range(name: &str) -> Result<(f64, f64), String> {
    crate::variables::by_name(name)
        .and_then(|v| v.min.zip(v.max))
        .ok_or_else(|| format!("the variable table declares no {name} range"))
}

/// Names of the zones, for messages.
const ZONE_NAMES: [&str; ZONES] = ["central windward", "rest of the fin"];

/// Largest estimated relative error of a zone's deposit over one linearized piece of a step
/// (docs/physics.md §7 "The step"). Before a step, from the piece over the whole step: the
/// removal rate's relative change over it (from its slope and the piece's deposit change) times
/// min(1, J·h), the share of the piece the linearization acts over ([`piece_error_times_rate`]
/// / k), a cheap bound that needs no second constriction. Above it the step is split into
/// adaptive pieces ([`ZoneBalance::sub_steps`]), each taken when its error estimated from the
/// linearization's remainder at its end is within this limit, so one long step's deposit agrees
/// with many short ones' to about 1e-7. In the held-input steps of plant runs the first estimate
/// is far below and a step is one piece.
const PIECE_ERROR_LIMIT: f64 = 1e-9;

/// The shortest piece of a split step is its length over this (pieces that short are taken
/// whatever their estimate): a guard, so a zone's step has at most this many pieces and two
/// more (those landing on h/2 and h).
const MOST_SUBSTEPS: f64 = 65536.0;

/// Factor on (limit/estimate)^{1/3} for the next piece's length (the piece's error grows as dt³),
/// below 1 so the next piece is rarely refused.
const PIECE_SAFETY: f64 = 0.9;

/// Least a refused piece shrinks to, and most the next piece grows over the last one taken.
const PIECE_GROWTH: (f64, f64) = (0.2, 4.0);

/// A linearized piece's estimated relative error (docs/physics.md §7 "The step") times the removal
/// rate k at its start (1/s): |dk/dm · Δm| · min(1, J·dt), from the removal's `slope` dk/dm
/// (1/(kg·s)), the piece's deposit `change` Δm (kg), J = `jacobian` (1/s) and `dt` (s). Times k,
/// so the common path compares it with [`PIECE_ERROR_LIMIT`]·k without a division.
#[inline(always)]
fn piece_error_times_rate(slope: f64, change: f64, jacobian: f64, dt: f64) -> f64 {
    (slope * change).abs() * (jacobian * dt).min(1.0)
}

// A step marks the zones whose halfway deposit sub-steps found in the bits of a u64.
const _: () = assert!(MAX_ZONES <= 64);

/// One zone's balance over a step: its deposit at the start (kg), deposition rate (kg/s), the
/// removal rate of a clean passage (1/s) and of a closed one ([`removal_at_capacity`]), and its
/// blocked capacity (kg).
#[derive(Clone, Copy)]
struct ZoneBalance {
    start: f64,
    deposition_rate: f64,
    clean_rate: f64,
    capped_removal: f64,
    capacity: f64,
}

/// Where a zone's deposit goes over a step split into sub-steps.
struct ZonePath {
    /// Deposit at the end, kg.
    end: f64,
    /// Dust the zone let pass because its gap was closed, kg.
    passed: f64,
    /// Deposit removal took away, kg.
    removed: f64,
    /// Deposit halfway through, kg.
    middle: f64,
}

/// What the zones of a step add up to, zone by zone in order.
struct ZoneSums {
    /// The dust that leaves: what passes every row, and what blocked zones let pass, kg.
    leaving: f64,
    /// What removal took away, kg; each a sum of non-negative parts.
    removed: f64,
    /// Whether every zone follows one linearized path over the whole step (none reaches its
    /// blocked capacity during it, none needs sub-steps).
    on_paths: bool,
    /// The range of their J, 1/s.
    fastest: f64,
    slowest: f64,
}

impl ZoneSums {
    /// No zone yet, with `passing` (kg) the dust that passes every row.
    fn new(passing: f64) -> Self {
        ZoneSums {
            leaving: passing,
            removed: 0.0,
            on_paths: true,
            fastest: f64::NEG_INFINITY,
            slowest: f64::INFINITY,
        }
    }

    /// Adds the zone `step` that took the one piece `piece` with J = `jacobian` (1/s); returns
    /// its end deposit (kg).
    #[inline(always)]
    fn add(&mut self, step: &ZoneBalance, piece: &ZoneStep, jacobian: f64) -> f64 {
        self.on_paths &= !(step.start < step.capacity && piece.mass >= step.capacity);
        self.leaving += piece.passed;
        self.removed += piece.removed;
        // As f64::max and min, which skip a NaN J too, without their NaN handling.
        if jacobian > self.fastest {
            self.fastest = jacobian;
        }
        if jacobian < self.slowest {
            self.slowest = jacobian;
        }
        piece.mass
    }

    /// Adds a zone that took the step in sub-steps along `path`; returns its end deposit (kg).
    fn add_path(&mut self, path: &ZonePath) -> f64 {
        self.on_paths = false;
        self.leaving += path.passed;
        self.removed += path.removed;
        path.end
    }
}

impl ZoneBalance {
    /// The removal rate k (1/s) and its slope dk/dm from the zone's constriction `r` and its
    /// slope `dr` (1/kg): k = k_clean r² (docs/physics.md §7).
    fn removal(&self, (r, dr): (f64, f64)) -> (f64, f64) {
        (self.clean_rate * r * r, 2.0 * self.clean_rate * r * dr)
    }

    /// One linearized piece from `mass` (kg) over `dt` (s) with the removal `(k, slope)` at
    /// `mass`: what the zone does ([`ZoneStep`]), whether its estimated relative error is within
    /// [`PIECE_ERROR_LIMIT`], and J = k + m dk/dm (1/s).
    #[inline(always)] // the step's common path: one piece per zone
    fn piece(&self, (k, slope): (f64, f64), mass: f64, dt: f64) -> (ZoneStep, bool, f64) {
        let jacobian = k + mass * slope;
        let piece = zone_deposit_step(
            mass,
            self.deposition_rate,
            k,
            jacobian,
            dt,
            kern_seaton_factors(jacobian, dt),
            self.capacity,
            self.capped_removal,
        );
        let within = Self::within_limit((k, slope), jacobian, mass, piece.mass, dt);
        (piece, within, jacobian)
    }

    /// Whether the piece from `mass` to `end` (kg) over `dt` (s) with the removal `(k, slope)`
    /// and J = `jacobian` is within [`PIECE_ERROR_LIMIT`].
    #[inline(always)]
    fn within_limit((k, slope): (f64, f64), jacobian: f64, mass: f64, end: f64, dt: f64) -> bool {
        let error_times_rate = piece_error_times_rate(slope, end - mass, jacobian, dt);
        error_times_rate <= PIECE_ERROR_LIMIT * k || error_times_rate.is_nan()
    }

    /// The zone over a whole step of `h` (s) from its start in one piece with the removal
    /// `removal` at the start, with J (1/s), when that piece takes no call: its factors are
    /// their series ([`kern_seaton_series_factors`]), its path stays below the blocked capacity
    /// and within [`PIECE_ERROR_LIMIT`]; `None` otherwise. The same bits as [`Self::piece`].
    #[inline(always)]
    fn free_piece(&self, removal: (f64, f64), h: f64) -> Option<(ZoneStep, f64)> {
        let (k, slope) = removal;
        let jacobian = k + self.start * slope;
        let growth = kern_seaton_series_factors(jacobian, h)?.1;
        let piece = free_zone_step(
            self.start,
            self.deposition_rate,
            k,
            h,
            growth,
            self.capacity,
        )?;
        Self::within_limit(removal, jacobian, self.start, piece.mass, h)
            .then_some((piece, jacobian))
    }

    /// The removal `(k, dk/dm)` at the end `masses.1` (kg) of a piece from `masses.0` over `dt`
    /// (s), taken with the removal `removal` and J = `jacobian` (1/s) at its start, and the
    /// piece's error estimate over its limit (docs/physics.md §7 "The step"): the remainder
    /// R = k(m₁) m₁ − k₀ m₀ − J (m₁ − m₀) the linearization leaves out, times min(dt, 1/J), over
    /// [`PIECE_ERROR_LIMIT`] of the deposit. At most 1 (or NaN: no deposit, none removed) takes
    /// the piece.
    #[inline(never)]
    fn remainder_ratio(
        &self,
        exchanger: &FoulingExchanger,
        z: usize,
        removal: (f64, f64),
        jacobian: f64,
        (mass, end_mass): (f64, f64),
        dt: f64,
    ) -> ((f64, f64), f64) {
        let end = self.removal(exchanger.passage.zone_constriction(z % ZONES, end_mass));
        let remainder = end.0 * end_mass - removal.0 * mass - jacobian * (end_mass - mass);
        let ratio =
            remainder.abs() * dt.min(1.0 / jacobian) / (PIECE_ERROR_LIMIT * end_mass.max(mass));
        (end, ratio)
    }

    /// The zone over a step of `h` (s) in adaptive pieces, each linearized at its own start
    /// (docs/physics.md §7 "The step"). A piece from m₀ to m₁ over dt leaves out the removal's
    /// remainder R = k(m₁) m₁ − k₀ m₀ − J (m₁ − m₀) beyond its linearization, which grows along
    /// the piece (∝ (m − m₀)²); its error is at most |R| min(dt, 1/J), taken when that is within
    /// [`PIECE_ERROR_LIMIT`] of the deposit. The next piece is [`PIECE_SAFETY`]·(limit/estimate)^{1/3}
    /// times as long (within [`PIECE_GROWTH`]), a refused one tried again that much shorter. The
    /// first is as long as the even split's, n pieces with n² ≥ e/limit for the estimate e
    /// ([`piece_error_times_rate`]) of the one piece that would take the zone to `one_piece` (kg)
    /// with the removal `(k, slope)` at the start and J = `jacobian` (1/s). The pieces land on h/2
    /// (the deposit Simpson's rule needs) and on h; none is shorter than h/[`MOST_SUBSTEPS`] but
    /// those landing. Near its asymptote a zone's pieces grow fourfold each. Every part of the
    /// balance is a sum of the pieces' non-negative parts; deterministic (the same state and
    /// inputs give the same pieces). Out of line: the step's rare branch.
    #[inline(never)]
    fn sub_steps(
        &self,
        exchanger: &FoulingExchanger,
        z: usize,
        h: f64,
        (k, slope): (f64, f64),
        (one_piece, jacobian): (f64, f64),
    ) -> ZonePath {
        let error = piece_error_times_rate(slope, one_piece - self.start, jacobian, h) / k;
        let n = (error / PIECE_ERROR_LIMIT).sqrt().ceil();
        let shortest = h / MOST_SUBSTEPS;
        let mut length = h / n.clamp(2.0, MOST_SUBSTEPS);
        let (mut mass, mut passed, mut removed, mut middle) = (self.start, 0.0, 0.0, self.start);
        let (mut removal, mut time) = ((k, slope), 0.0);
        for target in [0.5 * h, h] {
            while time < target {
                let remaining = target - time;
                let landing = length >= remaining;
                let dt = if landing { remaining } else { length };
                let (piece, _, jacobian) = self.piece(removal, mass, dt);
                let (end, ratio) =
                    self.remainder_ratio(exchanger, z, removal, jacobian, (mass, piece.mass), dt);
                let factor = PIECE_SAFETY / ratio.cbrt();
                if ratio > 1.0 && dt > shortest {
                    length = (dt * factor.max(PIECE_GROWTH.0)).max(shortest);
                    continue;
                }
                mass = piece.mass;
                passed += piece.passed;
                removed += piece.removed;
                // A landing piece may be cut short: the next grows from the longer.
                let next = dt * factor.min(PIECE_GROWTH.1);
                length = if landing { length.max(next) } else { next };
                time = if landing { target } else { time + dt };
                removal = end;
            }
            if target < h {
                middle = mass;
            }
        }
        ZonePath {
            end: mass,
            passed,
            removed,
            middle,
        }
    }
}

impl Model {
    /// The exchanger and dust design described by the parameters (SI units throughout).
    pub fn design(&self) -> Result<ExchangerDesign, ModelError> {
        let p = &self.params;
        let fin_type = match p.fin_type {
            1 => FinType::Rectangular,
            2 => FinType::H,
            other => {
                return Err(ModelError::InvalidParameters(format!(
                    "fin_type = {other} is neither 1 nor 2"
                )))
            }
        };
        let layout = match p.tube_layout {
            1 => Layout::InLine,
            2 => Layout::Staggered,
            other => {
                return Err(ModelError::InvalidParameters(format!(
                    "tube_layout = {other} is neither 1 (in-line) nor 2 (staggered)"
                )))
            }
        };
        let positive = |name: &str, value: i32| {
            usize::try_from(value)
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| {
                    ModelError::InvalidParameters(format!("{name} = {value} must be at least 1"))
                })
        };
        let side = |finned_length: f64| -> Result<BankGeometry, ModelError> {
            Ok(BankGeometry {
                fin_type,
                tube_diameter: p.tube_outer_diameter,
                fin_side: p.fin_side,
                fin_thickness: p.fin_thickness,
                fin_pitch: p.fin_pitch,
                slot_width: p.slot_width,
                finned_length,
                tubes_per_row: positive("tubes_per_row", p.tubes_per_row)?,
                rows: positive("tube_rows", p.tube_rows)?,
                layout,
                longitudinal_pitch: p.longitudinal_pitch,
            })
        };
        Ok(ExchangerDesign {
            contact: p.contact,
            particle_density: p.particle_density,
            aspect_ratio: p.aspect_ratio,
            sizes: SizeDistribution {
                size_min: p.particle_size_min,
                size_max: p.particle_size_max,
            },
            turbulence_intensity: p.turbulence_intensity,
            evaporator: side(p.evaporator_length)?,
            condenser: side(p.condenser_length)?,
            fin_conductivity: p.fin_conductivity,
            heat_pipe_resistance: p.heat_pipe_resistance,
            pressure: p.ambient_pressure,
            deposit_density: p.deposit_density,
            deposit_conductivity: p.deposit_conductivity,
            removal_coefficient: p.removal_coefficient,
            deposit_roughness: p.deposit_roughness,
            settled_cohesion: p.settled_cohesion,
            slot_heat_transfer_factor: p.slot_heat_transfer_factor,
        })
    }

    /// Checks the parameters together, derives the exchanger and computes the outputs at
    /// `start_time` (s) with a clean exchanger.
    pub fn initialize(&mut self, start_time: f64) -> Result<(), ModelError> {
        if !start_time.is_finite() {
            return Err(ModelError::InvalidParameters(format!(
                "start time {start_time} s is not finite"
            )));
        }
        self.stream_flows()?;
        let exchanger = self
            .build_exchanger()
            .map_err(ModelError::InvalidParameters)?;
        self.zone_mass = vec![0.0; exchanger.stored_zones()];
        self.blocked_reported = vec![false; exchanger.stored_zones()];
        self.plan = Some(Arc::new(exchanger));
        self.cache = StepCache::default();
        self.time = start_time;
        self.outputs = Outputs::default();
        self.outputs_stale = true;
        self.refresh_outputs();
        Ok(())
    }

    /// The resolution of the fidelity level (docs/physics.md §9).
    pub fn resolution(&self) -> Result<Resolution, String> {
        let p = &self.params;
        let count = |name: &str, value: i32| {
            usize::try_from(value)
                .ok()
                .filter(|&n| n > 0)
                .ok_or_else(|| format!("{name} = {value} must be at least 1"))
        };
        Ok(match p.fidelity {
            0 => Resolution {
                size_bins: None,
                angular_zones: None,
                row_system: false,
                trajectories: None,
                lumped: Some(LumpedGrid {
                    size_nodes: LUMPED_SIZE_NODES,
                    velocity_nodes: LUMPED_VELOCITY_NODES,
                    temperature_nodes: LUMPED_TEMPERATURE_NODES,
                    velocity_max: declared_range("gas_velocity")?.1,
                }),
            },
            1 => Resolution {
                size_bins: Some(count("size_bins", p.size_bins)?),
                angular_zones: Some(count("angular_zones", p.angular_zones)?),
                row_system: true,
                trajectories: None,
                lumped: None,
            },
            2 => Resolution {
                size_bins: Some(count("size_bins", p.size_bins)?),
                angular_zones: None,
                row_system: true,
                trajectories: Some(TrajectorySettings {
                    offsets: count("trajectory_count", p.trajectory_count)?,
                    tolerance: p.trajectory_tolerance,
                }),
                lumped: None,
            },
            other => return Err(format!("fidelity = {other} is not available")),
        })
    }

    /// The scene switches (each off costs nothing).
    pub fn switches(&self) -> Switches {
        Switches {
            deposit_removal: self.params.deposit_removal,
            gravity_settling: self.params.gravity_settling,
            extended_tangential: self.params.extended_tangential,
            condensation: self.params.condensation,
        }
    }

    /// The derived exchanger of the parameters; level 2 tabulates its maps over the declared
    /// range of the exhaust temperature (the variable table's min and max of `gas_temperature`).
    pub fn build_exchanger(&self) -> Result<FoulingExchanger, String> {
        let design = self.design().map_err(|e| e.to_string())?;
        let declared = declared_range("gas_temperature")?;
        let share = |build: &dyn Fn() -> ResponseTable| shared_lumped_table(&self.params, build);
        FoulingExchanger::new_sharing_table(
            design,
            self.resolution()?,
            self.switches(),
            declared,
            share,
        )
    }

    /// Face areas of the exhaust and the fresh-air side, m²: the derived exchanger's, or before
    /// initialization the design's (NaN for a design the parameters cannot give).
    fn face_areas(&self) -> (f64, f64) {
        match &self.plan {
            Some(plan) => (
                plan.evaporator.constants.face_area,
                plan.condenser.constants.face_area,
            ),
            None => self.design().map_or((f64::NAN, f64::NAN), |d| {
                (d.evaporator.face_area(), d.condenser.face_area())
            }),
        }
    }

    /// The exhaust and fresh-air flows at the current inputs, each from the input its
    /// `*_flow_input` parameter chooses (docs/system.md).
    pub fn stream_flows(&self) -> Result<(StreamFlow, StreamFlow), ModelError> {
        let (p, i) = (&self.params, &self.inputs);
        let (gas_area, cold_area) = self.face_areas();
        let stream = |name: &str, choice, velocity, volume, mass, temperature, area| {
            flow_spec(choice, velocity, volume, mass)
                .map(|spec| StreamFlow::of(spec, temperature, p.ambient_pressure, area))
                .ok_or_else(|| {
                    ModelError::InvalidParameters(format!(
                        "{name} = {choice} is none of the flow inputs 1-4"
                    ))
                })
        };
        Ok((
            stream(
                "gas_flow_input",
                p.gas_flow_input,
                i.gas_velocity,
                i.gas_inlet_volume_flow,
                i.gas_inlet_mass_flow,
                i.gas_temperature,
                gas_area,
            )?,
            stream(
                "cold_air_flow_input",
                p.cold_air_flow_input,
                i.cold_air_velocity,
                i.cold_air_inlet_volume_flow,
                i.cold_air_inlet_mass_flow,
                i.cold_air_temperature,
                cold_area,
            )?,
        ))
    }

    /// Refuses flows given as volume or mass flow whose face velocity lies outside the declared
    /// range of the face-velocity inputs (the range the physics is built for).
    fn check_face_velocities(
        &self,
        (gas, cold): &(StreamFlow, StreamFlow),
    ) -> Result<(), ModelError> {
        for (input, velocity) in [
            ("gas_velocity", gas.face_velocity),
            ("cold_air_velocity", cold.face_velocity),
        ] {
            let declared = crate::variables::by_name(input).ok_or_else(|| {
                ModelError::InvalidState(format!("the variable table has no {input}"))
            })?;
            crate::variables::check_value(declared, velocity).map_err(|e| {
                ModelError::InputOutOfRange(format!("the flow inputs give a face velocity {e}"))
            })?;
        }
        Ok(())
    }

    /// The operating conditions of the physics (SI) from the current inputs.
    pub fn conditions(&self) -> Conditions {
        self.conditions_with(&self.stream_flows().unwrap_or_default())
    }

    /// [`Model::conditions`] with the flows ([`Model::stream_flows`]) already at hand.
    fn conditions_with(&self, (gas, cold): &(StreamFlow, StreamFlow)) -> Conditions {
        let i = &self.inputs;
        Conditions {
            gas_velocity: gas.face_velocity,
            gas_temperature: i.gas_temperature,
            cold_velocity: cold.face_velocity,
            cold_temperature: i.cold_air_temperature,
            dust_concentration: i.dust_concentration,
            humidity_ratio: i.gas_humidity_ratio,
        }
    }

    /// Advances the model by `h` seconds with the inputs held constant (zero-order hold).
    ///
    /// The deposit follows the exact Kern–Seaton solution over the step (docs/physics.md §7), capped at the
    /// blocked gap; the recovered energy integrates the heat rate over the step on the exact
    /// deposit trajectory (docs/physics.md §7 "Recovered energy"), so any step size is stable and
    /// the 5-h experiment in one step agrees with fine steps. Transactional: on error the model is
    /// left exactly as it was.
    pub fn step(&mut self, h: f64) -> Result<Option<ModelWarning>, ModelError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(ModelError::InvalidStepSize(h));
        }
        let exchanger = self.plan.as_ref().ok_or(ModelError::NotInitialized)?;
        // Held inputs (set again every step, as hosts do) keep the flows the last step checked.
        let (mut point, flows, reused) = match self.cache.take_checked(&self.inputs) {
            Some((point, flows)) => (point, flows, true),
            None => {
                let flows = self.stream_flows()?;
                self.check_face_velocities(&flows)?;
                (
                    self.cache.take_for(exchanger, self.conditions_with(&flows)),
                    flows,
                    false,
                )
            }
        };
        let cleaned: f64 = if self.inputs.cleaning {
            self.zone_mass.iter().sum()
        } else {
            0.0
        };
        if self.inputs.cleaning {
            self.zone_mass.fill(0.0);
            self.blocked_reported.fill(false);
        }
        let start = &self.zone_mass;
        let zones = start.len();
        // Each row's passage at the start: the last step's end or refresh computed it for this
        // very deposit (at these inputs or others), unless just cleaned.
        let mut start_passages = std::mem::take(&mut point.passages);
        let mut end_passages = std::mem::take(&mut point.spare);
        let start_heat_rate = if self.inputs.cleaning || start_passages.len() * ZONES != zones {
            exchanger.row_passages(start, &mut start_passages);
            exchanger.heat_rate_of_passages(&point.op, &start_passages)
        } else {
            match point.heat_rate {
                // The deposit is the one the cached heat rate was computed at.
                Some(q) => q,
                None => exchanger.heat_rate_of_passages(&point.op, &start_passages),
            }
        };
        let clean_rate = point.op.removal_rate;
        let start_constriction = |z: usize| start_passages[z / ZONES].constriction[z % ZONES];
        let op = &point.op;
        let capped_removal = removal_at_capacity(clean_rate);
        let (deposition_rates, capacities) = (
            &op.deposition_rate[..zones],
            &exchanger.zone_capacity[..zones],
        );
        let zone = |z: usize| ZoneBalance {
            start: start[z],
            deposition_rate: deposition_rates[z],
            clean_rate,
            capped_removal,
            capacity: capacities[z],
        };
        let mut end = [0.0; MAX_ZONES];
        // The deposit halfway through, where sub-steps computed it (bit z of `halfway_known`).
        let (mut middle, mut halfway_known) = (None::<[f64; MAX_ZONES]>, 0u64);
        let mut sums = ZoneSums::new(op.passing_dust_flow * h);
        // The common path: every zone in one free piece, a loop without calls (its sums stay in
        // registers); any other zone and the general loop takes the whole step again, zone by
        // zone in the same order, so the sums are the same bits either way.
        let mut all_free = true;
        let rows = start_passages
            .iter()
            .zip(end[..zones].chunks_exact_mut(ZONES))
            .zip(start.chunks_exact(ZONES))
            .zip(deposition_rates.chunks_exact(ZONES))
            .zip(capacities.chunks_exact(ZONES));
        'rows: for ((((passage, ends), masses), rates), row_capacities) in rows {
            for i in 0..ZONES {
                let step = ZoneBalance {
                    start: masses[i],
                    deposition_rate: rates[i],
                    clean_rate,
                    capped_removal,
                    capacity: row_capacities[i],
                };
                match step.free_piece(step.removal(passage.constriction[i]), h) {
                    Some((piece, jacobian)) => ends[i] = sums.add(&step, &piece, jacobian),
                    None => {
                        all_free = false;
                        break 'rows;
                    }
                }
            }
        }
        if !all_free {
            sums = ZoneSums::new(op.passing_dust_flow * h);
            let zone_constrictions = start_passages.iter().flat_map(|p| p.constriction);
            for (z, (constriction, end)) in zone_constrictions.zip(&mut end[..zones]).enumerate() {
                let step = zone(z);
                let removal = step.removal(constriction);
                let (piece, within, jacobian) = step.piece(removal, step.start, h);
                // The a-priori estimate is first order in the deposit's change; the piece's own
                // remainder (second order), the test sub-steps take each piece by, may still
                // take the whole step in one piece.
                let taken = within || {
                    let masses = (step.start, piece.mass);
                    let (_, ratio) =
                        step.remainder_ratio(exchanger, z, removal, jacobian, masses, h);
                    ratio <= 1.0 || ratio.is_nan()
                };
                if taken {
                    *end = sums.add(&step, &piece, jacobian);
                } else {
                    let path = step.sub_steps(exchanger, z, h, removal, (piece.mass, jacobian));
                    *end = sums.add_path(&path);
                    middle.get_or_insert([0.0; MAX_ZONES])[z] = path.middle;
                    halfway_known |= 1 << z;
                }
            }
        }
        let ZoneSums {
            leaving,
            removed,
            on_paths,
            fastest,
            slowest,
        } = sums;
        // The zones' mean progress along their paths (docs/physics.md §7), from the fastest and
        // the slowest (it rises with J).
        let progress =
            |jacobian: f64| kern_seaton_path_mean(jacobian, h, kern_seaton_factors(jacobian, h));
        let (progress_low, progress_high) = if zones > 0 && on_paths {
            (progress(slowest), progress(fastest))
        } else {
            (0.5, 0.5)
        };
        let end = &end[..zones];
        let final_state = exchanger.heat_with_passages(op, end, &mut end_passages);
        let end_heat_rate = final_state.balance.heat_rate;
        let change = (end_heat_rate - start_heat_rate).abs()
            / start_heat_rate
                .abs()
                .max(end_heat_rate.abs())
                .max(f64::MIN_POSITIVE);
        let spread = progress_high - progress_low;
        let energy = if on_paths
            && change <= LINEAR_ENERGY_RULE_LIMIT
            && spread * change <= LINEAR_PATH_SPREAD_LIMIT
        {
            // Every zone moves along its path with nearly the same mean progress: the deposit
            // moves along the straight line from start to end, the heat rate linear along it.
            let mean = 0.5 * (progress_low + progress_high);
            h * (start_heat_rate + (end_heat_rate - start_heat_rate) * mean)
        } else {
            // Simpson's rule on the zones' (capped) paths.
            let middle = middle.get_or_insert([0.0; MAX_ZONES]);
            for (z, mass) in middle[..zones].iter_mut().enumerate() {
                if halfway_known & (1 << z) == 0 {
                    let step = zone(z);
                    *mass = step
                        .piece(step.removal(start_constriction(z)), start[z], 0.5 * h)
                        .0
                        .mass;
                }
            }
            h / 6.0
                * (start_heat_rate
                    + 4.0 * exchanger.heat_rate(op, &middle[..zones])
                    + end_heat_rate)
        };

        self.zone_mass.copy_from_slice(end);
        self.time += h;
        self.outputs.recovered_energy += energy;
        // The balance (docs/fidelity.md "Mass balance"): in = deposit + removed + out, to
        // round-off, each term a sum of non-negative parts (the dust passing every row, what
        // blocked zones pass on, the removal on each zone's trajectory); without removal nothing
        // but cleaning takes deposit away, exactly.
        let o = &mut self.outputs;
        o.dust_entered_mass += op.dust_flow * h;
        o.dust_outlet_mass += leaving;
        o.dust_removed_mass += cleaned + removed;
        let warning = self.newly_blocked_zone();
        self.write_outputs(&point, &final_state, &flows);
        self.outputs_stale = false;
        point.heat_rate = Some(end_heat_rate);
        point.passages = end_passages;
        point.spare = start_passages;
        if !reused {
            // (A reused point keeps the inputs it was checked at: these, bit for bit.)
            point.checked = Some((self.inputs.clone(), flows));
        }
        self.cache.0 = Some(point);
        Ok(warning)
    }

    /// The zones that have just reached their blocked capacity, all in one warning, each
    /// reported once. (One zone per step would report the others of the same step one step
    /// late each: at 1-day steps the fourth row a further three days late.)
    fn newly_blocked_zone(&mut self) -> Option<ModelWarning> {
        let exchanger = self.plan.as_ref()?;
        let capacity = &exchanger.zone_capacity;
        let mut names = Vec::new();
        let zones = self.blocked_reported.iter_mut().zip(&self.zone_mass);
        for (z, ((reported, &mass), &closed)) in zones.zip(capacity).enumerate() {
            if *reported || mass < closed {
                continue;
            }
            *reported = true;
            let name = ZONE_NAMES[z % ZONES];
            names.push(if capacity.len() > ZONES {
                format!("{name}, row {}", z / ZONES + 1)
            } else {
                name.to_string()
            });
        }
        if names.is_empty() {
            return None;
        }
        Some(ModelWarning::PassageBlocked {
            zone: names.join("; "),
            time: self.time,
        })
    }

    /// Recomputes the algebraic outputs from the current inputs and deposit, if they are stale.
    pub fn refresh_outputs(&mut self) {
        if !self.outputs_stale {
            return;
        }
        let Some(exchanger) = self.plan.as_ref() else {
            return;
        };
        let mut point = self.cache.take_for(exchanger, self.conditions());
        let mut passages = std::mem::take(&mut point.spare);
        let state = exchanger.heat_with_passages(&point.op, &self.zone_mass, &mut passages);
        let flows = self.stream_flows().unwrap_or_default();
        self.write_outputs(&point, &state, &flows);
        self.outputs_stale = false;
        point.heat_rate = Some(state.balance.heat_rate);
        point.spare = std::mem::replace(&mut point.passages, passages);
        self.cache.0 = Some(point);
    }

    fn write_outputs(
        &mut self,
        point: &CachedPoint,
        state: &HeatState,
        (gas, cold): &(StreamFlow, StreamFlow),
    ) {
        let Some(exchanger) = self.plan.as_ref() else {
            return;
        };
        let op = &point.op;
        let o = &mut self.outputs;
        // Each zone's total over the rows, front row first (one pass over the rows).
        let mut zone_total = [0.0; ZONES];
        for row in self.zone_mass.chunks_exact(ZONES) {
            for (total, mass) in zone_total.iter_mut().zip(row) {
                *total += mass;
            }
        }
        o.deposited_mass_center = zone_total[CENTER];
        o.deposited_mass_edge = zone_total[EDGE];
        o.deposited_mass = o.deposited_mass_center + o.deposited_mass_edge;
        o.deposited_mass_front_row = self.zone_mass[..ZONES].iter().sum();
        o.recovered_heat = state.balance.heat_rate;
        o.latent_heat = state.latent_heat_rate;
        o.condensate_rate = state.condensate_rate;
        o.gas_outlet_temperature = state.balance.gas_outlet_temperature;
        o.cold_air_outlet_temperature = state.balance.cold_outlet_temperature;
        o.effectiveness = state.balance.effectiveness;
        o.fouling_resistance = state.fouling_resistance;
        o.gas_film_ratio = state.film_ratio;
        o.sticking_fraction = op.sticking_fraction;
        o.collision_efficiency = op.collision_efficiency;
        o.impact_velocity = op.impact_velocity;
        o.critical_velocity = exchanger.mean_class.criteria.critical_velocity;
        o.critical_angle = exchanger.mean_class.criteria.critical_angle;
        o.pressure_drop = state.pressure_drop;
        // A blocked zone catches only what removal takes away (zone_deposit_step) and lets the
        // rest of its dust pass on.
        let capped_removal = removal_at_capacity(op.removal_rate);
        let (mut deposition, mut leaving) = (0.0, op.passing_dust_flow);
        let zones = self.zone_mass.iter().zip(&op.deposition_rate);
        for ((&mass, &rate), &capacity) in zones.zip(&exchanger.zone_capacity) {
            let caught = if mass < capacity {
                rate
            } else {
                rate.min(capped_removal * mass)
            };
            deposition += caught;
            leaving += rate - caught;
        }
        o.deposition_rate = deposition;
        o.dust_outlet_concentration = outlet_dust_concentration(
            self.inputs.dust_concentration,
            op.dust_flow,
            leaving,
            self.inputs.gas_temperature,
            o.gas_outlet_temperature,
        );
        o.deposit_thickness = state.thickness[CENTER];
        let half_gap = 0.5 * exchanger.design.evaporator.fin_gap();
        let thickest = state.thickness.iter().copied().fold(0.0, f64::max);
        o.blocked_fraction = (thickest / half_gap).clamp(0.0, 1.0);
        let pressure = exchanger.design.pressure;
        o.flows = StreamOutputs {
            gas_mass_flow: gas.mass_flow,
            gas_volume_flow: gas.volume_flow * SECONDS_PER_HOUR,
            gas_normal_volume_flow: gas.normal_volume_flow * SECONDS_PER_HOUR,
            gas_face_velocity: gas.face_velocity,
            cold_air_mass_flow: cold.mass_flow,
            cold_air_face_velocity: cold.face_velocity,
            // The fan sits downstream (duct, exchanger, fan, stack): it moves the cooled exhaust.
            fan_power: fan_power(
                gas.mass_flow,
                air_density(state.balance.gas_outlet_temperature, pressure),
                state.pressure_drop,
                self.params.fan_efficiency,
            ),
            gas_outlet_humidity_ratio: state.outlet_humidity_ratio,
            dust_inlet_mass_flow: self.inputs.dust_concentration * gas.volume_flow,
        };
    }

    /// Heat the clean exchanger would recover at the current inputs, W (output
    /// `clean_recovered_heat`). Computed when read, not in every step: it is one more heat balance,
    /// on the operating point the last step or refresh cached when the inputs are still those.
    /// 0 before initialization, like every output.
    pub fn clean_recovered_heat(&self) -> f64 {
        self.at_current_point(|exchanger, op| {
            exchanger.heat_rate(op, &[0.0; MAX_ZONES][..self.zone_mass.len()])
        })
        .unwrap_or(0.0)
    }

    /// The exchanger row by row at the current inputs and deposit (FMI 3.0's per-row outputs).
    /// Computed when read, like [`Model::clean_recovered_heat`]: one more heat balance, row by
    /// row; the step does not compute it. Before initialization every entry is 0, one per
    /// `tube_rows` (none if that is not a row count).
    pub fn row_profile(&self) -> RowProfile {
        let rows = self.zone_mass.len() / ZONES;
        let Some(states) =
            self.at_current_point(|exchanger, op| exchanger.row_states(op, &self.zone_mass))
        else {
            let rows = usize::try_from(self.params.tube_rows)
                .unwrap_or(0)
                .min(MAX_ROWS);
            let zeros = vec![0.0; rows];
            return RowProfile {
                deposited_mass: zeros.clone(),
                deposited_mass_center: zeros.clone(),
                deposited_mass_edge: zeros.clone(),
                blocked_fraction: zeros.clone(),
                fouling_resistance: zeros.clone(),
                gas_temperature: zeros,
            };
        };
        let zone =
            |z: usize| -> Vec<f64> { (0..rows).map(|r| self.zone_mass[r * ZONES + z]).collect() };
        let (center, edge) = (zone(CENTER), zone(EDGE));
        RowProfile {
            deposited_mass: center.iter().zip(&edge).map(|(c, e)| c + e).collect(),
            deposited_mass_center: center,
            deposited_mass_edge: edge,
            blocked_fraction: states.iter().map(|s| s.blocked_fraction).collect(),
            fouling_resistance: states.iter().map(|s| s.fouling_resistance).collect(),
            gas_temperature: states.iter().map(|s| s.gas_outlet_temperature).collect(),
        }
    }

    /// `f` of the derived exchanger and the operating point at the current inputs: the one the
    /// last step or refresh cached when the inputs are still those, else computed; `None` before
    /// initialization.
    fn at_current_point<T>(
        &self,
        f: impl FnOnce(&FoulingExchanger, &OperatingPoint) -> T,
    ) -> Option<T> {
        let exchanger = self.plan.as_ref()?;
        let conditions = self.conditions();
        Some(match &self.cache.0 {
            Some(point) if point.conditions.is_identical_to(&conditions) => f(exchanger, &point.op),
            _ => f(exchanger, &exchanger.operating_point(&conditions)),
        })
    }

    /// Completes a restored (deserialized) model once [`Model::check_restored`] accepted it:
    /// rebuilds level 0's table, which a saved state does not carry (a few ms).
    pub fn complete_restored(&mut self) -> Result<(), ModelError> {
        let Some(plan) = self.plan.as_ref() else {
            return Ok(());
        };
        if plan.resolution.lumped.is_some() && plan.lumped.is_none() {
            let declared =
                declared_range("gas_temperature").map_err(ModelError::InvalidParameters)?;
            let share =
                |build: &dyn Fn() -> ResponseTable| shared_lumped_table(&self.params, build);
            let rebuilt = FoulingExchanger::clone(plan).with_lumped_table_from(declared, share);
            self.plan = Some(Arc::new(rebuilt));
        }
        Ok(())
    }

    /// Checks a restored (deserialized) model: its derived exchanger must be the one its own
    /// parameters give, and its state finite and non-negative.
    pub fn check_restored(&self) -> Result<(), ModelError> {
        if !self.time.is_finite() {
            return Err(ModelError::InvalidState(format!(
                "time {} is not finite",
                self.time
            )));
        }
        if let Some(m) = self
            .zone_mass
            .iter()
            .find(|m| !(m.is_finite() && **m >= 0.0))
        {
            return Err(ModelError::InvalidState(format!(
                "deposit mass {m} kg is not finite and non-negative"
            )));
        }
        if let Some(plan) = &self.plan {
            // The trajectory maps are not rebuilt (costly; the bytes are checksummed): the rest of
            // the derived exchanger must be what the parameters give.
            let consistent = plan.design == self.design()?
                && Ok(plan.resolution) == self.resolution()
                && plan.switches == self.switches()
                && plan.zone_capacity.len() == plan.design.evaporator.rows * ZONES
                && plan.classes.len() == plan.resolution.size_bins.unwrap_or(1)
                && plan.classes.iter().all(|c| {
                    c.families.is_some() == plan.resolution.trajectories.is_some()
                        && c.families.as_ref().is_none_or(|f| f.is_well_formed())
                });
            if !consistent {
                return Err(ModelError::InvalidState(
                    "derived exchanger does not match the parameters".into(),
                ));
            }
            let zones = plan.stored_zones();
            if self.zone_mass.len() != zones || self.blocked_reported.len() != zones {
                return Err(ModelError::InvalidState(
                    "deposit zones do not match the fidelity level".into(),
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outputs, deposit and time as bits, for exact comparison.
    fn bits(m: &Model) -> Vec<u64> {
        let o = &m.outputs;
        [
            o.deposited_mass,
            o.deposited_mass_center,
            o.recovered_heat,
            o.recovered_energy,
            o.pressure_drop,
            o.sticking_fraction,
            m.time,
            m.clean_recovered_heat(),
        ]
        .iter()
        .chain(&m.zone_mass)
        .map(|v| v.to_bits())
        .collect()
    }

    #[test]
    fn the_step_cache_changes_no_bit_of_any_result() {
        for (fidelity, size_bins, trajectories) in [(0, 8, 16), (1, 4, 16), (2, 2, 6)] {
            let mut cached = Model::new();
            cached.params.fidelity = fidelity;
            cached.params.size_bins = size_bins;
            cached.params.trajectory_count = trajectories;
            cached.initialize(0.0).unwrap();
            let mut fresh = cached.clone();
            // Held inputs (set again every step, as hosts do) with cleaning in a held stretch,
            // exhaust-only changes every step (cold side reused), cold-air changes.
            let mut hits = 0;
            for k in 0..40 {
                let exhaust_ramp = if (25..30).contains(&k) { k as f64 } else { 0.0 };
                for m in [&mut cached, &mut fresh] {
                    m.inputs.gas_velocity = if k < 15 { 3.0 } else { 4.5 };
                    m.inputs.gas_temperature = 343.15 + exhaust_ramp;
                    m.inputs.cold_air_temperature = if k < 20 { 293.15 } else { 283.15 };
                    m.inputs.cold_air_velocity = if k < 35 { 2.5 } else { 3.0 };
                    m.inputs.cleaning = k == 12 || k == 33;
                    m.mark_inputs_changed();
                    if k % 7 == 0 {
                        m.refresh_outputs();
                    }
                }
                fresh.cache = StepCache::default();
                let conditions = cached.conditions();
                hits += usize::from(
                    cached
                        .cache
                        .0
                        .as_ref()
                        .is_some_and(|c| c.conditions.is_identical_to(&conditions)),
                );
                cached.step(600.0).unwrap();
                fresh.step(600.0).unwrap();
                assert_eq!(bits(&cached), bits(&fresh), "level {fidelity}, step {k}");
                assert!(cached.cache.0.is_some());
            }
            assert!(cached.outputs.deposited_mass > 0.0);
            assert!(hits > 20, "held stretches reuse the point ({hits} hits)");
        }
    }

    #[test]
    fn the_row_profile_adds_up_to_the_totals_at_every_level() {
        for (fidelity, condensation, settling) in [
            (0, false, false),
            (1, false, true),
            (1, true, false),
            (2, false, false),
        ] {
            let mut m = Model::new();
            m.params.fidelity = fidelity;
            m.params.size_bins = 2;
            m.params.trajectory_count = 4;
            m.params.tube_rows = 5;
            m.params.condensation = condensation;
            m.params.gravity_settling = settling;
            m.inputs.gas_humidity_ratio = 0.25;
            assert_eq!(
                m.row_profile().deposited_mass,
                [0.0; 5],
                "before initialization"
            );
            m.initialize(0.0).unwrap();
            m.step(6.0 * 3600.0).unwrap();
            let (p, o) = (m.row_profile(), &m.outputs);
            let case =
                format!("level {fidelity}, condensation {condensation}, settling {settling}");
            let sum = |v: &[f64]| v.iter().sum::<f64>();
            assert_eq!(p.deposited_mass.len(), 5, "{case}");
            assert_eq!(
                sum(&p.deposited_mass_center),
                o.deposited_mass_center,
                "{case}"
            );
            assert_eq!(sum(&p.deposited_mass_edge), o.deposited_mass_edge, "{case}");
            approx::assert_relative_eq!(
                sum(&p.deposited_mass),
                o.deposited_mass,
                max_relative = 1e-12
            );
            assert_eq!(p.deposited_mass[0], o.deposited_mass_front_row, "{case}");
            let mean = sum(&p.fouling_resistance) / 5.0;
            approx::assert_relative_eq!(mean, o.fouling_resistance, max_relative = 1e-12);
            let largest = p.blocked_fraction.iter().copied().fold(0.0, f64::max);
            assert_eq!(largest, o.blocked_fraction, "{case}");
            let gas = &p.gas_temperature;
            assert!(gas.windows(2).all(|w| w[1] <= w[0]), "{case}: {gas:?}");
            assert!(
                gas[0] < m.inputs.gas_temperature,
                "{case}: the front row cools"
            );
            assert!(
                gas[4] >= m.inputs.cold_air_temperature,
                "{case}: second law"
            );
            approx::assert_relative_eq!(gas[4], o.gas_outlet_temperature, max_relative = 1e-12);
        }
    }

    #[test]
    fn clean_recovered_heat_is_the_clean_exchangers_heat_at_the_current_inputs() {
        let mut model = Model::new();
        assert_eq!(model.clean_recovered_heat(), 0.0, "before initialization");
        model.initialize(0.0).unwrap();
        model.step(86_400.0).unwrap();
        // Inputs changed after the step, outputs not refreshed: still the current inputs' value.
        model.inputs.gas_velocity = 4.2;
        model.inputs.gas_temperature = 368.15;
        model.mark_inputs_changed();
        let mut clean = model.clone();
        clean.zone_mass.fill(0.0);
        clean.refresh_outputs();
        assert!(model.outputs.deposited_mass > 0.0);
        assert_eq!(
            model.clean_recovered_heat().to_bits(),
            clean.outputs.recovered_heat.to_bits()
        );
        model.refresh_outputs();
        assert!(model.outputs.recovered_heat < model.clean_recovered_heat());
    }

    #[test]
    fn a_clone_shares_the_derived_exchanger_and_steps_on_its_own() {
        let mut model = Model::new();
        model.params.fidelity = 2;
        model.params.size_bins = 2;
        model.params.trajectory_count = 4;
        model.initialize(0.0).unwrap();
        let mut copy = model.clone();
        // An FMU state copies a pointer to the maps, not the maps (megabytes at level 2).
        assert!(Arc::ptr_eq(
            model.plan.as_ref().unwrap(),
            copy.plan.as_ref().unwrap()
        ));
        copy.step(3600.0).unwrap();
        assert_eq!(model.time(), 0.0);
        assert!(copy.outputs.deposited_mass > model.outputs.deposited_mass);
        // Re-initializing builds a plan of its own; the clone keeps the old one.
        model.initialize(0.0).unwrap();
        assert!(!Arc::ptr_eq(
            model.plan.as_ref().unwrap(),
            copy.plan.as_ref().unwrap()
        ));
    }

    #[test]
    fn held_inputs_reuse_only_flows_a_step_checked() {
        let mut m = Model::new();
        m.params.gas_flow_input = 4; // mass flow
        m.inputs.gas_inlet_mass_flow = 1.0;
        m.initialize(0.0).unwrap();
        m.step(60.0).unwrap();
        assert!(m.cache.0.as_ref().is_some_and(|p| p.checked.is_some()));
        // A mass flow whose face velocity is out of range: a refresh computes (and caches) a
        // point, unchecked; the step that follows still refuses it, and leaves the model as it was.
        m.inputs.gas_inlet_mass_flow = 1e3;
        m.mark_inputs_changed();
        m.refresh_outputs();
        assert!(m.cache.0.as_ref().is_some_and(|p| p.checked.is_none()));
        let before = bits(&m);
        assert!(matches!(m.step(60.0), Err(ModelError::InputOutOfRange(_))));
        assert_eq!(bits(&m), before);
        // Back in range, held: the second step reuses the checked flows and gives the bits of a
        // model that computes them afresh.
        m.inputs.gas_inlet_mass_flow = 1.5;
        m.mark_inputs_changed();
        m.step(60.0).unwrap();
        let mut fresh = m.clone();
        fresh.cache = StepCache::default();
        m.step(60.0).unwrap();
        fresh.step(60.0).unwrap();
        assert_eq!(bits(&m), bits(&fresh));
        // An input the flows do not read changes the key too (-0.0 and 0.0 differ).
        let (a, mut b) = (m.inputs.clone(), m.inputs.clone());
        assert!(a.is_identical_to(&b));
        b.gas_velocity = -b.gas_velocity;
        assert!(!a.is_identical_to(&b));
        let mut c = a.clone();
        c.cleaning = !c.cleaning;
        assert!(!a.is_identical_to(&c));
    }

    #[test]
    fn instances_with_the_same_parameters_share_level_0s_table() {
        let table = |m: &Model| Arc::clone(m.plan.as_ref().unwrap().lumped.as_ref().unwrap());
        let mut a = Model::new();
        a.initialize(0.0).unwrap();
        let mut b = Model::new();
        b.initialize(0.0).unwrap();
        assert!(Arc::ptr_eq(&table(&a), &table(&b)));
        // Other parameters, another table.
        let mut c = Model::new();
        c.params.gravity_settling = !c.params.gravity_settling;
        c.initialize(0.0).unwrap();
        assert!(!Arc::ptr_eq(&table(&a), &table(&c)));
        // The shared table is the one a build of its own gives.
        let declared = declared_range("gas_temperature").unwrap();
        let own = FoulingExchanger::new(
            a.design().unwrap(),
            a.resolution().unwrap(),
            a.switches(),
            declared,
        )
        .unwrap();
        assert!(own.lumped.as_deref() == Some(&*table(&a)));
        // A restored state (which carries no table) takes the live one, and steps to the same bits.
        a.step(3600.0).unwrap();
        let mut restored: Model =
            postcard::from_bytes(&postcard::to_allocvec(&a).unwrap()).unwrap();
        assert!(restored.plan.as_ref().unwrap().lumped.is_none());
        restored.check_restored().unwrap();
        restored.complete_restored().unwrap();
        assert!(Arc::ptr_eq(&table(&a), &table(&restored)));
        a.step(3600.0).unwrap();
        restored.step(3600.0).unwrap();
        assert_eq!(bits(&a), bits(&restored));
    }

    #[test]
    fn the_step_cache_follows_a_change_of_any_input() {
        let mut m = Model::new();
        m.initialize(0.0).unwrap();
        m.step(60.0).unwrap();
        let before = m.outputs.recovered_heat;
        m.inputs.cold_air_temperature += 10.0;
        m.mark_inputs_changed();
        m.step(60.0).unwrap();
        assert!(m.outputs.recovered_heat < before);
        // -0.0 and 0.0 are different keys: nothing computed from one is passed off for the other.
        let a = m.conditions();
        let mut b = a;
        b.dust_concentration = -0.0;
        let mut c = a;
        c.dust_concentration = 0.0;
        assert!(!b.is_identical_to(&c) && a.is_identical_to(&a));
    }
}
