//! Calibrated rolling-radius deviation: each wheel's rolling radius relative to the others,
//! learned after a reset and compensated for cornering, traction slip and lateral load
//! transfer; with GPS also the absolute radius, which reveals all four tyres.
//!
//! Per tick, with the cornering geometry divided out of the wheel speeds, the relative log
//! radius of each wheel is `rho_i = ln(g_i / w_i) - mean_j ln(g_j / w_j)`. The detector works
//! on three contrasts of it:
//!
//! - the side contrasts `c_F = rho_FL - rho_FR` and `c_R = rho_RL - rho_RR`: both wheels of
//!   an axle carry the same drive torque, so traction slip cancels; what remains is the radius
//!   change with lateral load transfer, and the driven axle's inner wheel slipping more under
//!   traction in a turn, learned after a reset as `c = b + u a_y + q a_t a_y`
//!   and then frozen;
//! - the axle contrast `A = (rho_FL + rho_FR - rho_RL - rho_RR) / 2`, which carries the
//!   driven wheels' slip: `A = b + s a_t`, with the tractive acceleration
//!   `a_t = a_x + k_drag v^2 + k_roll` (the longitudinal accelerometer also feels the grade, as
//!   the tyres do). The slip slope `s` depends on the road's friction, so it is tracked with a
//!   forgetting factor while the intercept `b` at zero traction, the pure radius difference, is
//!   compared with its value at the end of learning. At steady traction a changed slip slope
//!   cannot be told from a changed intercept: when the tyres were learned on a low-friction
//!   road (a learned slope steeper than `dry_slip_slope_per_mps2`), the part of the change
//!   that the low-friction part of the slope, off by `slip_slope_spread` of itself, explains
//!   is not counted (a dead band: none on a dry road, most of the contrast on snow). A
//!   tracked slope grown well past the learned one after a load-change event means
//!   something is pulled (a trailer's traction slips the driven wheels, as a deflation of
//!   both shrinks them): the load rule is told a load could explain the driven axle's
//!   decrease ([`RadiusParams::towing_slope_share`]).
//!
//! Tread wear takes the driven axle's radii down together and slowly: the part of the axle
//! contrast that both tyres of an axle share is followed at no more than the fastest wear
//! rate per km driven ([`RadiusParams::wear_rate_per_km`]), so months of wear do not read
//! as a loss of both driven tyres. With GPS the wear of all four, which the absolute radius
//! sees as a loss common to all four, is followed the same way
//! ([`RadiusParams::common_wear_rate_per_km`]): a loss of all four slower than the wear is
//! left to the wheel spectrum.
//!
//! Two sensor offsets of the drive are taken off: the longitudinal accelerometer's (in the
//! tractive acceleration; [`AccelOffset`], the mean of `a_x - dv/dt` shrunk by the mean
//! grade's spread), and the yaw-rate sensor's, measured while the car stands ([`YawOffset`]),
//! which would otherwise read as a left-right radius difference of `track * offset / v`.
//!
//! Braking, slip control, hard acceleration, strong cornering and low speed are left out, and
//! so are curves sharper than three times the RMS lateral acceleration of the learning (or
//! 2 m/s^2): the frozen side-contrast model does not extrapolate.
//! Relative radii cannot see a change common to all four, so the detector takes the
//! least-changed tyre as unchanged (`dr_i = e_i - max_j e_j`), which isolates one, two (axle,
//! side, diagonal) or three deflated tyres. With GPS speed, the absolute radius of the
//! reference (non-driven) wheels against the speed over ground fixes the common part, so all
//! four show; each wheel's decrease is then the larger of the relative and the absolute one
//! (the GPS average lags a deflation by its smoothing time). Evidence per wheel is a Gaussian mean-shift log-likelihood ratio of the block
//! radius decrease (`shift` against the edge of a tolerated band that covers load and
//! warm-up); a -20 % tyre shrinks its rolling radius by about 0.5 %, 100 kg more on a corner
//! by about as much, a passenger by 0.1-0.25 %. The magnitude is the pressure change the
//! smoothed radius change means through the tyre model ([`PressureCurve`]), with the spread
//! of the smoothed estimate (and without GPS half the designed decrease for the common part
//! it cannot see).

use alloc::vec::Vec;

use itpms_core::decision::{CommonLossBand, Cusum, gaussian_shift_llr};
use itpms_core::estimation::Rls;
use itpms_core::inputs::TickClock;
use itpms_core::model::{WARM_UP_PARTS, WarmTyres};
use itpms_core::{
    DECISION_LEVEL, Detector, DrivenAxle, Error, Evidence, Hypothesis, Magnitude, OperatingZone,
    PerWheel, SignalId, SignalSet, StateReader, StateWriter, Unavailable, VehicleContext,
    VehicleSample, Wheel, WheelSet,
};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

use itpms_core::inputs::{
    ACCEL_OFFSET_PARTS, AccelOffset, BlockTimer, DrivingLimits, Scatter, Welford, WheelInputs,
    YAW_OFFSET_PARTS, YawOffset, read_accel_long,
};
use itpms_core::{Axle, RoadLoad, VehicleDescription, VehicleGeometry};

use crate::load_steps::{LOAD_STEPS_PARTS, LoadSteps};
use crate::pressure::PressureCurve;

/// Terms of the side-contrast model: `[1, a_y, a_t a_y]`.
const SIDE_TERMS: usize = 3;
/// Time constant of the yaw rate that makes the lateral acceleration of the side-contrast
/// model, s. The yaw rate's tick-to-tick noise enters the cornering compensation as well
/// (a contrast error of `-track n / v`); in a regressor sharing it, it would teach the model
/// a spurious slope of about `-track / v^2` (-0.009 per m/s^2 at 13 m/s, larger than the
/// lateral load transfer's own, +0.001) wherever the curves are gentle, as on the straights
/// of a town drive. Smoothed over this time (about 25 ticks) its share of the regressor's
/// variance falls fifty-fold, and the lateral load transfer it models lags the curve by
/// about as much (the body rolls in 0.1-0.2 s).
const YAW_SMOOTHING_S: f64 = 0.3;
/// Memory of the block-to-block scatter of each wheel's radius, s of valid driving: how the
/// spread of the evidence follows the road and the speed after learning (town traffic at
/// 30 km/h scatters the 1 s blocks several times as much as the open road the tyres may have
/// been learned on).
const SCATTER_MEMORY_S: f64 = 300.0;
/// Smoothing of the slip slope's growth that tells a pulled load
/// ([`RadiusParams::towing_slope_share`]), s of valid driving: the slope is tracked over a
/// minute, and wanders by up to 0.3 of the dry slope over single minutes.
pub const TOWING_SMOOTHING_S: f64 = 300.0;
/// Least uncertainty of the axle contrast (slip modelling), fraction of radius.
const AXLE_FLOOR: f64 = 0.001;
/// Uncertainty of the axle contrast in a block that did not see it, fraction of radius.
const AXLE_UNKNOWN: f64 = 0.02;
/// Cornering is monitored up to this many times the RMS lateral acceleration the side-contrast
/// model was learned on, or [`TRUSTED_LAT_MPS2`] if that is more: beyond both the frozen model
/// extrapolates (learned on near-straight roads, its cornering slope is set by whatever else
/// moved the contrast, and a curve at 3 m/s^2 then left a 1 % residual).
const LEARNED_LAT_FACTOR: f64 = 3.0;
/// Lateral acceleration up to which the side-contrast model is trusted however little
/// cornering it was learned on, m/s^2 (the radius change with lateral load transfer is
/// linear there).
const TRUSTED_LAT_MPS2: f64 = 2.0;
/// Ticks over which wheel-speed noise stays correlated (road, wheel hop, encoder), about
/// 0.1 s at the usual 12 ms tick.
const TICK_CORRELATION: f64 = 8.0;

/// How much faster a driven axle's tyres wear than a non-driven axle's, at most (1.5-2x):
/// on an all-wheel-drive car even the least-worn axle is driven.
const DRIVEN_WEAR_FACTOR: f64 = 2.0;

/// Parameters of [`RadiusDeviation`]: its own tuning. What depends on the car (the geometry,
/// the road load, the dry-road slip slope, and on each axle the radius decrease of a tyre
/// that lost `design_loss` of its air at its static load) is derived from the
/// [`VehicleDescription`] by [`build_for`](Self::build_for); see [`RadiusCar`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RadiusParams {
    /// Speed and acceleration limits.
    pub limits: DrivingLimits,
    /// Valid driving time to learn the tyres after a reset, s.
    pub learn_s: f64,
    /// Memory of the slip-slope tracking of the axle contrast, s of valid driving (turned into
    /// a forgetting factor per tick at the usual 12 ms tick).
    pub axle_memory_s: f64,
    /// Largest |tractive acceleration| at which the axle contrast is monitored, m/s^2: the
    /// slip, and its error when the friction changes, grow with it.
    pub axle_max_traction_mps2: f64,
    /// How long after signs of low friction (slip control, or driven wheels slipping more
    /// than `slip_limit` beyond the learned slope) the detector waits, s.
    pub low_friction_hold_s: f64,
    /// Excess slip of the driven axle that means low friction (fraction).
    pub slip_limit: f64,
    /// How much steeper than the car's dry-road slip slope (the driven axle's slip per m/s^2
    /// of tractive acceleration, `1 / (C g share)` from the description's slip stiffness and
    /// weight split: 0.012 on the default car) a learned slope may be and still count as dry.
    /// A steeper one means the tyres were learned on a low-friction road.
    pub dry_slip_margin: f64,
    /// How far the slip slope may stray from the learned one without the detector noticing,
    /// as a fraction of the learned slope's excess over the dry one: on snow and ice the slip
    /// moves with the friction, which changes along the road by as much as itself, and at
    /// steady traction a changed slip cannot be told from a changed radius. The part of the
    /// axle contrast that this much more or less slip explains at the block's traction is not
    /// counted as a radius change (nothing on a dry road; most of it on snow).
    pub slip_slope_spread: f64,
    /// How much steeper than the learned slip slope the tracked one may grow, smoothed over
    /// [`TOWING_SMOOTHING_S`] of valid driving, before the driven axle's decrease is taken as
    /// one a load could explain, until the next load-change event, as a share of the car's
    /// dry-road slip slope (0.5). A trailer pulled, or a heavy load, needs traction the road
    /// load does not hold: the driven wheels slip more at every tractive acceleration (their
    /// slope grew by 0.85 of the dry one behind a 1080 kg trailer on a 1442 kg saloon of the
    /// fleet), which reads as a deflation of both. On the first 26 runs of the fleet soak
    /// (both halves, every sensor set; none pulling anything) the smoothed growth stayed
    /// within 0.3 of the dry slope; a deflation does not steepen it.
    pub towing_slope_share: f64,
    /// Length of the evidence blocks, s of valid driving.
    pub block_s: f64,
    /// The share of its air a tyre has lost that the test is designed for (0.2: -20 %): on
    /// each axle it looks for the radius decrease the tyre model gives at that loss and the
    /// axle's static load (0.49 % on the default car; less on a lightly loaded axle, much
    /// less on run-flat tyres).
    pub design_loss: f64,
    /// The share of that decrease still taken as nominal: load, warm-up and model error
    /// (0.4: 0.2 % on the default car, about -8 % pressure).
    pub tolerance_share: f64,
    /// Least block standard deviation assumed, fraction of radius.
    pub sigma_floor: f64,
    /// Time constant of the smoothed radius estimates, s.
    pub smoothing_s: f64,
    /// Use GPS speed for the absolute radius when it is available.
    pub use_gps: bool,
    /// Time constant of the GPS absolute-radius estimate, s.
    pub gps_smoothing_s: f64,
    /// GPS fixes needed before the absolute radius is used.
    pub gps_min_fixes: u64,
    /// CUSUM threshold of the detector's own decision.
    pub cusum_threshold: f64,
    /// The fastest rate at which the tyres of one axle wear their rolling radius below the
    /// other axle's, fraction of radius per km driven (5e-7: 0.05 % per 1000 km, about
    /// 0.15 mm of tread per 1000 km more on one axle than on the other; a driven axle that
    /// wears 8 mm in 30 000 km while the other wears half as fast is at 0.043 %). The
    /// relative radii follow the part of the axle contrast that both tyres of an axle share
    /// (what wear does; not what one tyre's loss does) at no more than this rate, so that a
    /// year of wear is not taken for a loss of both driven tyres while a loss, which is
    /// faster, still is (see [`RadiusDeviation::wear_shift`]). 0 follows nothing.
    pub wear_rate_per_km: f64,
    /// The fastest rate at which the least-worn axle's tyres wear their rolling radius,
    /// fraction of radius per km driven (4.5e-7: 1 mm of tread per 8000 km on a 280 mm
    /// tyre, the fastest a non-driven axle wears; doubled on an all-wheel-drive car, whose
    /// every axle is driven and wears up to twice as fast). With GPS the absolute radius
    /// of the fullest tyre is followed at no more than this rate, as the wear of all four
    /// (see [`RadiusDeviation::common_wear`]): the radius cannot tell that wear from a
    /// slow loss of all four (both a few hundredths of a percent per 1000 km), so a loss
    /// of all four slower than this is left to the wheel spectrum, while one faster (a
    /// night's cold, a leak) still counts. 0 follows nothing.
    pub common_wear_rate_per_km: f64,
    /// The loss common to all four tyres that is not tested (the fullest tyre's, in the
    /// smoothed radii; seen only with GPS): the season's cold against the reset shrinks
    /// every radius, the loaded axle's more.
    pub common_loss: CommonLossBand,
}

impl Default for RadiusParams {
    fn default() -> Self {
        RadiusParams {
            limits: DrivingLimits::default(),
            learn_s: 600.0,
            axle_memory_s: 60.0,
            axle_max_traction_mps2: 0.6,
            low_friction_hold_s: 600.0,
            slip_limit: 0.01,
            dry_slip_margin: 1.25,
            slip_slope_spread: 1.0,
            towing_slope_share: 0.5,
            block_s: 1.0,
            design_loss: 0.2,
            tolerance_share: 0.4,
            sigma_floor: 0.0008,
            smoothing_s: 120.0,
            use_gps: true,
            gps_smoothing_s: 300.0,
            gps_min_fixes: 600,
            cusum_threshold: 60.0,
            wear_rate_per_km: 5e-7,
            common_wear_rate_per_km: 4.5e-7,
            common_loss: CommonLossBand::default(),
        }
    }
}

/// What [`RadiusDeviation`] takes from the [`VehicleDescription`], derived through the tyre
/// and vehicle models.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RadiusCar {
    /// The geometry (wheelbase, tracks, steering, the ECU's rolling radius, driven axle).
    pub geometry: VehicleGeometry,
    /// The road load that, with the longitudinal acceleration, makes the tractive
    /// acceleration.
    pub road_load: RoadLoad,
    /// Slip slope of the driven axle on a dry road (with the margin), per m/s^2.
    pub dry_slip_slope_per_mps2: f64,
    /// Per wheel, the radius decrease the test is designed for (fraction).
    pub shift: PerWheel<f64>,
    /// Per wheel, the radius decrease still taken as nominal (fraction).
    pub tolerance: PerWheel<f64>,
    /// Per wheel, the tyre model's radius change against pressure (what a radius change
    /// means as a pressure change).
    pub pressure_curve: PerWheel<PressureCurve>,
    /// Per wheel, the relative radius change per relative pressure change at placard.
    pub radius_per_pressure: PerWheel<f64>,
    /// The tyres' nominal warm-up (cold): each wheel's radius is taken back to the cold
    /// tyre.
    pub warm_up: WarmTyres,
    /// The spread of the longitudinal accelerometer's offset from drive to drive (the
    /// sensor's, sd), m/s^2: the offset of each drive is estimated and taken off.
    pub accel_offset_sd_mps2: f64,
}

impl RadiusCar {
    /// What `params` make of `vehicle`.
    pub fn of(vehicle: &VehicleDescription, params: &RadiusParams) -> Result<Self, Error> {
        vehicle.check()?;
        Error::check_range("design_loss", params.design_loss, 0.05, 0.5)?;
        Error::check_range("tolerance_share", params.tolerance_share, 0.0, 0.9)?;
        Error::check_range("dry_slip_margin", params.dry_slip_margin, 0.5, 10.0)?;
        let shift =
            PerWheel::from_fn(|w| -vehicle.radius_change(w.axle(), 1.0 - params.design_loss));
        for (_, s) in shift.iter() {
            if !(s.is_finite() && *s > 0.0) {
                return Err(Error::InvalidModel {
                    model: "radius-deviation",
                    reason: "the tyre model gives no radius decrease at the design loss",
                });
            }
        }
        let curve = |axle| {
            PressureCurve::of(vehicle, axle).ok_or(Error::InvalidModel {
                model: "radius-deviation",
                reason: "the tyre model gives no radius that rises with pressure",
            })
        };
        let (front, rear) = (curve(Axle::Front)?, curve(Axle::Rear)?);
        let radius_per_pressure = PerWheel::from_fn(|w| {
            (vehicle.radius_change(w.axle(), 1.01) - vehicle.radius_change(w.axle(), 0.99)) / 0.02
        });
        if radius_per_pressure.iter().any(|(_, k)| !k.is_finite()) {
            return Err(Error::InvalidModel {
                model: "radius-deviation",
                reason: "the tyre model gives no radius change at placard",
            });
        }
        Ok(RadiusCar {
            radius_per_pressure,
            warm_up: WarmTyres::of(vehicle)?,
            accel_offset_sd_mps2: vehicle.sensors.accel_bias_sd_mps2,
            geometry: vehicle.geometry().check()?,
            road_load: vehicle.road_load(),
            dry_slip_slope_per_mps2: params.dry_slip_margin * vehicle.dry_slip_per_mps2(),
            tolerance: shift.map(|s| params.tolerance_share * s),
            pressure_curve: PerWheel::from_fn(|w| match w.axle() {
                Axle::Front => front,
                Axle::Rear => rear,
            }),
            shift,
        })
    }
}

impl RadiusParams {
    /// Checks the parameters and builds the detector for the default vehicle.
    pub fn build(self) -> Result<RadiusDeviation, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<RadiusDeviation, Error> {
        let car = RadiusCar::of(vehicle, &self)?;
        self.build_with(car)
    }

    fn build_with(self, car: RadiusCar) -> Result<RadiusDeviation, Error> {
        self.limits.check()?;
        Error::check_positive("learn_s", self.learn_s)?;
        Error::check_positive("axle_memory_s", self.axle_memory_s)?;
        Error::check_positive("towing_slope_share", self.towing_slope_share)?;
        Error::check_positive("axle_max_traction_mps2", self.axle_max_traction_mps2)?;
        Error::check_range("low_friction_hold_s", self.low_friction_hold_s, 0.0, 1e6)?;
        Error::check_positive("slip_limit", self.slip_limit)?;
        Error::check_range("slip_slope_spread", self.slip_slope_spread, 0.0, 10.0)?;
        Error::check_range("block_s", self.block_s, 0.05, 60.0)?;
        Error::check_positive("sigma_floor", self.sigma_floor)?;
        Error::check_positive("smoothing_s", self.smoothing_s)?;
        Error::check_positive("gps_smoothing_s", self.gps_smoothing_s)?;
        Error::check_range("wear_rate_per_km", self.wear_rate_per_km, 0.0, 1e-4)?;
        Error::check_range(
            "common_wear_rate_per_km",
            self.common_wear_rate_per_km,
            0.0,
            1e-4,
        )?;
        self.common_loss.check()?;
        let cusum = Cusum::new(self.cusum_threshold)?;
        let side = Rls::new(SVector::zeros(), 1.0, 1.0)?;
        let axle = Rls::new(SVector::zeros(), 1.0, 1.0)?;
        let zone = self
            .limits
            .zone(SignalSet::of(&[SignalId::WheelSpeed, SignalId::AccelLong]))?;
        Ok(RadiusDeviation {
            params: self,
            car,
            zone,
            clock: TickClock::new(0.5),
            learned_s: 0.0,
            lat_range_mps2: f64::INFINITY,
            side: [side; 2],
            axle,
            axle_baseline: 0.0,
            slope_baseline: 0.0,
            block_traction2: 0.0,
            block: BlockTimer::default(),
            block_side: [0.0; 2],
            block_axle: 0.0,
            block_axle_n: 0,
            block_moments: PerWheel::splat(Welford::default()),
            axle_running: [0.0; 2],
            side_sd: [Welford::default(); 2],
            axle_sd_blocks: Welford::default(),
            smoothed: PerWheel::splat(0.0),
            scatter: PerWheel::splat(Scatter::default()),
            gps_baseline: Welford::default(),
            gps_dev: 0.0,
            gps_fixes: 0,
            gps_last_s: f64::NEG_INFINITY,
            low_friction_until_s: f64::NEG_INFINITY,
            slip_excess: 0.0,
            excess_time_s: f64::NEG_INFINITY,
            last_contrasts: [0.0; 3],
            yaw_smoothed_radps: f64::NAN,
            cusum: PerWheel::splat(cusum),
            warm_up: car.warm_up,
            accel_offset: AccelOffset::new(car.accel_offset_sd_mps2),
            yaw_offset: YawOffset::default(),
            learn_offset: Welford::default(),
            learned_axle_baseline: 0.0,
            anchoring: false,
            load_steps: LoadSteps::default(),
            slope_growth: f64::NAN,
            towing: false,
            wear_shift: 0.0,
            common_wear: 0.0,
        })
    }
}

/// The radius-deviation detector; see the module documentation.
#[derive(Clone, Debug)]
pub struct RadiusDeviation {
    params: RadiusParams,
    car: RadiusCar,
    zone: OperatingZone,
    clock: TickClock,
    learned_s: f64,
    /// Largest |lateral acceleration| monitored after learning (see [`LEARNED_LAT_FACTOR`]),
    /// m/s^2; derived from the side-contrast models, not stored.
    lat_range_mps2: f64,
    /// Side-contrast models, front and rear (frozen after learning).
    side: [Rls<SIDE_TERMS>; 2],
    /// Axle-contrast model `[intercept, slip slope]` (tracked with forgetting).
    axle: Rls<2>,
    axle_baseline: f64,
    /// Slip slope at the end of learning.
    slope_baseline: f64,
    /// Sum of the squared tractive acceleration over the block.
    block_traction2: f64,
    block: BlockTimer,
    block_side: [f64; 2],
    block_axle: f64,
    block_axle_n: u64,
    block_moments: PerWheel<Welford>,
    /// Running mean and variance of the axle block residuals (friction changes show here).
    axle_running: [f64; 2],
    /// Spread of the side-contrast block residuals at the end of learning.
    side_sd: [Welford; 2],
    /// Spread of the axle-contrast block residuals at the end of learning.
    axle_sd_blocks: Welford,
    smoothed: PerWheel<f64>,
    /// Per wheel, the block-to-block scatter of its block radius since learning.
    scatter: PerWheel<Scatter>,
    gps_baseline: Welford,
    gps_dev: f64,
    gps_fixes: u64,
    gps_last_s: f64,
    low_friction_until_s: f64,
    slip_excess: f64,
    excess_time_s: f64,
    last_contrasts: [f64; 3],
    /// The yaw rate smoothed over [`YAW_SMOOTHING_S`] (NaN until the first tick), rad/s.
    yaw_smoothed_radps: f64,
    cusum: PerWheel<Cusum>,
    /// The tyres' predicted warm-up since they were last cold.
    warm_up: WarmTyres,
    /// The longitudinal accelerometer's offset this drive.
    accel_offset: AccelOffset,
    /// The yaw-rate sensor's offset this drive, from its standstills.
    yaw_offset: YawOffset,
    /// The accelerometer offset's estimate over the learning's axle-contrast samples: the
    /// learned intercept holds the slip slope times its error.
    learn_offset: Welford,
    /// The axle contrast's intercept at the end of learning.
    learned_axle_baseline: f64,
    /// Whether the drive the tyres were learned in goes on: while it does, the intercept
    /// follows the offset's estimate as it improves.
    anchoring: bool,
    /// The radius steps at load-change events: which decreases the loads on board explain.
    load_steps: LoadSteps,
    /// The tracked slip slope's growth over the learned one, share of the dry slope,
    /// smoothed over [`TOWING_SMOOTHING_S`] (NaN before a block since the last load event).
    slope_growth: f64,
    /// Whether the slope grew past `towing_slope_share` since the last load-change event:
    /// something is pulled, and the driven axle's decrease may be its traction.
    towing: bool,
    /// The axle contrast's change that the tyres' wear since the reset explains (see
    /// [`RadiusParams::wear_rate_per_km`]), fraction of radius.
    wear_shift: f64,
    /// The absolute radius change of all four that the tyres' wear since the reset
    /// explains (see [`RadiusParams::common_wear_rate_per_km`]), fraction of radius, at
    /// most 0.
    common_wear: f64,
}

/// The lateral acceleration a side-contrast model can be trusted up to: its covariance is
/// `(sum phi phi^T + I)^-1` with `phi = [1, a_y, a_t a_y]`, so its inverse holds the number of
/// ticks and the sum of `a_y^2` it was learned on. Unbounded if that cannot be told.
fn learned_lat_range(model: &Rls<SIDE_TERMS>) -> f64 {
    let Some(info) = model.covariance().try_inverse() else {
        return f64::INFINITY;
    };
    let (n, sum_ay2) = (info.m11 - 1.0, info.m22 - 1.0);
    if n > 0.0 && sum_ay2 >= 0.0 && n.is_finite() && sum_ay2.is_finite() {
        (LEARNED_LAT_FACTOR * libm::sqrt(sum_ay2 / n)).max(TRUSTED_LAT_MPS2)
    } else {
        f64::INFINITY
    }
}

/// Per-wheel relative residuals from the contrasts (they sum to zero).
fn wheels_from_contrasts(front: f64, rear: f64, axle: f64) -> PerWheel<f64> {
    PerWheel::new(
        0.5 * (axle + front),
        0.5 * (axle - front),
        0.5 * (-axle + rear),
        0.5 * (-axle - rear),
    )
}

impl RadiusDeviation {
    /// The detector with default parameters.
    pub fn new() -> Result<Self, Error> {
        RadiusParams::default().build()
    }

    /// Whether the tyres have been learned since the last reset.
    pub fn learned(&self) -> bool {
        self.learned_s >= self.params.learn_s
    }

    /// Wheels whose CUSUM is in alarm: the detector's own decision.
    pub fn alarm(&self) -> WheelSet {
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.cusum[w].alarm())
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// Whether the absolute (GPS) radius is in use.
    pub fn absolute(&self) -> bool {
        self.params.use_gps && self.gps_fixes >= self.params.gps_min_fixes
    }

    /// Smoothed radius change of each wheel since the reset (fraction; negative = smaller).
    pub fn radius_change(&self) -> PerWheel<f64> {
        let offset = self.offset();
        self.smoothed.map(|m| m + offset)
    }

    /// The radius decrease of each wheel that the loads on board explain, as measured by its
    /// steps at load-change events (fraction; see [`Detector::load_explained`]).
    pub fn load_decrease(&self) -> PerWheel<f64> {
        self.load_steps.load_decrease()
    }

    /// Estimated relative pressure change of each wheel (-0.2 = 20 % less).
    pub fn pressure_change(&self) -> PerWheel<f64> {
        self.radius_change()
            .map_with_wheel(|w, r| self.car.pressure_curve[w].pressure_change(r).0)
    }

    /// What is added to a relative residual to make it a radius change: the relative radii
    /// take the least-changed tyre as unchanged; with GPS, the reference wheels' absolute
    /// radius fixes the common part, and each wheel's decrease is the larger of the two (a
    /// tyre that deflated since the GPS average began shows in the relative radii at once,
    /// in the GPS average only over its smoothing time, and on the reference wheels it would
    /// meanwhile count against the others).
    fn offset(&self) -> f64 {
        let relative = -self.fullest();
        if self.absolute() {
            self.absolute_offset().min(relative)
        } else {
            relative
        }
    }

    /// The largest smoothed relative radius change (the fullest tyre's).
    fn fullest(&self) -> f64 {
        Wheel::ALL
            .iter()
            .map(|&w| self.smoothed[w])
            .fold(f64::NEG_INFINITY, f64::max)
    }

    /// The offset the GPS's absolute radius of the reference wheels gives the relative
    /// radii, the wear of all four followed so far taken off.
    fn absolute_offset(&self) -> f64 {
        let [a, b] = self.car.geometry.reference_wheels();
        self.gps_dev - self.common_wear - 0.5 * (self.smoothed[a] + self.smoothed[b])
    }

    /// The lateral acceleration up to which both side-contrast models are trusted.
    fn learned_lat_range(&self) -> f64 {
        self.side
            .iter()
            .map(learned_lat_range)
            .fold(f64::INFINITY, f64::min)
    }

    /// Follows the slip slope's growth over the learned one after a block of `elapsed_s`
    /// of valid driving, and notes a pulled load once it passes `towing_slope_share` (see
    /// there; not on an all-wheel-drive car, whose axle contrast carries no drive slip).
    fn track_towing(&mut self, elapsed_s: f64) {
        let dry = self.car.dry_slip_slope_per_mps2;
        if self.car.geometry.driven == DrivenAxle::All || dry <= 0.0 {
            return;
        }
        let growth = (libm::fabs(self.axle.theta()[1]) - libm::fabs(self.slope_baseline)) / dry;
        if !growth.is_finite() {
            return;
        }
        self.slope_growth = if self.slope_growth.is_finite() {
            let k = (elapsed_s / TOWING_SMOOTHING_S).clamp(0.0, 1.0);
            self.slope_growth + k * (growth - self.slope_growth)
        } else {
            growth
        };
        if self.slope_growth > self.params.towing_slope_share {
            self.towing = true;
        }
    }

    /// The axle contrast's change that the tyres' wear since the reset explains, as followed
    /// so far (fraction of radius; negative: the front tyres' radii shrank more than the
    /// rear ones'): wear takes both tyres of an axle down together, and does so slowly.
    pub fn wear_shift(&self) -> f64 {
        self.wear_shift
    }

    /// Follows the wear over `distance_m` of driving: the axle contrast of the smoothed radii
    /// less what one tyre's change on either axle would make of it (a loss on one tyre moves
    /// the axle contrast by half its side contrast; what both tyres of an axle share moves
    /// the axle contrast alone), at no more than [`RadiusParams::wear_rate_per_km`].
    fn follow_wear(&mut self, distance_m: f64) {
        let s = self.smoothed;
        let km = (distance_m / 1000.0).max(0.0);
        let shared = (s.fl + s.fr) + 0.5 * (libm::fabs(s.fl - s.fr) - libm::fabs(s.rl - s.rr));
        let allowed = self.params.wear_rate_per_km * km;
        if shared.is_finite() && allowed.is_finite() {
            self.wear_shift += shared.clamp(-allowed, allowed);
        }
        if !self.absolute() {
            return;
        }
        // The fullest tyre's absolute radius change not yet taken as wear.
        let unfollowed = self.absolute_offset() + self.fullest();
        let factor = if self.car.geometry.driven == DrivenAxle::All {
            DRIVEN_WEAR_FACTOR
        } else {
            1.0
        };
        let allowed = factor * self.params.common_wear_rate_per_km * km;
        if unfollowed.is_finite() && allowed.is_finite() {
            self.common_wear = (self.common_wear + unfollowed.clamp(-allowed, allowed)).min(0.0);
        }
    }

    /// The absolute radius change of all four tyres that their wear since the reset
    /// explains, as followed so far with GPS (fraction of radius, at most 0; see
    /// [`RadiusParams::common_wear_rate_per_km`]).
    pub fn common_wear(&self) -> f64 {
        self.common_wear
    }

    /// Whether the slip slope says something is pulled since the last load-change event
    /// (see [`RadiusParams::towing_slope_share`]).
    pub fn towing(&self) -> bool {
        self.towing
    }

    /// Empties the sums of the block in progress.
    fn clear_block_sums(&mut self) {
        self.block_side = [0.0; 2];
        self.block_axle = 0.0;
        self.block_axle_n = 0;
        self.block_moments = PerWheel::splat(Welford::default());
        self.block_traction2 = 0.0;
    }

    /// The latest block's side contrasts (front, rear) and the axle intercept change, as
    /// residuals against the learned model (fractions of radius): for diagnostics.
    pub fn contrasts(&self) -> [f64; 3] {
        self.last_contrasts
    }
}

impl Detector for RadiusDeviation {
    fn name(&self) -> &str {
        "radius-deviation"
    }

    /// Still the first: the radii of the cold tyres kept the version. A state stored before
    /// holds no warm-up (the tyres are taken as cold) and radii learned partly warm, which
    /// read at most 0.1 % low (inside the tolerated band) until the next reset.
    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn load_explained(&self) -> Option<WheelSet> {
        // A decrease the loads do not explain counts once it would itself be evidence: past
        // the midpoint of the band and the designed decrease, where the test turns positive.
        let car = &self.car;
        let evidence_at = PerWheel::from_fn(|w| 0.5 * (car.tolerance[w] + car.shift[w]));
        let explained = self
            .load_steps
            .explained(self.radius_change(), car.tolerance, evidence_at);
        // While something is pulled, the driven wheels' traction slip may be all their
        // decrease is.
        let driven = match car.geometry.driven {
            DrivenAxle::Front if self.towing => WheelSet::axle(Axle::Front),
            DrivenAxle::Rear if self.towing => WheelSet::axle(Axle::Rear),
            _ => WheelSet::EMPTY,
        };
        explained.map(|x| x.union(driven))
    }

    fn update(&mut self, sample: &VehicleSample<'_>, context: &VehicleContext) -> Evidence {
        let p = self.params;
        let car = self.car;
        // A load-change event: the radii of the drive before are the stop's.
        if self.load_steps.starts(context.load_changed) {
            let now = self.radius_change();
            self.load_steps.event(sample.time_s, now, car.tolerance);
            // What is pulled may have been unhitched at the stop.
            self.slope_growth = f64::NAN;
            self.towing = false;
        }
        // The tyres warm while driving and cool at standstills and over the gaps.
        self.warm_up.advance(sample);
        // The drive goes on through standstills: the accelerometer's offset is kept, and the
        // yaw-rate sensor's is measured there.
        if self.accel_offset.tick(sample.time_s) {
            self.anchoring = false;
        }
        let standing = Wheel::ALL
            .iter()
            .all(|&w| sample.wheel_speed_radps[w].get() == Some(0.0));
        self.yaw_offset
            .add(sample.time_s, sample.yaw_rate_radps.finite(), standing);
        let step_s = match self.clock.advance(sample.time_s) {
            Ok(step) => step,
            Err(reason) => {
                if reason == Unavailable::TimeGap {
                    self.block.forget();
                    self.clear_block_sums();
                    self.yaw_smoothed_radps = f64::NAN;
                    for (_, s) in self.scatter.iter_mut() {
                        s.interrupt();
                    }
                }
                return Evidence::unavailable(reason);
            }
        };
        // The cornering kinematics from the yaw rate without its offset.
        let inputs = match WheelInputs::read_without_yaw_offset(
            sample,
            &car.geometry,
            p.limits.min_speed_mps,
            self.yaw_offset.offset_radps(),
        ) {
            Ok(i) => i,
            Err(reason) => {
                self.yaw_smoothed_radps = f64::NAN;
                return Evidence::unavailable(reason);
            }
        };
        let a_x = match read_accel_long(sample) {
            Ok(a) => a,
            Err(reason) => return Evidence::unavailable(reason),
        };
        let v = inputs.speed_mps;
        // The accelerometer's offset this drive, against the wheel speeds (not while slip
        // control acts: the wheels do not give the vehicle's speed then).
        if sample.abs_active.get() == Some(true) || sample.esc_active.get() == Some(true) {
            self.accel_offset.interrupt();
        } else {
            self.accel_offset.add(sample.time_s, a_x, v);
        }
        let a_x = a_x - self.accel_offset.offset_mps2();
        let a_y = v * inputs.yaw_radps;
        // The lateral acceleration the side-contrast model sees (see [`YAW_SMOOTHING_S`]).
        self.yaw_smoothed_radps = match step_s {
            Some(dt) if self.yaw_smoothed_radps.is_finite() => {
                let k = (dt / YAW_SMOOTHING_S).min(1.0);
                self.yaw_smoothed_radps + k * (inputs.yaw_radps - self.yaw_smoothed_radps)
            }
            _ => inputs.yaw_radps,
        };
        let a_y_model = v * self.yaw_smoothed_radps;
        let a_t = car.road_load.tractive_accel_mps2(a_x, v);
        // Slip control means low friction: the driven wheels' slip stops following the
        // learned slope for a while.
        if sample.abs_active.get() == Some(true) || sample.esc_active.get() == Some(true) {
            self.low_friction_until_s = sample.time_s + p.low_friction_hold_s;
        }
        if sample.braking_or_slip_control() || !p.limits.admits(a_x, a_y, a_t) {
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        // Radii of the cold tyres: what the predicted warm-up adds is taken off.
        let warm = self.warm_up.pressure_change(sample);
        let log_r = inputs
            .compensated()
            .map_with_wheel(|w, omega| -libm::log(omega) - car.radius_per_pressure[w] * warm[w]);
        let contrast = [log_r.fl - log_r.fr, log_r.rl - log_r.rr];
        let axle = 0.5 * (log_r.fl + log_r.fr - log_r.rl - log_r.rr);
        // The less loaded wheel of the driven axle slips more under traction in a turn.
        let phi_side = SVector::from([1.0, a_y_model, a_t * a_y_model]);
        let phi_axle = SVector::from([1.0, a_t]);
        // Driven wheels slipping far beyond the learned slope (ice, snow) also mean low
        // friction.
        if self.learned() {
            // Filtered over about 3 s, so that single rough ticks do not count.
            let excess = axle - self.axle_baseline - self.wear_shift - self.slope_baseline * a_t;
            let since = (sample.time_s - self.excess_time_s).clamp(0.0, 0.5);
            self.excess_time_s = sample.time_s;
            self.slip_excess += (since / 3.0).min(1.0) * (excess - self.slip_excess);
            if libm::fabs(self.slip_excess) > p.slip_limit {
                self.low_friction_until_s = sample.time_s + p.low_friction_hold_s;
            }
        }
        if sample.time_s < self.low_friction_until_s
            || (self.learned() && libm::fabs(a_y_model) > self.lat_range_mps2)
        {
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        let dt = self.block.tick(sample.time_s);

        // GPS: absolute radius of the reference wheels against the speed over ground.
        let [ra, rb] = car.geometry.reference_wheels();
        let gps_log = sample
            .gps_speed_mps
            .finite()
            .filter(|&g| p.use_gps && g > p.limits.min_speed_mps && libm::fabs(a_x) < 0.5)
            .map(|g| libm::log(g) + 0.5 * (log_r[ra] + log_r[rb]));

        if !self.learned() {
            self.learned_s += dt;
            for (m, c) in self.side.iter_mut().zip(contrast) {
                m.update(&phi_side, c);
            }
            self.axle.update(&phi_axle, axle);
            self.learn_offset.add(self.accel_offset.offset_mps2());
            if let Some(g) = gps_log {
                self.gps_baseline.add(g);
            }
            // Residual blocks of the last third of learning give the block spread.
            if self.block.full(p.block_s) {
                if self.learned_s > p.learn_s * 2.0 / 3.0 {
                    let n = self.block.n as f64;
                    for (sd, sum) in self.side_sd.iter_mut().zip(self.block_side) {
                        sd.add(sum / n);
                    }
                    self.axle_sd_blocks.add(self.block_axle / n);
                }
                self.block.restart();
                self.clear_block_sums();
            }
            for ((sum, m), c) in self.block_side.iter_mut().zip(&self.side).zip(contrast) {
                *sum += c - phi_side.dot(m.theta());
            }
            self.block_axle += axle - phi_axle.dot(self.axle.theta());
            if self.learned() {
                // Monitoring starts with a fresh block.
                self.block.restart();
                self.clear_block_sums();
                // From here on the axle model forgets, so that its slip slope follows the
                // road's friction; its intercept is compared with this baseline.
                self.axle_baseline = self.axle.theta()[0];
                self.learned_axle_baseline = self.axle_baseline;
                self.anchoring = true;
                self.slope_baseline = self.axle.theta()[1];
                self.lat_range_mps2 = self.learned_lat_range();
                self.load_steps.learned();
                let ticks = p.axle_memory_s / 0.012;
                if let Ok(tracking) = Rls::new(*self.axle.theta(), 1.0, 1.0 - 1.0 / ticks) {
                    let cov = *self.axle.covariance();
                    let mut tracking = tracking;
                    if tracking.set(*self.axle.theta(), cov).is_ok() {
                        self.axle = tracking;
                    }
                }
            }
            return Evidence::unavailable(Unavailable::Learning);
        }

        if let Some(g) = gps_log
            && self.gps_baseline.n > 0
        {
            // The mean of the first fixes, then an exponential average in time.
            let dev = g - self.gps_baseline.mean;
            let since = sample.time_s - self.gps_last_s;
            self.gps_last_s = sample.time_s;
            self.gps_fixes += 1;
            let k = if self.gps_fixes <= p.gps_min_fixes {
                1.0 / self.gps_fixes as f64
            } else {
                (since.clamp(0.0, 1.0) / p.gps_smoothing_s).min(1.0)
            };
            self.gps_dev += k * (dev - self.gps_dev);
        }
        // The intercept was learned with the offset's estimate of then; later in the same
        // drive the estimate is better (it averages more of the grade out), and the intercept
        // is what the slip slope times the change makes of it.
        if self.anchoring {
            self.axle_baseline = self.learned_axle_baseline
                + self.slope_baseline * (self.accel_offset.offset_mps2() - self.learn_offset.mean);
        }
        self.axle.update(&phi_axle, axle);
        let mut axle_residual = 0.0;
        if libm::fabs(a_t) <= p.axle_max_traction_mps2 {
            axle_residual = axle - self.axle_baseline - self.wear_shift - self.slope_baseline * a_t;
            self.block_axle += axle_residual;
            self.block_axle_n += 1;
            self.block_traction2 += a_t * a_t;
        }
        let mut side_residual = [0.0; 2];
        for (((sum, m), c), r) in self
            .block_side
            .iter_mut()
            .zip(&self.side)
            .zip(contrast)
            .zip(side_residual.iter_mut())
        {
            *r = c - phi_side.dot(m.theta());
            *sum += *r;
        }
        // Tick-to-tick spread within the block (rough roads, cobbles).
        let [rf, rr] = side_residual;
        let tick = wheels_from_contrasts(rf, rr, axle_residual);
        for w in Wheel::ALL {
            self.block_moments[w].add(tick[w]);
        }
        if !self.block.full(p.block_s) {
            return Evidence::available(1.0);
        }
        let n = self.block.n as f64;
        let [front, rear] = self.block_side.map(|s| s / n);
        let elapsed = self.block.elapsed_s;
        self.block.restart();
        self.block_side = [0.0; 2];
        let axle_n = self.block_axle_n;
        let axle_change = if axle_n > 0 {
            self.block_axle / axle_n as f64
        } else {
            0.0
        };
        self.block_axle = 0.0;
        self.block_axle_n = 0;
        self.last_contrasts = [front, rear, axle_change];
        let traction_rms = libm::sqrt(self.block_traction2 / axle_n.max(1) as f64);
        self.block_traction2 = 0.0;
        // What a slip slope off by `slip_slope_spread` of the learned one's low-friction part
        // would explain at this traction is not taken as a radius difference between axles.
        let low_friction_slope =
            (libm::fabs(self.slope_baseline) - car.dry_slip_slope_per_mps2).max(0.0);
        let slip_band = p.slip_slope_spread * low_friction_slope * traction_rms;
        let axle_radius =
            libm::copysign((libm::fabs(axle_change) - slip_band).max(0.0), axle_change);
        let block_mean = wheels_from_contrasts(front, rear, axle_radius);
        // From the learned radii (zero by construction), not from the first block: one
        // block's outlier (a stop-and-go start at 30 km/h moved an axle contrast by 1 %)
        // would otherwise stand in the offset for minutes and count as a decrease on every
        // wheel.
        let k = (elapsed / p.smoothing_s).min(1.0);
        for w in Wheel::ALL {
            self.smoothed[w] += k * (block_mean[w] - self.smoothed[w]);
        }
        self.follow_wear(elapsed * v);
        let offset = self.offset();
        // With GPS the common part follows the absolute radius's average, which is slower.
        let settle_s = if self.absolute() {
            p.smoothing_s.max(p.gps_smoothing_s)
        } else {
            p.smoothing_s
        };
        self.load_steps
            .block(elapsed, self.smoothed.map(|m| m + offset), settle_s);
        // The slip slope follows the friction; while it differs from the learned one, the
        // intercept is only as good as the slope change times the traction it was seen at.
        let slope_error = (self.axle.theta()[1] - self.slope_baseline) * traction_rms;
        self.track_towing(elapsed);
        // A block without low-traction driving says nothing about the axle contrast.
        let axle_var = if axle_n == 0 {
            AXLE_UNKNOWN * AXLE_UNKNOWN
        } else {
            // Block-to-block wander of the axle residual around its own running mean, as on
            // roads whose friction keeps changing.
            let [mean, var] = &mut self.axle_running;
            let k_mean = (elapsed / 60.0).min(1.0);
            let k_var = (elapsed / 300.0).min(1.0);
            *mean += k_mean * (axle_change - *mean);
            let d = axle_change - *mean;
            *var += k_var * (d * d - *var);
            self.axle_sd_blocks.variance().max(*var)
                + slope_error * slope_error
                + AXLE_FLOOR * AXLE_FLOOR
        };
        let moments = self.block_moments;
        self.block_moments = PerWheel::splat(Welford::default());
        // Each wheel's pressure change from its smoothed radius (and the curve's slope
        // there), and the loss common to all four (nothing without GPS: the fullest tyre is
        // the relative radii's zero).
        let changes =
            PerWheel::from_fn(|w| car.pressure_curve[w].pressure_change(self.smoothed[w] + offset));
        let forgiven = p
            .common_loss
            .forgiven(CommonLossBand::common_of(&changes.map(|(c, _)| -c)));
        let mut e = Evidence::available(1.0);
        for w in Wheel::ALL {
            let side_sd = self
                .side_sd
                .get(usize::from(w.axle() == itpms_core::Axle::Rear));
            let side_var = side_sd.map_or(0.0, Welford::variance);
            // The block mean of correlated ticks: about one independent value per
            // `TICK_CORRELATION` ticks.
            let within = moments[w].variance() * TICK_CORRELATION / n;
            let model = 0.25 * side_var + 0.25 * axle_var;
            let gain = elapsed / SCATTER_MEMORY_S;
            let scatter = self.scatter[w].add(block_mean[w], model, gain);
            let sigma = libm::sqrt(model.max(within).max(scatter)).max(p.sigma_floor);
            let decrease = -(block_mean[w] + offset);
            // The smoothed radius averages blocks with weight `k` (its variance `k / (2 - k)`
            // of a block's); without GPS the common part of the four radii is not seen at
            // all (the least-changed tyre is taken as unchanged), which the estimate states
            // as a spread of half the designed decrease.
            let unseen = if self.absolute() {
                0.0
            } else {
                0.5 * car.shift[w]
            };
            let estimate_sd = libm::sqrt(sigma * sigma * k / (2.0 - k) + unseen * unseen);
            // Decrease `shift` against the edge of the tolerated band, the loss common to all
            // four taken off while inside `common_loss`.
            let forgiven_radius = forgiven * car.radius_per_pressure[w];
            let (tolerance, shift) = (car.tolerance[w], car.shift[w]);
            let llr = gaussian_shift_llr(
                decrease - forgiven_radius - tolerance,
                shift - tolerance,
                sigma,
            );
            self.cusum[w].update(llr, sample.time_s);
            e.add(
                w,
                Hypothesis::Deflation,
                llr * DECISION_LEVEL / p.cusum_threshold,
            );
            let (change, slope) = changes[w];
            e.set_magnitude(
                w,
                Hypothesis::Deflation,
                Magnitude {
                    relative_change: change,
                    sd: estimate_sd * slope,
                },
            );
        }
        e
    }

    /// Learns again; the tyres stay as warm as they are.
    fn reset(&mut self) {
        if let Ok(fresh) = self.params.build_with(self.car) {
            let warm_up = self.warm_up;
            *self = fresh;
            self.warm_up = warm_up;
        }
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        w.f64(self.learned_s);
        for m in &self.side {
            w.f64s(m.theta().as_slice()).f64s(m.covariance().as_slice());
        }
        w.f64s(self.axle.theta().as_slice())
            .f64s(self.axle.covariance().as_slice())
            .f64(self.axle_baseline)
            .f64(self.slope_baseline)
            .f64s(&self.axle_sd_blocks.to_parts());
        for s in &self.side_sd {
            w.f64s(&s.to_parts());
        }
        w.f64s(&self.smoothed.into_array())
            // Where a flag of an earlier layout was.
            .bool(true)
            .f64s(&self.gps_baseline.to_parts())
            .f64(self.gps_dev)
            .u64(self.gps_fixes)
            .f64(self.gps_last_s);
        for (_, c) in self.cusum.iter() {
            w.f64(c.statistic()).f64(c.change_time_s());
        }
        // What the original carries over a gap, so that a restored detector goes on as it
        // would.
        w.f64s(&self.axle_running)
            .f64(self.low_friction_until_s)
            .f64(self.slip_excess)
            .f64(self.excess_time_s)
            .f64(self.clock.last_s())
            .f64(self.yaw_smoothed_radps)
            .f64s(&self.scatter.into_array().map(|s| s.to_parts()[0]))
            .f64s(&self.warm_up.parts())
            .f64s(&self.accel_offset.parts());
        // The block in progress and each wheel's last block radius: a snapshot taken
        // mid-drive goes on exactly (an ignition cycle's gap forgets them anyway).
        w.f64s(&self.block.to_parts())
            .f64s(&self.block_side)
            .f64(self.block_axle)
            .u64(self.block_axle_n)
            .f64(self.block_traction2);
        for (_, m) in self.block_moments.iter() {
            w.f64s(&m.to_parts());
        }
        w.f64s(&self.scatter.into_array().map(|s| s.to_parts()[1]))
            .f64s(&self.load_steps.parts())
            .f64s(&self.yaw_offset.parts())
            .f64s(&self.learn_offset.to_parts())
            .f64(self.learned_axle_baseline)
            .bool(self.anchoring)
            .f64(self.slope_growth)
            .bool(self.towing)
            .f64(self.wear_shift)
            .f64(self.common_wear);
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("radius-deviation", state);
        let mut next = self.clone();
        next.learned_s = r.f64()?;
        for m in &mut next.side {
            let mut theta = [0.0; SIDE_TERMS];
            let mut cov = [0.0; SIDE_TERMS * SIDE_TERMS];
            r.f64s(&mut theta)?;
            r.f64s(&mut cov)?;
            m.set(SVector::from(theta), SMatrix::from_column_slice(&cov))?;
        }
        let mut theta = [0.0; 2];
        let mut cov = [0.0; 4];
        r.f64s(&mut theta)?;
        r.f64s(&mut cov)?;
        if next.learned() {
            let ticks = next.params.axle_memory_s / 0.012;
            next.axle = Rls::new(SVector::from(theta), 1.0, 1.0 - 1.0 / ticks)?;
        }
        next.axle
            .set(SVector::from(theta), SMatrix::from_column_slice(&cov))?;
        next.axle_baseline = r.f64()?;
        next.slope_baseline = r.f64()?;
        let mut parts = [0.0; 3];
        r.f64s(&mut parts)?;
        next.axle_sd_blocks = Welford::from_parts(parts);
        for s in &mut next.side_sd {
            r.f64s(&mut parts)?;
            *s = Welford::from_parts(parts);
        }
        let mut smoothed = [0.0; 4];
        r.f64s(&mut smoothed)?;
        next.smoothed = PerWheel::from_array(smoothed);
        r.bool()?;
        r.f64s(&mut parts)?;
        next.gps_baseline = Welford::from_parts(parts);
        next.gps_dev = r.f64()?;
        next.gps_fixes = r.u64()?;
        next.gps_last_s = r.f64()?;
        for w in Wheel::ALL {
            let (s, t) = (r.f64()?, r.f64()?);
            next.cusum[w].restore(s, t)?;
        }
        let mut running = [0.0; 2];
        r.f64s(&mut running)?;
        let low_friction_until_s = r.f64()?;
        let slip_excess = r.f64()?;
        let excess_time_s = r.f64()?;
        let last_s = r.f64()?;
        // Absent from the states of older versions: it starts afresh.
        let yaw_smoothed_radps = if r.is_empty() { f64::NAN } else { r.f64()? };
        let mut scatter = [f64::NAN; 4];
        if !r.is_empty() {
            r.f64s(&mut scatter)?;
        }
        // Absent from a state of before it was kept: cold tyres.
        next.warm_up = self.car.warm_up;
        if !r.is_empty() {
            let mut parts = [0.0; WARM_UP_PARTS];
            r.f64s(&mut parts)?;
            next.warm_up.restore(parts)?;
        }
        // The accelerometer offset of the drive in progress (absent from an older state:
        // estimated afresh; it starts afresh anyway after an ignition cycle).
        next.accel_offset = AccelOffset::new(self.car.accel_offset_sd_mps2);
        if !r.is_empty() {
            let mut parts = [0.0; ACCEL_OFFSET_PARTS];
            r.f64s(&mut parts)?;
            next.accel_offset.restore(parts)?;
        }
        // The block in progress (absent from an older state: a fresh block).
        let mut block = None;
        if !r.is_empty() {
            let mut timer = [0.0; 3];
            r.f64s(&mut timer)?;
            let mut side = [0.0; 2];
            r.f64s(&mut side)?;
            let axle = r.f64()?;
            let axle_n = r.u64()?;
            let traction2 = r.f64()?;
            let mut moments = [Welford::default(); 4];
            for m in &mut moments {
                let mut p3 = [0.0; 3];
                r.f64s(&mut p3)?;
                *m = Welford::from_parts(p3);
            }
            let mut lasts = [f64::NAN; 4];
            r.f64s(&mut lasts)?;
            block = Some((timer, side, axle, axle_n, traction2, moments, lasts));
        }
        // The radius steps at load-change events (absent from an older state: every present
        // decrease is taken as a load's, fading as a counted load does).
        next.load_steps = LoadSteps::default();
        if r.is_empty() && next.learned() {
            next.load_steps.resumed(next.radius_change());
        } else if !r.is_empty() {
            let mut parts = [0.0; LOAD_STEPS_PARTS];
            r.f64s(&mut parts)?;
            next.load_steps = LoadSteps::from_parts(parts).ok_or_else(|| Error::Snapshot {
                detector: "radius-deviation".into(),
                reason: "the load steps are not a state".into(),
            })?;
        }
        // The yaw-rate offset of the drive in progress (absent from an older state: measured
        // afresh, as after an ignition cycle).
        next.yaw_offset = YawOffset::default();
        if !r.is_empty() {
            let mut parts = [0.0; YAW_OFFSET_PARTS];
            r.f64s(&mut parts)?;
            next.yaw_offset.restore(parts)?;
        }
        // The learning drive's offset (absent from an older state: the intercept as it is).
        next.learn_offset = Welford::default();
        next.learned_axle_baseline = next.axle_baseline;
        next.anchoring = false;
        if !r.is_empty() {
            let mut parts = [0.0; 3];
            r.f64s(&mut parts)?;
            next.learn_offset = Welford::from_parts(parts);
            next.learned_axle_baseline = r.f64()?;
            next.anchoring = r.bool()?;
        }
        // Whether something is pulled (absent from an older state: nothing seen yet).
        next.slope_growth = f64::NAN;
        next.towing = false;
        if !r.is_empty() {
            next.slope_growth = r.f64()?;
            next.towing = r.bool()?;
        }
        // The wear followed since the reset (absent from an older state: none yet).
        next.wear_shift = 0.0;
        if !r.is_empty() {
            next.wear_shift = r.f64()?;
        }
        // The wear of all four followed since the reset (absent from an older state: none
        // yet).
        next.common_wear = 0.0;
        if !r.is_empty() {
            next.common_wear = r.f64()?;
        }
        r.finish()?;
        if !(next.learned_s.is_finite()
            && next.wear_shift.is_finite()
            && next.common_wear.is_finite()
            && next.gps_dev.is_finite()
            && next.axle_baseline.is_finite()
            && next.learned_axle_baseline.is_finite()
            && next.learn_offset.mean.is_finite())
            || next.smoothed.iter().any(|(_, x)| !x.is_finite())
        {
            return Err(Error::Snapshot {
                detector: "radius-deviation".into(),
                reason: "state holds a non-finite value".into(),
            });
        }
        next.block.forget();
        next.clear_block_sums();
        let restored_lasts = block.map(|(timer, side, axle, axle_n, traction2, moments, lasts)| {
            next.block = BlockTimer::from_parts(timer);
            next.block_side = side;
            next.block_axle = axle;
            next.block_axle_n = axle_n;
            next.block_traction2 = traction2;
            next.block_moments = PerWheel::from_array(moments);
            lasts
        });
        next.lat_range_mps2 = if next.learned() {
            next.learned_lat_range()
        } else {
            f64::INFINITY
        };
        next.axle_running = running.map(|x| if x.is_finite() { x } else { 0.0 });
        next.low_friction_until_s = if low_friction_until_s.is_nan() {
            f64::NEG_INFINITY
        } else {
            low_friction_until_s
        };
        next.slip_excess = if slip_excess.is_finite() {
            slip_excess
        } else {
            0.0
        };
        next.excess_time_s = if excess_time_s.is_nan() {
            f64::NEG_INFINITY
        } else {
            excess_time_s
        };
        next.clock.resume_at(last_s);
        next.yaw_smoothed_radps = yaw_smoothed_radps;
        // The next block is compared with the last one before the snapshot where the state
        // holds it (an older state: it is not).
        let lasts = restored_lasts.unwrap_or([f64::NAN; 4]);
        let mut i = 0;
        next.scatter = PerWheel::from_array(scatter.map(|x| {
            let last = lasts.get(i).copied().unwrap_or(f64::NAN);
            i += 1;
            Scatter::from_parts([x, last])
        }));
        *self = next;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn following(smoothed: PerWheel<f64>, km: f64) -> f64 {
        let mut d = RadiusDeviation::new().unwrap_or_else(|e| panic!("{e}"));
        d.smoothed = smoothed;
        d.follow_wear(km * 1000.0);
        d.wear_shift()
    }

    /// The relative radii of a change `dr` (fractions) on each wheel, as the smoothed
    /// residuals hold them (the four sum to zero).
    fn relative(dr: [f64; 4]) -> PerWheel<f64> {
        let mean = dr.iter().sum::<f64>() / 4.0;
        PerWheel::from_array(dr.map(|x| x - mean))
    }

    #[test]
    fn wear_of_both_tyres_of_an_axle_is_followed_at_the_rate_bound() {
        let rate = RadiusParams::default().wear_rate_per_km;
        // Both fronts 0.2 % smaller: the axle contrast moves by -0.2 %.
        let fronts = relative([-0.002, -0.002, 0.0, 0.0]);
        // 100 km allow 100 * rate; 100 000 km more than the whole change.
        assert!((following(fronts, 100.0) + 100.0 * rate).abs() < 1e-15);
        assert!((following(fronts, 100_000.0) + 0.002).abs() < 1e-12);
        // Both rears (a rear-driven car's wear) the other way.
        let rears = relative([0.0, 0.0, -0.002, -0.002]);
        assert!((following(rears, 100_000.0) - 0.002).abs() < 1e-12);
    }

    #[test]
    fn one_tyres_loss_is_not_taken_for_wear() {
        for w in 0..4 {
            let mut dr = [0.0; 4];
            dr[w] = -0.005;
            let shift = following(relative(dr), 100_000.0);
            assert!(shift.abs() < 1e-12, "wheel {w}: {shift}");
        }
        // Nor a diagonal or a side pair.
        for dr in [[-0.005, 0.0, 0.0, -0.005], [-0.005, 0.0, -0.005, 0.0]] {
            let shift = following(relative(dr), 100_000.0);
            assert!(shift.abs() < 1e-12, "{dr:?}: {shift}");
        }
        // Wear under a loss of one tyre: the wear alone is followed.
        let shift = following(relative([-0.007, -0.002, 0.0, 0.0]), 100_000.0);
        assert!((shift + 0.002).abs() < 1e-12, "{shift}");
        // A NaN distance follows nothing.
        assert_eq!(
            following(relative([-0.002, -0.002, 0.0, 0.0]), f64::NAN),
            0.0
        );
    }

    /// The wear of all four followed over `km` in `steps` equal parts, each wheel's
    /// absolute radius changed by `dr` as the GPS sees it.
    fn common_following(dr: [f64; 4], km: f64, steps: u32, driven: DrivenAxle) -> f64 {
        let mut d = RadiusDeviation::new().unwrap_or_else(|e| panic!("{e}"));
        d.car.geometry.driven = driven;
        d.smoothed = relative(dr);
        d.gps_fixes = d.params.gps_min_fixes;
        let [a, b] = d.car.geometry.reference_wheels();
        d.gps_dev = 0.5 * (dr[a.index()] + dr[b.index()]);
        for _ in 0..steps {
            d.follow_wear(km * 1000.0 / f64::from(steps));
        }
        d.common_wear()
    }

    #[test]
    fn wear_of_all_four_is_followed_with_gps_at_the_rate_bound() {
        let rate = RadiusParams::default().common_wear_rate_per_km;
        let all = [-0.003; 4];
        // 1000 km allow 1000 * rate, twice that on an all-wheel-drive car.
        let c = common_following(all, 1000.0, 1, DrivenAxle::Front);
        assert!((c + 1000.0 * rate).abs() < 1e-15, "{c}");
        let c = common_following(all, 1000.0, 1, DrivenAxle::All);
        assert!((c + 2000.0 * rate).abs() < 1e-15, "{c}");
        // Followed up to the change and no further.
        let c = common_following(all, 100_000.0, 20, DrivenAxle::Front);
        assert!((c + 0.003).abs() < 1e-12, "{c}");
        // The fullest tyre's change is what is followed: the front axle's wear beyond the
        // rears' is the axle contrast's.
        let fronts_more = [-0.005, -0.005, -0.002, -0.002];
        let c = common_following(fronts_more, 100_000.0, 20, DrivenAxle::Front);
        assert!((c + 0.002).abs() < 1e-12, "{c}");
    }

    #[test]
    fn one_tyres_loss_and_a_growth_are_not_taken_for_wear_of_all_four() {
        for w in 0..4 {
            let mut dr = [0.0; 4];
            dr[w] = -0.005;
            let c = common_following(dr, 100_000.0, 20, DrivenAxle::Front);
            assert!(c.abs() < 1e-12, "wheel {w}: {c}");
        }
        // All four grown (a warm season against a winter reset): wear only shrinks.
        let c = common_following([0.003; 4], 100_000.0, 20, DrivenAxle::Front);
        assert_eq!(c, 0.0);
        // Without GPS nothing is followed.
        let mut d = RadiusDeviation::new().unwrap_or_else(|e| panic!("{e}"));
        d.smoothed = relative([-0.003; 4]);
        d.gps_dev = -0.003;
        d.follow_wear(1e8);
        assert_eq!(d.common_wear(), 0.0);
    }
}
