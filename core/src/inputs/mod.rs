//! Reading a tick's inputs: the timing checks every detector makes, the wheel speeds read
//! and checked against the driving limits of steady driving, and the block timing and
//! running statistics the wheel-speed detectors share.
//!
//! - [`TickClock`]: timestamps that repeat, go backwards or leave a gap;
//! - [`WheelInputs`]: the four wheel speeds of one tick with the cornering kinematics, and
//!   [`DrivingLimits`] with [`steady_driving_zone`], what counts as steady driving;
//!   [`read_accel_long`], the longitudinal acceleration;
//! - [`BlockTimer`] and [`Welford`]: blocks of valid driving and their running mean and
//!   variance; [`Scatter`]: the spread of consecutive estimates after learning;
//! - [`AccelOffset`] and [`YawOffset`]: the longitudinal accelerometer's and the yaw-rate
//!   sensor's offsets of the drive.

mod accel_offset;
mod clock;
mod wheel_inputs;
mod yaw_offset;

pub use accel_offset::{
    ACCEL_OFFSET_PARTS, AccelOffset, GRADE_WANDER_M2PS3, OFFSET_LIMIT_SDS, OFFSET_NEW_DRIVE_GAP_S,
};
pub use clock::TickClock;
pub use wheel_inputs::{
    BlockTimer, DrivingLimits, Scatter, Welford, WheelInputs, read_accel_long, steady_driving_zone,
};
pub use yaw_offset::{
    YAW_MIN_STANDSTILL_S, YAW_OFFSET_PARTS, YAW_STANDSTILL_LIMIT_RADPS, YawOffset,
};
