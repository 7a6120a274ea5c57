//! Where and how fast fibers hit a tube: Stokes number, Israel–Rosner collision efficiency, the
//! stagnation-line impact speed and the turbulence-smoothed sticking fraction (MODEL.md §5).

use std::sync::OnceLock;

/// Critical Stokes number of potential flow onto a cylinder: below it no particle touches.
pub const CRITICAL_STOKES: f64 = 0.125;

/// Stokes number on a collector of diameter `collector_diameter` (m):
/// Stk = ρ_p d_v² U / (9 μ D) (MODEL.md §5). Densities kg/m³, `equivalent_diameter` m, `velocity`
/// m/s, `viscosity` Pa·s.
pub fn stokes_number(
    particle_density: f64,
    equivalent_diameter: f64,
    velocity: f64,
    viscosity: f64,
    collector_diameter: f64,
) -> f64 {
    particle_density * equivalent_diameter.powi(2) * velocity
        / (9.0 * viscosity * collector_diameter)
}

/// Particle Reynolds number Re = ρ_g U d_v / μ (MODEL.md §5).
pub fn particle_reynolds(
    gas_density: f64,
    velocity: f64,
    equivalent_diameter: f64,
    viscosity: f64,
) -> f64 {
    gas_density * velocity * equivalent_diameter / viscosity
}

/// Non-Stokes drag correction c_Re = 18 Re⁻¹ [Re^{1/3} − √6 arctan(Re^{1/3}/√6)] (MODEL.md §5),
/// so that Stk_eff = c_Re Stk. Tends to 1 as Re → 0; the series is used below Re = 1e-3 where the
/// closed form cancels.
pub fn drag_correction(reynolds: f64) -> f64 {
    let re = reynolds.max(0.0);
    // glibc pow is several times cheaper than the soft cbrt on this hot path.
    let cube_root = re.powf(1.0 / 3.0);
    if cube_root < 0.1 {
        let r23 = cube_root * cube_root;
        let r43 = r23 * r23;
        return 1.0 - r23 / 10.0 + r43 / 84.0 - r43 * r23 / 648.0;
    }
    let root6 = 6f64.sqrt();
    18.0 / re * (cube_root - root6 * (cube_root / root6).atan())
}

/// Israel–Rosner collision efficiency of potential flow onto a cylinder (MODEL.md §5):
/// η = [1 + 1.25/x − 0.014/x² + 0.508e−4/x³]⁻¹, x = Stk_eff − 1/8, η = 0 for Stk_eff ≤ 1/8.
pub fn collision_efficiency(effective_stokes: f64) -> f64 {
    let x = effective_stokes - CRITICAL_STOKES;
    if x <= 0.0 || !x.is_finite() {
        return if effective_stokes.is_infinite() {
            1.0
        } else {
            0.0
        };
    }
    1.0 / (1.0 + 1.25 / x - 0.014 / (x * x) + 0.508e-4 / (x * x * x))
}

/// Impact speed on the stagnation line as a fraction of the approach velocity, V_imp/U, from the
/// 1-D equation of motion in the potential flow ahead of a cylinder, u = U(1 − R²/x²), with
/// linear drag of relaxation number `effective_stokes` (MODEL.md §5). Integrated by RK4 from 50
/// radii upstream; 0 when the particle does not reach the wall. Used to build the table of
/// [`impact_speed_ratio`] and to test it.
pub fn integrate_impact_speed_ratio(effective_stokes: f64) -> f64 {
    integrate_stagnation_line(effective_stokes, 0.02)
}

/// RK4 along the stagnation line with the step limited to `resolution` times the particle
/// relaxation time and times the time to cover the local distance to the wall (which sets the gas
/// velocity gradient); the crossing of the wall is interpolated linearly.
fn integrate_stagnation_line(stk: f64, resolution: f64) -> f64 {
    if stk <= CRITICAL_STOKES {
        return 0.0;
    }
    // State: distance ξ from the tube axis in radii, particle speed v towards the tube in U.
    let rhs = |xi: f64, v: f64| (-v, ((1.0 - 1.0 / (xi * xi)) - v) / stk);
    let mut xi: f64 = 50.0;
    let mut v: f64 = 1.0 - 1.0 / (xi * xi);
    let mut time = 0.0;
    while time < 2000.0 {
        let gap_time = (xi - 1.0 + 1e-3) / v.max(1e-3);
        let dt = resolution * stk.min(gap_time);
        let (a1, b1) = rhs(xi, v);
        let (a2, b2) = rhs(xi + 0.5 * dt * a1, v + 0.5 * dt * b1);
        let (a3, b3) = rhs(xi + 0.5 * dt * a2, v + 0.5 * dt * b2);
        let (a4, b4) = rhs(xi + dt * a3, v + dt * b3);
        let xi_next = xi + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4);
        let v_next = v + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4);
        if xi_next <= 1.0 {
            let fraction = (xi - 1.0) / (xi - xi_next);
            return (v + fraction * (v_next - v)).max(0.0);
        }
        xi = xi_next;
        v = v_next;
        time += dt;
        if v < 1e-10 {
            // Stopped short of the wall (Stk_eff just above 1/8): the impact speed is nil.
            return 0.0;
        }
    }
    0.0
}

/// Tabulation grid of [`impact_speed_ratio`]: q = ln(Stk_eff − 1/8) from ln 1e-4 to ln 1e4.
const TABLE_POINTS: usize = 161;
const TABLE_Q_MIN: f64 = -9.210_340_371_976_184; // ln 1e-4
const TABLE_Q_MAX: f64 = 9.210_340_371_976_184; // ln 1e4

fn impact_speed_table() -> &'static [f64; TABLE_POINTS] {
    // A static array, not a heap allocation: hosts that unload the library after every instance
    // (fmpy does) lose nothing.
    static TABLE: OnceLock<[f64; TABLE_POINTS]> = OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let q =
                TABLE_Q_MIN + (TABLE_Q_MAX - TABLE_Q_MIN) * i as f64 / (TABLE_POINTS - 1) as f64;
            integrate_impact_speed_ratio(CRITICAL_STOKES + q.exp())
        })
    })
}

/// V_imp/U on the stagnation line (MODEL.md §5): the integration of
/// [`integrate_impact_speed_ratio`] tabulated once per process over ln(Stk_eff − 1/8) and
/// interpolated linearly; → 0 as Stk_eff → 1/8, → 1 as Stk_eff → ∞.
pub fn impact_speed_ratio(effective_stokes: f64) -> f64 {
    let excess = effective_stokes - CRITICAL_STOKES;
    if excess <= 0.0 || excess.is_nan() {
        return 0.0;
    }
    let table = impact_speed_table();
    let q = excess.ln();
    if q <= TABLE_Q_MIN {
        return table[0] * excess / TABLE_Q_MIN.exp();
    }
    if q >= TABLE_Q_MAX {
        let deficit = 1.0 - table[TABLE_POINTS - 1];
        return 1.0 - deficit * TABLE_Q_MAX.exp() / excess;
    }
    let position = (q - TABLE_Q_MIN) / (TABLE_Q_MAX - TABLE_Q_MIN) * (TABLE_POINTS - 1) as f64;
    let i = (position as usize).min(TABLE_POINTS - 2);
    let t = position - i as f64;
    table[i] + t * (table[i + 1] - table[i])
}

/// Schiller–Naumann drag factor f = 1 + 0.15 Re^0.687 relative to Stokes drag (MODEL.md §5
/// "non-Stokes drag"), used where the local relative Reynolds number is known.
pub fn schiller_naumann(reynolds: f64) -> f64 {
    1.0 + 0.15 * reynolds.max(0.0).powf(0.687)
}

/// Terminal settling speed in still gas, v = g τ_p / f(Re_s), τ_p = ρ_p d_v²/(18 μ), solved by
/// fixed-point iteration on the Schiller–Naumann factor (MODEL.md §6 "gravity settling").
/// Densities kg/m³, `equivalent_diameter` m, `viscosity` Pa·s; returns m/s.
pub fn settling_velocity(
    particle_density: f64,
    equivalent_diameter: f64,
    gas_density: f64,
    viscosity: f64,
) -> f64 {
    const GRAVITY: f64 = 9.806_65;
    let stokes_speed =
        GRAVITY * particle_density * equivalent_diameter.powi(2) / (18.0 * viscosity);
    let mut speed = stokes_speed;
    for _ in 0..60 {
        let reynolds = gas_density * speed * equivalent_diameter / viscosity;
        let next = stokes_speed / schiller_naumann(reynolds);
        // Average successive iterates: the map is monotone decreasing, so this converges.
        let next = 0.5 * (speed + next);
        if (next - speed).abs() <= 1e-13 * stokes_speed {
            return next;
        }
        speed = next;
    }
    speed
}

/// Complementary error function, Chebyshev fit with fractional error below 1.2e-7 everywhere
/// (Numerical Recipes, `erfcc`).
pub fn erfc(x: f64) -> f64 {
    let z = x.abs();
    let t = 1.0 / (1.0 + 0.5 * z);
    let poly = -z * z - 1.265_512_23
        + t * (1.000_023_68
            + t * (0.374_091_96
                + t * (0.096_784_18
                    + t * (-0.186_288_06
                        + t * (0.278_868_07
                            + t * (-1.135_203_98
                                + t * (1.488_515_87 + t * (-0.822_152_23 + t * 0.170_872_77))))))));
    let r = t * poly.exp();
    if x >= 0.0 {
        r
    } else {
        2.0 - r
    }
}

/// Standard normal cumulative distribution Φ(z).
pub fn normal_cdf(z: f64) -> f64 {
    0.5 * erfc(-z / std::f64::consts::SQRT_2)
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    #[test]
    fn drag_correction_tends_to_stokes_and_is_continuous_at_the_series_switch() {
        assert_relative_eq!(drag_correction(0.0), 1.0);
        let below = drag_correction(1e-3 * (1.0 - 1e-9));
        let above = drag_correction(1e-3 * (1.0 + 1e-9));
        assert_relative_eq!(below, above, max_relative = 1e-9);
        assert!(drag_correction(30.0) < 0.6 && drag_correction(30.0) > 0.45);
    }

    #[test]
    fn collision_efficiency_limits() {
        assert_eq!(collision_efficiency(0.1), 0.0);
        assert_eq!(collision_efficiency(0.125), 0.0);
        assert!(collision_efficiency(0.2) > 0.0);
        assert_relative_eq!(collision_efficiency(1e6), 1.0, epsilon = 1e-5);
        let values: Vec<f64> = [0.13, 0.2, 0.5, 1.0, 3.0, 10.0, 100.0]
            .iter()
            .map(|&s| collision_efficiency(s))
            .collect();
        assert!(values.windows(2).all(|w| w[1] > w[0]), "{values:?}");
    }

    #[test]
    fn impact_speed_table_agrees_with_the_integration() {
        for stk in [
            0.126, 0.13, 0.2, 0.37, 0.8, 1.7, 4.2, 9.9, 33.0, 250.0, 4000.0,
        ] {
            assert_relative_eq!(
                impact_speed_ratio(stk),
                integrate_impact_speed_ratio(stk),
                epsilon = 2e-3
            );
        }
    }

    #[test]
    fn stagnation_line_integration_is_converged() {
        for stk in [0.13, 0.2, 0.5, 1.0, 3.0, 10.0, 100.0, 1e4] {
            let default = integrate_impact_speed_ratio(stk);
            let fine = integrate_stagnation_line(stk, 0.002);
            assert_relative_eq!(default, fine, epsilon = 2e-5);
        }
    }

    #[test]
    fn impact_speed_ratio_limits_and_monotone() {
        assert_eq!(impact_speed_ratio(0.1), 0.0);
        assert!(impact_speed_ratio(0.1251) < 1e-3);
        assert!(impact_speed_ratio(1e7) > 0.9999);
        let values: Vec<f64> = (0..200)
            .map(|i| impact_speed_ratio(0.125 * 1.08f64.powi(i)))
            .collect();
        assert!(values.windows(2).all(|w| w[1] >= w[0]));
        assert!(values.iter().all(|v| (0.0..=1.0).contains(v)));
    }

    #[test]
    fn settling_velocity_is_stokes_for_fine_particles_and_balances_drag() {
        let (rho_p, rho_g, mu) = (500.0, 1.0, 2.0e-5);
        let fine = settling_velocity(rho_p, 10e-6, rho_g, mu);
        assert_relative_eq!(
            fine,
            9.806_65 * rho_p * 1e-10 / (18.0 * mu),
            max_relative = 1e-3
        );
        let d = 216e-6;
        let v = settling_velocity(rho_p, d, rho_g, mu);
        let re = rho_g * v * d / mu;
        assert_relative_eq!(
            v * schiller_naumann(re),
            9.806_65 * rho_p * d * d / (18.0 * mu),
            max_relative = 1e-9
        );
    }

    #[test]
    fn normal_cdf_values() {
        assert_relative_eq!(normal_cdf(0.0), 0.5, epsilon = 1e-7);
        assert_relative_eq!(normal_cdf(1.0), 0.841_344_746, epsilon = 1e-7);
        assert_relative_eq!(normal_cdf(-2.0), 0.022_750_132, epsilon = 1e-7);
    }
}
