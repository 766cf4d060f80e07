//! One corner's vertical dynamics: the quarter car of itpms-core, discretised exactly for the
//! simulator's fixed step, the road held over a step or joined linearly between steps.

use itpms_core::model::{QuarterCar, QuarterCarParams};
use nalgebra::{Matrix4, RowVector4, SMatrix, Vector4};

use crate::SimError;

/// Exact zero-order-hold discretisation of a quarter car at step `dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteCorner {
    phi: Matrix4<f64>,
    gamma: Vector4<f64>,
    /// First-order-hold input vector (the road's slope over a step).
    gamma1: Vector4<f64>,
    c_accel: RowVector4<f64>,
    kt: f64,
}

impl DiscreteCorner {
    /// Discretises `params` at step `dt_s`.
    pub fn new(params: QuarterCarParams, dt_s: f64) -> Result<Self, SimError> {
        let car: QuarterCar = params.check().map_err(|e| SimError::Model(e.to_string()))?;
        let ss = car.state_space();
        // exp([[A, B, 0], [0, 0, 1], [0, 0, 0]] dt) = [[Phi, Gamma, Gamma1], [0, 1, 1], [0, 0, 1]]:
        // Gamma for the road held, Gamma1 for its change over the step.
        let mut m = SMatrix::<f64, 6, 6>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(ss.a * dt_s));
        m.fixed_view_mut::<4, 1>(0, 4).copy_from(&(ss.b * dt_s));
        if let Some(v) = m.get_mut((4, 5)) {
            *v = 1.0;
        }
        let e = m.exp();
        Ok(DiscreteCorner {
            phi: e.fixed_view::<4, 4>(0, 0).into_owned(),
            gamma: e.fixed_view::<4, 1>(0, 4).into_owned(),
            gamma1: e.fixed_view::<4, 1>(0, 5).into_owned(),
            c_accel: ss.c_chassis_accel,
            kt: params.kt_n_per_m,
        })
    }

    /// Advances the state `[xs, xs', xus, xus']` by one step with road height `xr_m` held.
    #[inline]
    pub fn step(&self, x: &mut Vector4<f64>, xr_m: f64) {
        *x = self.phi * *x + self.gamma * xr_m;
    }

    /// Advances the state by one step with the road moving linearly from `from_m` to `to_m`
    /// (a continuous road sampled each step: exact for a piecewise-linear road).
    #[inline]
    pub fn step_linear(&self, x: &mut Vector4<f64>, from_m: f64, to_m: f64) {
        *x = self.phi * *x + self.gamma * from_m + self.gamma1 * (to_m - from_m);
    }

    /// Chassis vertical acceleration of state `x`, m/s^2.
    #[inline]
    pub fn chassis_accel(&self, x: &Vector4<f64>) -> f64 {
        (self.c_accel * x).x
    }

    /// Dynamic tyre force (compression positive) for state `x` on road `xr_m`, N.
    #[inline]
    pub fn dynamic_tyre_force(&self, x: &Vector4<f64>, xr_m: f64) -> f64 {
        self.kt * (xr_m - x.z)
    }
}
