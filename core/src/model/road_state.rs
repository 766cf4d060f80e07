//! The quarter car with the road as a fifth state (thesis 5.5, eqs 5.59-5.65): the road
//! displacement is first-order filtered white noise, `xr' = k (w - xr)` (eq 5.60e, so
//! `Gamma = [0 0 0 0 k]^T` in eq 5.61a and `Rw` is the intensity of the thesis's `w_n`),
//! and the chassis acceleration is measured; the steady-state Kalman filter of this model
//! estimates the road and the tyre deflection `xus - xr` from the chassis acceleration
//! alone.

use nalgebra::{DMatrix, DVector};

use crate::error::Error;
use crate::estimation::{SteadyKalman, steady_kalman};
use crate::model::QuarterCar;

/// The five-state model `x = [xs, xs', xus, xus', xr]`: `x' = A x + Gamma w`, `y = C x`.
#[derive(Clone, Debug, PartialEq)]
pub struct RoadStateModel {
    /// System matrix (5 x 5).
    pub a: DMatrix<f64>,
    /// Process-noise input (the road's white noise `w_n`), 5 x 1: `[0 0 0 0 k]^T`.
    pub gamma: DVector<f64>,
    /// Chassis-acceleration output row, 1 x 5.
    pub c: DMatrix<f64>,
}

impl QuarterCar {
    /// The five-state model with road pole `-k` (rad/s, > 0): `xr' = k (w_n - xr)`.
    ///
    /// ```
    /// use itpms_core::model::QuarterCarParams;
    /// let car = QuarterCarParams::default().check()?;
    /// let m = car.road_state_model(10.0)?;
    /// let kf = m.steady_kalman(1.0, 0.01)?;
    /// assert!(kf.residual < 1e-8);
    /// assert!(kf.closed_loop_poles.iter().all(|p| p.re < 0.0));
    /// # Ok::<(), itpms_core::Error>(())
    /// ```
    pub fn road_state_model(&self, k: f64) -> Result<RoadStateModel, Error> {
        Error::check_positive("road_pole_k", k)?;
        let ss = self.state_space();
        let mut a = DMatrix::<f64>::zeros(5, 5);
        a.view_mut((0, 0), (4, 4)).copy_from(&ss.a);
        a.view_mut((0, 4), (4, 1)).copy_from(&ss.b);
        if let Some(x) = a.get_mut((4, 4)) {
            *x = -k;
        }
        let mut gamma = DVector::<f64>::zeros(5);
        if let Some(x) = gamma.get_mut(4) {
            *x = k;
        }
        let mut c = DMatrix::<f64>::zeros(1, 5);
        c.view_mut((0, 0), (1, 4)).copy_from(&ss.c_chassis_accel);
        Ok(RoadStateModel { a, gamma, c })
    }
}

impl RoadStateModel {
    /// The steady-state Kalman filter with road-noise intensity `rw` (of `w_n`: the
    /// process noise enters as `Gamma rw Gamma^T = k^2 rw`) and measurement-noise intensity
    /// `rv`.
    pub fn steady_kalman(&self, rw: f64, rv: f64) -> Result<SteadyKalman, Error> {
        steady_kalman(&self.a, &self.gamma, &self.c, rw, rv)
    }

    /// The condition number of the observability matrix `[C; C A; ...; C A^4]` (2-norm):
    /// observable, but badly conditioned (about 1.7e9 for the nominal corner, k = 10).
    pub fn observability_condition(&self) -> f64 {
        let mut o = DMatrix::<f64>::zeros(5, 5);
        let mut row = self.c.clone();
        for i in 0..5 {
            o.view_mut((i, 0), (1, 5)).copy_from(&row);
            row = &row * &self.a;
        }
        let sv = o.singular_values();
        let max = sv.iter().copied().fold(0.0, f64::max);
        let min = sv.iter().copied().fold(f64::INFINITY, f64::min);
        max / min
    }
}
