//! Tyre model: vertical stiffness and effective rolling radius from inflation pressure and
//! wheel load (DOMAIN.md 5, thesis 5.2.4).
//!
//! - Vertical stiffness is close to proportional to the gauge pressure, plus a small share
//!   the carcass carries at zero pressure:
//!   `kt(p) = kt_ref (c + (1 - c) p / p_ref)`.
//! - Deflection under load `d = Fz / kt`.
//! - Effective rolling radius `r_e = r0 - (d_ref + s(p) (Fz - Fz_ref)) / 3`: at the tyre's
//!   reference load `Fz_ref` the radius follows the deflection (`d_ref = Fz_ref / kt(p)`);
//!   around it, the load sensitivity `dr_e/dFz = s(p) / 3` with
//!   `s(p) = (p / p_ref)^gamma / kt_ref`. A radial tyre's belt makes its rolling radius less
//!   sensitive to load when it is under-inflated (Yanase 2005, thesis 2.2.5 and Fig. 2.14-2.16;
//!   Sumitomo's load-sensitivity method rests on it): `gamma > 0`. The default `gamma = 0.5`
//!   (about 11 % less sensitivity at -20 % pressure) is an assumed value for a passenger radial
//!   tyre; users with measured tyre data set their own. `gamma = -1` with no carcass share
//!   gives the bias-ply law `r_e = r0 - Fz / (3 kt)`, under which added load and uniform
//!   deflation cannot be told apart from wheel speeds alone.
//!
//! With the default corner (about 3.9 kN static) a -20 % pressure loss shrinks `r_e` by about
//! 0.5 %, as does about 100 kg more on that corner (1.6 mm): load is the main confounder of
//! radius methods.

use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Standard gravity, m/s^2.
pub const STANDARD_GRAVITY_MPS2: f64 = 9.80665;
/// Standard atmospheric pressure, Pa.
pub const STANDARD_ATMOSPHERE_PA: f64 = 101_325.0;

/// Tyre parameters as given, not yet checked. `Default` is a 205/55 R16 passenger tyre at a
/// 230 kPa placard pressure with the thesis's 200 kN/m vertical stiffness.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TyreParams {
    /// Unloaded radius r0, m.
    pub unloaded_radius_m: f64,
    /// Gauge pressure at which `reference_stiffness_n_per_m` holds (placard), Pa.
    pub reference_pressure_pa: f64,
    /// Vertical stiffness at the reference pressure, N/m.
    pub reference_stiffness_n_per_m: f64,
    /// Share of the reference stiffness the carcass keeps at zero pressure, in [0, 1).
    pub carcass_fraction: f64,
    /// Effective rolling radius loss per unit of deflection (about 1/3).
    pub radius_deflection_ratio: f64,
    /// Load at which the radius follows the deflection exactly, N.
    pub reference_load_n: f64,
    /// Exponent `gamma` of the pressure ratio in the load sensitivity (positive: an
    /// under-inflated tyre's radius moves less with load), in [-2, 2].
    pub load_sensitivity_pressure_exponent: f64,
}

impl Default for TyreParams {
    fn default() -> Self {
        TyreParams {
            unloaded_radius_m: 0.316,
            reference_pressure_pa: 230_000.0,
            reference_stiffness_n_per_m: 200_000.0,
            carcass_fraction: 0.05,
            radius_deflection_ratio: 1.0 / 3.0,
            reference_load_n: 3900.0,
            load_sensitivity_pressure_exponent: 0.5,
        }
    }
}

impl TyreParams {
    /// Validates the parameters.
    pub fn check(self) -> Result<Tyre, Error> {
        Error::check_positive("unloaded_radius_m", self.unloaded_radius_m)?;
        Error::check_positive("reference_pressure_pa", self.reference_pressure_pa)?;
        Error::check_positive(
            "reference_stiffness_n_per_m",
            self.reference_stiffness_n_per_m,
        )?;
        Error::check_range("carcass_fraction", self.carcass_fraction, 0.0, 0.99)?;
        Error::check_range(
            "radius_deflection_ratio",
            self.radius_deflection_ratio,
            0.0,
            1.0,
        )?;
        Error::check_positive("reference_load_n", self.reference_load_n)?;
        Error::check_range(
            "load_sensitivity_pressure_exponent",
            self.load_sensitivity_pressure_exponent,
            -2.0,
            2.0,
        )?;
        Ok(Tyre { params: self })
    }
}

/// A validated tyre.
///
/// ```
/// use itpms_core::model::{TyreParams, STANDARD_GRAVITY_MPS2};
/// let tyre = TyreParams::default().check()?;
/// let load_n = 395.0 * STANDARD_GRAVITY_MPS2; // default quarter car: ms + mus
/// let r_nominal = tyre.effective_rolling_radius_m(230e3, load_n);
/// let r_deflated = tyre.effective_rolling_radius_m(0.8 * 230e3, load_n);
/// let change = r_deflated / r_nominal - 1.0;
/// assert!(change < -0.004 && change > -0.006); // about -0.5 %
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tyre {
    params: TyreParams,
}

impl Tyre {
    /// The parameters.
    pub fn params(&self) -> &TyreParams {
        &self.params
    }

    /// Vertical stiffness at gauge pressure `pressure_pa` (negative pressures count as 0), N/m.
    /// NaN in gives NaN out.
    pub fn vertical_stiffness_n_per_m(&self, pressure_pa: f64) -> f64 {
        let p = &self.params;
        let ratio = pressure_pa.max(0.0) / p.reference_pressure_pa;
        let ratio = if pressure_pa.is_nan() {
            f64::NAN
        } else {
            ratio
        };
        p.reference_stiffness_n_per_m * (p.carcass_fraction + (1.0 - p.carcass_fraction) * ratio)
    }

    /// The gauge pressure that gives vertical stiffness `kt`, Pa (inverse of
    /// [`vertical_stiffness_n_per_m`](Self::vertical_stiffness_n_per_m) above zero pressure).
    pub fn pressure_for_stiffness_pa(&self, stiffness_n_per_m: f64) -> f64 {
        let p = &self.params;
        let ratio = (stiffness_n_per_m / p.reference_stiffness_n_per_m - p.carcass_fraction)
            / (1.0 - p.carcass_fraction);
        ratio * p.reference_pressure_pa
    }

    /// Static deflection under wheel load `load_n` (negative loads count as 0), m.
    pub fn deflection_m(&self, pressure_pa: f64, load_n: f64) -> f64 {
        let load = if load_n.is_nan() {
            f64::NAN
        } else {
            load_n.max(0.0)
        };
        load / self.vertical_stiffness_n_per_m(pressure_pa)
    }

    /// Load sensitivity of the effective rolling radius at gauge pressure `pressure_pa`,
    /// `dr_e/dFz`, m/N (pressures below 5 % of the reference count as 5 %).
    pub fn load_sensitivity_m_per_n(&self, pressure_pa: f64) -> f64 {
        let p = &self.params;
        let ratio = (pressure_pa / p.reference_pressure_pa).max(0.05);
        let ratio = if pressure_pa.is_nan() {
            f64::NAN
        } else {
            ratio
        };
        p.radius_deflection_ratio * libm::pow(ratio, p.load_sensitivity_pressure_exponent)
            / p.reference_stiffness_n_per_m
    }

    /// Effective rolling radius at gauge pressure `pressure_pa` under wheel load `load_n`
    /// (negative loads count as 0), m.
    pub fn effective_rolling_radius_m(&self, pressure_pa: f64, load_n: f64) -> f64 {
        self.radius_law(pressure_pa).radius_m(load_n)
    }

    /// The effective rolling radius as a function of the load at gauge pressure
    /// `pressure_pa`: the pressure's terms computed once for a caller that evaluates many
    /// loads at one pressure (a simulator's every step).
    pub fn radius_law(&self, pressure_pa: f64) -> RadiusLaw {
        let p = &self.params;
        RadiusLaw {
            at_reference_load_m: p.unloaded_radius_m
                - p.radius_deflection_ratio * self.deflection_m(pressure_pa, p.reference_load_n),
            sensitivity_m_per_n: self.load_sensitivity_m_per_n(pressure_pa),
            reference_load_n: p.reference_load_n,
        }
    }
}

/// A tyre's effective rolling radius at one pressure, linear in the wheel load
/// ([`Tyre::radius_law`]).
///
/// ```
/// use itpms_core::model::TyreParams;
///
/// let tyre = TyreParams::default().check()?;
/// let law = tyre.radius_law(230e3);
/// assert_eq!(law.radius_m(4000.0), tyre.effective_rolling_radius_m(230e3, 4000.0));
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiusLaw {
    /// The radius at the tyre's reference load, m.
    pub at_reference_load_m: f64,
    /// `dr_e/dFz`, m/N.
    pub sensitivity_m_per_n: f64,
    /// The tyre's reference load, N.
    pub reference_load_n: f64,
}

impl RadiusLaw {
    /// The effective rolling radius under wheel load `load_n` (negative loads count as 0), m.
    pub fn radius_m(&self, load_n: f64) -> f64 {
        let load = if load_n.is_nan() {
            f64::NAN
        } else {
            load_n.max(0.0)
        };
        self.at_reference_load_m - self.sensitivity_m_per_n * (load - self.reference_load_n)
    }
}

/// Gauge pressure of a tyre whose air (constant volume) moves from temperature `from_k` to
/// `to_k`, given gauge pressure `pressure_pa` at `from_k` (ideal gas, standard atmosphere).
pub fn gauge_pressure_at_temperature(pressure_pa: f64, from_k: f64, to_k: f64) -> f64 {
    (pressure_pa + STANDARD_ATMOSPHERE_PA) * to_k / from_k - STANDARD_ATMOSPHERE_PA
}

#[cfg(test)]
mod tests {
    extern crate std;
    use super::*;
    use crate::model::QuarterCarParams;
    use std::println;
    use std::string::ToString;

    #[test]
    fn minus_20_percent_pressure_shrinks_radius_about_half_a_percent() {
        let tyre = TyreParams::default().check().unwrap();
        let load = QuarterCarParams::default().static_tyre_load_n();
        assert!((load - 3873.6).abs() < 1.0, "{load}");
        let r0 = tyre.effective_rolling_radius_m(230e3, load);
        let r1 = tyre.effective_rolling_radius_m(184e3, load);
        let change = r1 / r0 - 1.0;
        // Closed form: kt(0.8 p) = kt_ref (0.05 + 0.95 * 0.8) = 0.81 kt_ref; the radius is
        // r0 - (F_ref / kt + (p / p_ref)^0.5 (F - F_ref) / kt_ref) / 3.
        let radius = |kt_ratio: f64, p_ratio: f64| {
            0.316 - (3900.0 / (kt_ratio * 200e3) + p_ratio.sqrt() * (load - 3900.0) / 200e3) / 3.0
        };
        let expected = radius(0.81, 0.8) / radius(1.0, 1.0) - 1.0;
        assert!((change - expected).abs() < 1e-12, "{change} vs {expected}");
        println!("radius change at -20 % pressure: {:.3} %", change * 100.0);
        assert!(change < -0.0045 && change > -0.0055, "{change}");
    }

    #[test]
    fn load_moves_radius_like_pressure() {
        let tyre = TyreParams::default().check().unwrap();
        let base = 3873.6;
        let extra = 100.0 * STANDARD_GRAVITY_MPS2;
        let dr = tyre.effective_rolling_radius_m(230e3, base)
            - tyre.effective_rolling_radius_m(230e3, base + extra);
        assert!((dr - extra / 200e3 / 3.0).abs() < 1e-12);
        assert!((dr - 1.6e-3).abs() < 0.05e-3, "{dr}");
    }

    #[test]
    fn deflated_radial_tyre_is_less_load_sensitive() {
        let tyre = TyreParams::default().check().unwrap();
        let s0 = tyre.load_sensitivity_m_per_n(230e3);
        let s1 = tyre.load_sensitivity_m_per_n(184e3);
        assert!((s0 - 1.0 / 3.0 / 200e3).abs() < 1e-18);
        assert!((s1 / s0 - 0.8f64.sqrt()).abs() < 1e-12, "{}", s1 / s0);
        // Numerical derivative of the radius agrees with the sensitivity.
        let d = (tyre.effective_rolling_radius_m(184e3, 3000.0)
            - tyre.effective_rolling_radius_m(184e3, 3100.0))
            / 100.0;
        assert!((d - s1).abs() < 1e-15);
        assert!(tyre.load_sensitivity_m_per_n(f64::NAN).is_nan());
        assert!(tyre.load_sensitivity_m_per_n(-1.0).is_finite());
    }

    #[test]
    fn bias_ply_law_is_the_special_case() {
        let tyre = TyreParams {
            carcass_fraction: 0.0,
            load_sensitivity_pressure_exponent: -1.0,
            ..Default::default()
        }
        .check()
        .unwrap();
        for (p, f) in [(230e3, 3000.0), (184e3, 4500.0), (120e3, 3900.0)] {
            let kt = 200e3 * p / 230e3;
            let r = 0.316 - f / (3.0 * kt);
            assert!((tyre.effective_rolling_radius_m(p, f) - r).abs() < 1e-12);
        }
        let bad = TyreParams {
            load_sensitivity_pressure_exponent: 3.0,
            ..Default::default()
        };
        assert!(
            bad.check()
                .unwrap_err()
                .to_string()
                .contains("load_sensitivity_pressure_exponent")
        );
    }

    #[test]
    fn stiffness_is_invertible_and_nan_safe() {
        let tyre = TyreParams::default().check().unwrap();
        for p in [50e3, 184e3, 230e3, 300e3] {
            let k = tyre.vertical_stiffness_n_per_m(p);
            assert!((tyre.pressure_for_stiffness_pa(k) - p).abs() < 1e-6);
        }
        assert!(tyre.vertical_stiffness_n_per_m(f64::NAN).is_nan());
        assert!(tyre.deflection_m(230e3, f64::NAN).is_nan());
        assert_eq!(tyre.vertical_stiffness_n_per_m(-5.0), 0.05 * 200e3);
        assert!(
            TyreParams {
                carcass_fraction: 1.0,
                ..Default::default()
            }
            .check()
            .is_err()
        );
        assert!(
            TyreParams {
                unloaded_radius_m: 0.0,
                ..Default::default()
            }
            .check()
            .is_err()
        );
    }

    #[test]
    fn warm_up_raises_pressure_about_3_percent() {
        // Tyre air warming from 20 C to about 26 C: about +3 % gauge pressure at 230 kPa.
        let p = gauge_pressure_at_temperature(230e3, 293.15, 298.15);
        assert!(
            ((p + STANDARD_ATMOSPHERE_PA) / (230e3 + STANDARD_ATMOSPHERE_PA) - 298.15 / 293.15)
                .abs()
                < 1e-12
        );
        let rise = gauge_pressure_at_temperature(230e3, 293.15, 299.0) / 230e3 - 1.0;
        assert!(rise > 0.025 && rise < 0.035, "{rise}");
    }
}
