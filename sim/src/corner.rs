//! One corner's vertical dynamics: the quarter car of itpms-core, discretised exactly
//! (zero-order hold on the road input) for the simulator's fixed step.

use itpms_core::model::{QuarterCar, QuarterCarParams};
use nalgebra::{Matrix4, RowVector4, SMatrix, Vector4};

use crate::SimError;

/// Exact zero-order-hold discretisation of a quarter car at step `dt`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DiscreteCorner {
    phi: Matrix4<f64>,
    gamma: Vector4<f64>,
    c_accel: RowVector4<f64>,
    kt: f64,
}

impl DiscreteCorner {
    /// Discretises `params` at step `dt_s`.
    pub fn new(params: QuarterCarParams, dt_s: f64) -> Result<Self, SimError> {
        let car: QuarterCar = params.check().map_err(|e| SimError::Model(e.to_string()))?;
        let ss = car.state_space();
        // exp([[A, B], [0, 0]] dt) = [[Phi, Gamma], [0, 1]].
        let mut m = SMatrix::<f64, 5, 5>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(ss.a * dt_s));
        m.fixed_view_mut::<4, 1>(0, 4).copy_from(&(ss.b * dt_s));
        let e = m.exp();
        Ok(DiscreteCorner {
            phi: e.fixed_view::<4, 4>(0, 0).into_owned(),
            gamma: e.fixed_view::<4, 1>(0, 4).into_owned(),
            c_accel: ss.c_chassis_accel,
            kt: params.kt_n_per_m,
        })
    }

    /// Advances the state `[xs, xs', xus, xus']` by one step with road height `xr_m` held.
    #[inline]
    pub fn step(&self, x: &mut Vector4<f64>, xr_m: f64) {
        *x = self.phi * *x + self.gamma * xr_m;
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
