//! Vehicle models shared by the simulator and the model-based detectors.

mod discrete;
mod quarter_car;
mod regression;
mod road_state;
mod tyre;
mod warm_up;

pub use discrete::{DiscreteTransferFunction, Discretisation};
pub use nalgebra::Complex;
pub use quarter_car::{
    QuarterCar, QuarterCarParams, StateSpace, TransferFunction, tyre_stiffness_change,
};
pub use regression::{
    AuxiliaryModel, COEFFICIENT_NAMES, COEFFICIENTS, Coefficients, ContinuousRegressor,
    Instruments, Ratios,
};
pub use road_state::RoadStateModel;
pub use tyre::{
    RadiusLaw, STANDARD_ATMOSPHERE_PA, STANDARD_GRAVITY_MPS2, Tyre, TyreParams,
    gauge_pressure_at_temperature,
};
pub use warm_up::{WARM_UP_PARTS, WarmTyres, WarmUp, WarmUpParams, warm_pressure_change};
