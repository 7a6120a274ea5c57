//! Fidelity level 0, lumped (MODEL.md §9): one mass-mean fiber, the ballistic impact map on two
//! zones per row (central windward, rest), rows alike for the heat balance, closed-form ε_n.
//!
//! Zone closures (MODEL.md §6, documented in the README):
//! - Central windward zone: fibers hit the windward stagnation line of each pipe inside every fin
//!   gap. Collision efficiency from the pipe's Stokes number; impact speed from the stagnation-line
//!   deceleration over the pipe radius. The deposit sits on the fin band ahead of the pipe (width D,
//!   depth (W − D)/2, both faces) and the windward half of the bare pipe. H fin: the slot (width b)
//!   removes the fin band, so only the windward pipe strip collects, and the slot's through-flow
//!   turns the gas over the slot half-width b/2 instead of the pipe radius, so fibers are slowed
//!   over b/2: the impact speed uses the Stokes number on b.
//! - Rest: fibers hit the leading edges of the fins (thickness t, width W, or W − b for H fins),
//!   treated as a cylinder of diameter t; the deposit spreads over the remaining fin area.
//! - Dust caught by a row is missing from the next (rows in series), so the deposit never exceeds
//!   the dust that entered.

use super::contact::{ContactProperties, Criteria};
use super::deposit::{
    deposit_thickness, fouled_film_coefficient, fouling_resistance, wall_shear_stress,
};
use super::exchanger::{
    counterflow_effectiveness, film_coefficient, fin_efficiency, heat_balance, pressure_drop,
    row_effectiveness, side_effectiveness, surface_efficiency, BankGeometry, FinType, HeatBalance,
};
use super::gas::GasProperties;
use super::impaction::{
    collision_efficiency, drag_correction, impact_speed_ratio, particle_reynolds,
    sticking_fraction, stokes_number,
};
use super::particle::{Particle, SizeDistribution};
use serde::{Deserialize, Serialize};
use std::f64::consts::PI;

/// Index of the central windward zone.
pub const CENTER: usize = 0;
/// Index of the rest of the fin (edges).
pub const EDGE: usize = 1;
/// Zones per exchanger at level 0.
pub const ZONES: usize = 2;

/// Everything fixed about the exchanger and the dust, in SI units.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct ExchangerDesign {
    pub contact: ContactProperties,
    /// Fiber density, kg/m³.
    pub particle_density: f64,
    pub aspect_ratio: f64,
    pub sizes: SizeDistribution,
    /// Turbulence intensity Ti: impact speeds spread with σ = Ti U.
    pub turbulence_intensity: f64,
    pub evaporator: BankGeometry,
    pub condenser: BankGeometry,
    /// W/(m·K)
    pub fin_conductivity: f64,
    /// Thermal resistance of one heat pipe, K/W.
    pub heat_pipe_resistance: f64,
    /// Absolute pressure of both streams, Pa.
    pub pressure: f64,
    /// kg/m³
    pub deposit_density: f64,
    /// W/(m·K)
    pub deposit_conductivity: f64,
    /// Kern–Seaton B, 1/(Pa·s).
    pub removal_coefficient: f64,
    /// H-fin film coefficient relative to the plate fin's at the same Re.
    pub slot_heat_transfer_factor: f64,
}

/// The operating conditions over a step (the FMU's inputs), SI units.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Conditions {
    /// m/s
    pub gas_velocity: f64,
    /// K
    pub gas_temperature: f64,
    /// m/s
    pub cold_velocity: f64,
    /// K
    pub cold_temperature: f64,
    /// kg/m³
    pub dust_concentration: f64,
}

/// What the deposit does not change over a step: deposition and removal rates, the clean film
/// coefficients and capacity rates.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct OperatingPoint {
    /// Deposition rate per zone, whole exchanger, kg/s.
    pub deposition_rate: [f64; ZONES],
    /// Kern–Seaton removal rate B τ_w per zone, 1/s.
    pub removal_rate: [f64; ZONES],
    /// Sticking fraction on the central windward zone.
    pub sticking_fraction: f64,
    /// Collision efficiency on a pipe.
    pub collision_efficiency: f64,
    /// Mean impact speed on the central windward zone, m/s.
    pub impact_velocity: f64,
    gas: GasProperties,
    gas_velocity: f64,
    gas_temperature: f64,
    cold_temperature: f64,
    /// Clean gas-side film coefficient, W/(m²·K).
    gas_film_coefficient: f64,
    /// Condenser-side effectiveness of one row.
    condenser_effectiveness: f64,
    /// W/K
    hot_capacity: f64,
    /// W/K
    cold_capacity: f64,
}

/// Heat balance and deposit diagnostics at one deposit state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct HeatState {
    pub balance: HeatBalance,
    /// Area-mean fouling resistance, m²·K/W.
    pub fouling_resistance: f64,
    /// Deposit thickness per zone (capped at half the fin gap), m.
    pub thickness: [f64; ZONES],
    /// Gas-side pressure drop, Pa.
    pub pressure_drop: f64,
}

/// The level-0 model of one exchanger: design plus what follows from it alone.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct LumpedExchanger {
    pub design: ExchangerDesign,
    /// The mass-mean fiber.
    pub particle: Particle,
    pub criteria: Criteria,
    /// Receiving area per zone, m².
    pub zone_area: [f64; ZONES],
    /// Deposit mass per zone at which its fin gap is closed, kg.
    pub zone_capacity: [f64; ZONES],
}

impl LumpedExchanger {
    /// Checks the design's geometry and derives the mean particle, criteria and zone areas.
    pub fn new(design: ExchangerDesign) -> Result<Self, String> {
        check_geometry(&design)?;
        if design.sizes.size_min > design.sizes.size_max {
            return Err(format!(
                "particle_size_min = {} m exceeds particle_size_max = {} m",
                design.sizes.size_min, design.sizes.size_max
            ));
        }
        let particle = Particle {
            size: design.sizes.mass_mean_size(),
            aspect_ratio: design.aspect_ratio,
            density: design.particle_density,
        };
        let criteria = design.contact.criteria(&particle);
        let zone_area = zone_areas(&design.evaporator);
        let half_gap = 0.5 * design.evaporator.fin_gap();
        let zone_capacity = zone_area.map(|area| design.deposit_density * area * half_gap);
        Ok(LumpedExchanger {
            design,
            particle,
            criteria,
            zone_area,
            zone_capacity,
        })
    }

    /// Deposition and removal rates and the deposit-independent part of the heat balance.
    pub fn operating_point(&self, c: &Conditions) -> OperatingPoint {
        let d = &self.design;
        let geo = &d.evaporator;
        let gas = GasProperties::of_air(c.gas_temperature, d.pressure);
        let cold = GasProperties::of_air(c.cold_temperature, d.pressure);
        let u = c.gas_velocity;
        let impacts = ImpactModel::new(self, &gas, u);
        let center = impacts.center(self);
        let edge = impacts.edge(self);

        // Fraction of the passing dust each row catches, per zone (frontal area shares).
        let frontal = geo.fin_side * geo.fin_pitch;
        let center_share = geo.tube_diameter * geo.fin_gap() / frontal;
        let edge_width = match geo.fin_type {
            FinType::Rectangular => geo.fin_side,
            FinType::H => geo.fin_side - geo.slot_width,
        };
        let edge_share = geo.fin_thickness * edge_width / frontal;
        let caught = [
            center.efficiency * center.sticking * center_share,
            edge.efficiency * edge.sticking * edge_share,
        ];
        let per_row = (caught[CENTER] + caught[EDGE]).min(1.0);
        let rows = geo.rows as f64;
        // Σ_{r<n} (1 − f)^r = (1 − (1 − f)^n)/f, evaluated without cancellation.
        let rows_in_series = if per_row > 1e-12 {
            -(rows * (-per_row).ln_1p()).exp_m1() / per_row
        } else {
            rows
        };
        let dust_flow = c.dust_concentration * u * geo.face_area();
        let deposition_rate = caught.map(|f| dust_flow * f * rows_in_series);

        let max_velocity = u / geo.free_area_ratio(0.0);
        let shear = wall_shear_stress(gas.density, max_velocity, gas.viscosity, geo.fin_side);
        let removal_rate = [d.removal_coefficient * shear; ZONES];

        let gas_film_coefficient = side_film_coefficient(d, geo, &gas, u);
        let cold_geo = &d.condenser;
        let cold_film = side_film_coefficient(d, cold_geo, &cold, c.cold_velocity);
        let hot_capacity = gas.density * u * geo.face_area() * gas.heat_capacity;
        let cold_capacity =
            cold.density * c.cold_velocity * cold_geo.face_area() * cold.heat_capacity;
        let condenser_effectiveness = side_row_effectiveness(d, cold_geo, cold_film, cold_capacity);
        OperatingPoint {
            deposition_rate,
            removal_rate,
            sticking_fraction: center.sticking,
            collision_efficiency: center.efficiency,
            impact_velocity: center.impact_speed,
            gas,
            gas_velocity: u,
            gas_temperature: c.gas_temperature,
            cold_temperature: c.cold_temperature,
            gas_film_coefficient,
            condenser_effectiveness,
            hot_capacity,
            cold_capacity,
        }
    }

    /// Heat balance, fouling resistance, thickness and pressure drop with `zone_mass` (kg per zone)
    /// on the gas side, rows alike (MODEL.md §7–8).
    pub fn heat(&self, op: &OperatingPoint, zone_mass: &[f64; ZONES]) -> HeatState {
        let d = &self.design;
        let geo = &d.evaporator;
        let half_gap = 0.5 * geo.fin_gap();
        let thickness: [f64; ZONES] = std::array::from_fn(|z| {
            deposit_thickness(zone_mass[z], d.deposit_density, self.zone_area[z])
                .clamp(0.0, half_gap)
        });
        let resistance = thickness.map(|t| fouling_resistance(t, d.deposit_conductivity));
        let total_area: f64 = self.zone_area.iter().sum();
        let area_mean = |f: &dyn Fn(usize) -> f64| {
            (0..ZONES).map(|z| self.zone_area[z] * f(z)).sum::<f64>() / total_area
        };
        let mean_resistance = area_mean(&|z| resistance[z]);
        let fouled_film =
            area_mean(&|z| fouled_film_coefficient(op.gas_film_coefficient, resistance[z]));
        let evaporator_effectiveness = side_row_effectiveness(d, geo, fouled_film, op.hot_capacity);
        let row_resistance = d.heat_pipe_resistance / geo.tubes_per_row as f64;
        let e0 = row_effectiveness(
            evaporator_effectiveness,
            op.condenser_effectiveness,
            op.hot_capacity,
            op.cold_capacity,
            row_resistance,
        );
        let c_min = op.hot_capacity.min(op.cold_capacity);
        let c_max = op.hot_capacity.max(op.cold_capacity);
        let ratio = if c_max > 0.0 { c_min / c_max } else { 0.0 };
        let effectiveness = counterflow_effectiveness(e0, geo.rows, ratio);
        let balance = heat_balance(
            effectiveness,
            op.hot_capacity,
            op.cold_capacity,
            op.gas_temperature,
            op.cold_temperature,
        );
        let mean_thickness =
            deposit_thickness(zone_mass.iter().sum(), d.deposit_density, total_area);
        let max_velocity = op.gas_velocity / geo.free_area_ratio(mean_thickness);
        HeatState {
            balance,
            fouling_resistance: mean_resistance,
            thickness,
            pressure_drop: pressure_drop(geo, max_velocity, op.gas.density, op.gas.viscosity),
        }
    }
}

/// Clean film coefficient of one side at face velocity `velocity` (m/s), W/(m²·K).
fn side_film_coefficient(
    d: &ExchangerDesign,
    geo: &BankGeometry,
    gas: &GasProperties,
    velocity: f64,
) -> f64 {
    let max_velocity = velocity / geo.free_area_ratio(0.0);
    film_coefficient(
        geo,
        max_velocity,
        gas.density,
        gas.viscosity,
        gas.conductivity,
        gas.prandtl(),
        d.slot_heat_transfer_factor,
    )
}

/// Effectiveness of one row on one stream, ε = 1 − exp(−η_o h A / C) with the fin efficiency taken
/// at the (possibly fouled) film coefficient `film` (W/(m²·K)), `capacity` in W/K (MODEL.md §8).
/// Zero when the stream does not flow.
fn side_row_effectiveness(
    d: &ExchangerDesign,
    geo: &BankGeometry,
    film: f64,
    capacity: f64,
) -> f64 {
    if capacity <= 0.0 || film <= 0.0 {
        return 0.0;
    }
    let total_area = geo.total_area();
    let eta_o = surface_efficiency(
        geo.fin_area() / total_area,
        fin_efficiency(geo, film, d.fin_conductivity),
    );
    let row_area = total_area / geo.rows as f64;
    side_effectiveness(eta_o * film * row_area / capacity)
}

/// Receiving area per zone of the evaporator, m² (see the module's zone closures).
fn zone_areas(geo: &BankGeometry) -> [f64; ZONES] {
    let d = geo.tube_diameter;
    let spots = geo.pipes() * geo.fins_per_pipe();
    let pipe_front = PI * d / 2.0 * geo.fin_gap();
    let fin_band = match geo.fin_type {
        FinType::Rectangular => d * (geo.fin_side - d),
        FinType::H => 0.0,
    };
    let center = spots * (pipe_front + fin_band);
    [center, (geo.total_area() - center).max(1e-9)]
}

/// Geometric consistency of the design (each value is within its own bounds already).
fn check_geometry(d: &ExchangerDesign) -> Result<(), String> {
    for geo in [&d.evaporator, &d.condenser] {
        if geo.fin_thickness >= geo.fin_pitch {
            return Err(format!(
                "fin_thickness = {} m must be below fin_pitch = {} m (no gap between fins)",
                geo.fin_thickness, geo.fin_pitch
            ));
        }
        if geo.tube_diameter >= geo.fin_side {
            return Err(format!(
                "tube_outer_diameter = {} m must be below fin_side = {} m (pipes would touch)",
                geo.tube_diameter, geo.fin_side
            ));
        }
        if geo.fin_type == FinType::H && geo.slot_width >= geo.tube_diameter {
            return Err(format!(
                "slot_width = {} m must be below tube_outer_diameter = {} m (the H fin would fall apart)",
                geo.slot_width, geo.tube_diameter
            ));
        }
    }
    Ok(())
}

/// Collision efficiency, impact speed and sticking fraction of one collector.
struct Impact {
    efficiency: f64,
    impact_speed: f64,
    sticking: f64,
}

/// The mean fiber's impact on the collectors at one gas state.
struct ImpactModel {
    /// Stokes number per metre of collector diameter times D (Stk·D), m.
    stokes_length: f64,
    velocity: f64,
    spread: f64,
}

impl ImpactModel {
    fn new(ex: &LumpedExchanger, gas: &GasProperties, velocity: f64) -> Self {
        let dv = ex.particle.equivalent_diameter();
        let re = particle_reynolds(gas.density, velocity, dv, gas.viscosity);
        let stokes_length = drag_correction(re)
            * stokes_number(ex.particle.density, dv, velocity, gas.viscosity, 1.0);
        ImpactModel {
            stokes_length,
            velocity,
            spread: ex.design.turbulence_intensity * velocity,
        }
    }

    fn on(
        &self,
        ex: &LumpedExchanger,
        capture_diameter: f64,
        deceleration_diameter: f64,
    ) -> Impact {
        let efficiency = collision_efficiency(self.stokes_length / capture_diameter);
        let impact_speed =
            self.velocity * impact_speed_ratio(self.stokes_length / deceleration_diameter);
        let sticking = sticking_fraction(efficiency, &ex.criteria, impact_speed, self.spread);
        Impact {
            efficiency,
            impact_speed,
            sticking,
        }
    }

    fn center(&self, ex: &LumpedExchanger) -> Impact {
        let geo = &ex.design.evaporator;
        let deceleration = match geo.fin_type {
            FinType::Rectangular => geo.tube_diameter,
            FinType::H => geo.slot_width,
        };
        self.on(ex, geo.tube_diameter, deceleration)
    }

    fn edge(&self, ex: &LumpedExchanger) -> Impact {
        let t = ex.design.evaporator.fin_thickness;
        self.on(ex, t, t)
    }
}
