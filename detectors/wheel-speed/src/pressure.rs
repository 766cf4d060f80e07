//! The tyre model's radius change against pressure, tabulated for inversion: the pressure
//! change a measured radius change means.

use itpms_core::{Axle, VehicleDescription};

/// Pressure fractions of the table: `LOWEST + STEP i`, from 20 % to 120 % of placard.
const LOWEST: f64 = 0.2;
const STEP: f64 = 0.025;
const POINTS: usize = 41;

/// The relative radius change of one axle's tyre at pressure fractions from 0.2 to 1.2 of
/// placard (static load), from the vehicle description's tyre model: the radius shrinks
/// faster than in proportion to the loss (the deflection goes as the inverse of the
/// pressure-borne stiffness), so a proportional rule calibrated at 20 % reads a 15 % loss
/// as 14.2 % and a 25 % loss as 26.6 % on the default car.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureCurve {
    radius_change: [f64; POINTS],
}

impl PressureCurve {
    /// The curve of `axle` of `vehicle`; `None` when the tyre model gives no radius that
    /// rises with pressure over the whole table.
    pub fn of(vehicle: &VehicleDescription, axle: Axle) -> Option<Self> {
        let mut radius_change = [0.0; POINTS];
        for (i, r) in radius_change.iter_mut().enumerate() {
            *r = vehicle.radius_change(axle, LOWEST + STEP * i as f64);
        }
        let rising = radius_change.iter().all(|r| r.is_finite())
            && radius_change
                .iter()
                .zip(radius_change.iter().skip(1))
                .all(|(a, b)| b > a);
        rising.then_some(PressureCurve { radius_change })
    }

    /// The relative pressure change (-0.2 = 20 % below placard) whose radius change is
    /// `radius_change` (fraction, negative = smaller), with the local slope (pressure per
    /// radius) for carrying a spread through; linear beyond the table's ends. NaN in, NaN
    /// out.
    pub fn pressure_change(&self, radius_change: f64) -> (f64, f64) {
        if !radius_change.is_finite() {
            return (f64::NAN, f64::NAN);
        }
        let r = &self.radius_change;
        // The segment holding the value (the end segments beyond the ends).
        let i = r
            .partition_point(|&x| x < radius_change)
            .clamp(1, POINTS - 1);
        let (Some(&r0), Some(&r1)) = (r.get(i - 1), r.get(i)) else {
            return (f64::NAN, f64::NAN);
        };
        let slope = STEP / (r1 - r0);
        let fraction = LOWEST + STEP * (i - 1) as f64 + (radius_change - r0) * slope;
        (fraction - 1.0, slope)
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    #[test]
    fn inverts_the_tyre_model() {
        let v = VehicleDescription::default();
        let curve = PressureCurve::of(&v, Axle::Front).unwrap();
        for fraction in [0.5, 0.7375, 0.75, 0.8, 0.85, 0.9, 1.0, 1.1] {
            let r = v.radius_change(Axle::Front, fraction);
            let (p, slope) = curve.pressure_change(r);
            assert!((p - (fraction - 1.0)).abs() < 2e-4, "{fraction}: {p}");
            // The slope is the inverse of the model's derivative.
            let h = 1e-4;
            let d = (v.radius_change(Axle::Front, fraction + h)
                - v.radius_change(Axle::Front, fraction - h))
                / (2.0 * h);
            assert!((slope * d - 1.0).abs() < 0.05, "{fraction}: {slope} {d}");
        }
        assert!(curve.pressure_change(f64::NAN).0.is_nan());
        // Beyond the ends: continued along the end segments, monotone.
        let (low, _) = curve.pressure_change(-0.5);
        let (high, _) = curve.pressure_change(0.5);
        assert!(low < -0.8 && high > 0.2);
    }
}
