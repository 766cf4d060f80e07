//! Estimation: recursive parameter estimators, the state-variable filter of continuous-time
//! identification, and the Riccati solver behind the steady-state Kalman filter.
//!
//! - [`Rls`]: recursive least squares with forgetting (and instrumental variables), behind
//!   the [`ParameterEstimator`] trait it shares with [`ParameterKalman`], the Kalman filter
//!   on parameters; [`normalised_euclidean_norm_percent`] is the thesis's eq 5.47 metric;
//! - [`StateVariableFilter`]: Young's pre-filter giving filtered time derivatives (thesis
//!   5.2.2), with [`expm`], the matrix exponential it is discretised by;
//! - [`solve_care`]: the continuous algebraic Riccati equation for badly conditioned pairs,
//!   and [`steady_kalman`], the steady-state Kalman filter it gives.

mod block_fit;
mod parameter_kalman;
mod riccati;
mod rls;
mod svf;

pub use block_fit::{BlockFit, Estimate};
pub use parameter_kalman::{ParameterKalman, normalised_euclidean_norm_percent};
pub use riccati::{CareSolution, SteadyKalman, care_residual, solve_care, steady_kalman};
pub use rls::{ParameterEstimator, Rls};
pub(crate) use rls::{check_state, gain_step};
pub use svf::{StateVariableFilter, expm};
