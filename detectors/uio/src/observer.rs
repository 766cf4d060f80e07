//! The reduced-order unknown input observer of one corner: the road under the wheel
//! reconstructed from the chassis acceleration (and the suspension deflection when fitted).
//!
//! ## Derivation
//!
//! The quarter car (DOMAIN.md 4) with states `x = [xs, xs', xus, xus']`, unknown input
//! `d = xr` and measurement `y = xs''` has `y = C x` with `C B = Bs kt / (ms mus) != 0`: the
//! road enters the measurement with relative degree one, so the standard rank condition of
//! an unknown input observer holds (`rank C B = rank B`). The second condition, that the
//! invariant zeros of `(A, B, C)` are stable, does not: `G(s) = s^2 (b1 s + b2) / A(s)` has
//! zeros at `0, 0, -ks/Bs`. The double zero at the origin is physical: accelerations never
//! tell the absolute height of the car (nor the road's mean level). An observer of order
//! `n - p = 3` whose error dynamics are those zeros is what remains; we move the double
//! zero to `-eps` (a leak that forgets the road below `eps`):
//!
//! - suspension deflection `delta = xs - xus` from the chassis force balance
//!   `ms y = -Bs delta' - ks delta`: `delta' = -(ms y + ks delta) / Bs (+ L (delta_m - delta))`,
//!   error pole `-(ks/Bs + L)`; `L` injects a measured deflection `delta_m` when fitted;
//! - chassis height: `xs'' = y - 2 eps xs' - eps^2 xs`, error poles `-eps, -eps`;
//! - the road from the wheel's force balance `mus xus'' = -ms y - kt (xus - xr)`:
//!   `xr = xs - delta + (mus (y - delta'') + ms y) / kt`, with `delta'' = -(ms y' + ks delta')
//!   / Bs`; the one derivative of the measurement (relative degree one) comes from a
//!   filtered derivative `s / (tau s + 1)`.
//!
//! The observer is linear in its state `z = [delta, xs, xs', q]` (`q` the derivative filter's
//! low-passed `y`), advanced exactly between samples (zero-order hold).

use core::f64::consts::PI;

use itpms_core::Error;
use itpms_core::estimation::expm;
use itpms_core::model::QuarterCarParams;
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Settings of [`RoadObserver`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ObserverParams {
    /// The corner the observer inverts: the car's, from the vehicle description
    /// ([`UioParams::build_for`](crate::UioParams::build_for) sets it per axle; not read from
    /// configuration).
    #[serde(skip)]
    pub corner: QuarterCarParams,
    /// Where the double zero at the origin is moved, rad/s: the reconstruction forgets the
    /// road below it (and the accelerometer's bias and drift).
    pub drift_pole_radps: f64,
    /// Bandwidth of the measurement's filtered derivative, Hz.
    pub derivative_bandwidth_hz: f64,
    /// Gain of the measured suspension deflection on the deflection estimate, rad/s (only
    /// when the deflection is fitted).
    pub deflection_gain_radps: f64,
}

impl Default for ObserverParams {
    fn default() -> Self {
        ObserverParams {
            corner: QuarterCarParams::default(),
            drift_pole_radps: 0.5,
            derivative_bandwidth_hz: 40.0,
            deflection_gain_radps: 5.0,
        }
    }
}

impl ObserverParams {
    /// Checks the settings, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        self.corner.check()?;
        Error::check_range("drift_pole_radps", self.drift_pole_radps, 1e-3, 50.0)?;
        Error::check_range(
            "derivative_bandwidth_hz",
            self.derivative_bandwidth_hz,
            1.0,
            1e4,
        )?;
        Error::check_range(
            "deflection_gain_radps",
            self.deflection_gain_radps,
            0.0,
            1e3,
        )?;
        Ok(())
    }
}

/// One sample of the reconstruction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RoadEstimate {
    /// The road under the wheel (above the drift pole), m.
    pub road_m: f64,
    /// The tyre's dynamic vertical force `mus xus'' + ms xs''`, N.
    pub tyre_force_n: f64,
    /// The suspension deflection, m.
    pub deflection_m: f64,
}

/// The observer's continuous-time matrices: `z' = A z + B [y, delta_m]`,
/// `[xr, F, delta] = C z + D [y, delta_m]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ObserverModel {
    /// State matrix (4 x 4).
    pub a: SMatrix<f64, 4, 4>,
    /// Input matrix (4 x 2).
    pub b: SMatrix<f64, 4, 2>,
    /// Output matrix (3 x 4).
    pub c: SMatrix<f64, 3, 4>,
    /// Feedthrough (3 x 2).
    pub d: SMatrix<f64, 3, 2>,
}

impl ObserverModel {
    /// The observer of `params`, with the deflection injected when `deflection` is set.
    pub fn new(params: &ObserverParams, deflection: bool) -> Result<Self, Error> {
        params.check()?;
        let QuarterCarParams {
            ms_kg: ms,
            mus_kg: mus,
            ks_n_per_m: ks,
            bs_ns_per_m: bs,
            kt_n_per_m: kt,
        } = params.corner;
        let eps = params.drift_pole_radps;
        let tau = 1.0 / (2.0 * PI * params.derivative_bandwidth_hz);
        let l = if deflection {
            params.deflection_gain_radps
        } else {
            0.0
        };
        #[rustfmt::skip]
        let a = SMatrix::<f64, 4, 4>::new(
            -ks / bs - l, 0.0,        0.0,        0.0,
            0.0,          0.0,        1.0,        0.0,
            0.0,          -eps * eps, -2.0 * eps, 0.0,
            0.0,          0.0,        0.0,        -1.0 / tau,
        );
        #[rustfmt::skip]
        let b = SMatrix::<f64, 4, 2>::new(
            -ms / bs,  l,
            0.0,       0.0,
            1.0,       0.0,
            1.0 / tau, 0.0,
        );
        // delta'' = y (ks ms / Bs^2 - ms / (Bs tau)) + q ms / (Bs tau) + delta ks^2 / Bs^2.
        let (dd_y, dd_q, dd_delta) = (
            ks * ms / (bs * bs) - ms / (bs * tau),
            ms / (bs * tau),
            ks * ks / (bs * bs),
        );
        // F = (mus + ms) y - mus delta''; xr = xs - delta + F / kt.
        let (f_y, f_q, f_delta) = (mus + ms - mus * dd_y, -mus * dd_q, -mus * dd_delta);
        #[rustfmt::skip]
        let c = SMatrix::<f64, 3, 4>::new(
            -1.0 + f_delta / kt, 1.0, 0.0, f_q / kt,
            f_delta,             0.0, 0.0, f_q,
            1.0,                 0.0, 0.0, 0.0,
        );
        #[rustfmt::skip]
        let d = SMatrix::<f64, 3, 2>::new(
            f_y / kt, 0.0,
            f_y,      0.0,
            0.0,      0.0,
        );
        Ok(ObserverModel { a, b, c, d })
    }

    /// The error dynamics' poles, rad/s: `-(ks/Bs + L)`, `-eps` twice, `-1/tau`.
    pub fn error_poles(&self) -> [f64; 4] {
        let a = &self.a;
        [a.m11, -libm::sqrt(-a.m32), -libm::sqrt(-a.m32), a.m44]
    }
}

/// The observer of one corner, advanced sample by sample.
///
/// ```
/// use itpms_uio::{ObserverParams, RoadObserver};
/// let mut o = RoadObserver::new(&ObserverParams::default(), 500.0, false)?;
/// // At rest on a flat road: nothing to reconstruct.
/// let e = o.step(0.0, None);
/// assert_eq!(e.road_m, 0.0);
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RoadObserver {
    model: ObserverModel,
    phi: SMatrix<f64, 4, 4>,
    gamma: SMatrix<f64, 4, 2>,
    z: SVector<f64, 4>,
    sample_rate_hz: f64,
}

impl RoadObserver {
    /// The observer of `params` at `sample_rate_hz`, with the deflection injected when
    /// `deflection` is set.
    pub fn new(
        params: &ObserverParams,
        sample_rate_hz: f64,
        deflection: bool,
    ) -> Result<Self, Error> {
        Error::check_range("sample_rate_hz", sample_rate_hz, 10.0, 1e5)?;
        let model = ObserverModel::new(params, deflection)?;
        let dt = 1.0 / sample_rate_hz;
        // Zero-order hold: exp([A B; 0 0] dt) = [Phi Gamma; 0 I].
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(model.a * dt));
        m.fixed_view_mut::<4, 2>(0, 4).copy_from(&(model.b * dt));
        let e = expm(&m);
        Ok(RoadObserver {
            model,
            phi: e.fixed_view::<4, 4>(0, 0).into_owned(),
            gamma: e.fixed_view::<4, 2>(0, 4).into_owned(),
            z: SVector::zeros(),
            sample_rate_hz,
        })
    }

    /// The continuous-time model.
    pub fn model(&self) -> &ObserverModel {
        &self.model
    }

    /// The sampling rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.sample_rate_hz
    }

    /// The state `[delta, xs, xs', q]`.
    pub fn state(&self) -> [f64; 4] {
        [self.z.x, self.z.y, self.z.z, self.z.w]
    }

    /// Sets the state (a wrong initial state, in tests).
    pub fn set_state(&mut self, z: [f64; 4]) {
        self.z = SVector::from(z);
    }

    /// Starts from rest (after a gap).
    pub fn restart(&mut self) {
        self.z = SVector::zeros();
    }

    /// Takes one chassis acceleration sample `y` (m/s^2) and, when fitted, the suspension
    /// deflection from its static level (m); returns the reconstruction at this sample. A
    /// non-finite input restarts the observer and gives NaN.
    pub fn step(&mut self, y: f64, deflection_m: Option<f64>) -> RoadEstimate {
        let dm = deflection_m.unwrap_or(0.0);
        if !(y.is_finite() && dm.is_finite()) {
            self.restart();
            return RoadEstimate {
                road_m: f64::NAN,
                tyre_force_n: f64::NAN,
                deflection_m: f64::NAN,
            };
        }
        let u = nalgebra::Vector2::new(y, dm);
        let out = self.model.c * self.z + self.model.d * u;
        self.z = self.phi * self.z + self.gamma * u;
        RoadEstimate {
            road_m: out.x,
            tyre_force_n: out.y,
            deflection_m: out.z,
        }
    }
}
