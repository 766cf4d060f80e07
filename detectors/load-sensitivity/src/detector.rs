//! The load-sensitivity detector.
//!
//! In a turn the lateral load transfer moves load from the inner to the outer wheels, and the
//! rolling radius follows the load: per axle, the side contrast of the log radii
//! `c = ln r_L - ln r_R` (cornering geometry divided out of the wheel speeds) grows with the
//! lateral acceleration. Its slope `k = dc/da_y = 2 s dF / r` is the tyre's load sensitivity
//! `s = dr/dFz` times the load transferred per unit of lateral acceleration `dF`
//! (`m h / t` per axle, shared by the roll stiffness).
//!
//! - Added load raises `dF` with the mass: about +19 % for +300 kg on the default car.
//! - An under-inflated radial tyre is *less* load-sensitive (Yanase 2005, thesis 2.2.5):
//!   about -11 % at -20 % pressure for the default tyre. Relative radius methods cannot see all
//!   four tyres deflating; the slope can.
//!
//! After a reset the detector learns, per axle,
//! `c = b + k a_y + q a_t a_y + g a_y / v^2 + h / v` (`a_t a_y`: the driven axle's inner wheel
//! slipping more under traction in a turn; `a_y / v^2` and `1 / v`: a scale error and a bias
//! of the yaw rate that compensates the cornering geometry) over blocks of valid driving, until the slope
//! is known to `learn_slope_sd` relative. Then it freezes the model, tracks the intercept `b`
//! on near-straight blocks (a single deflated tyre moves it) and tests every cornering block's
//! residual for a relative slope change `x`: one CUSUM for an increase (load), one for a
//! decrease (deflation of that axle's tyres). Evidence is per wheel of a tested axle:
//! `LoadIncrease` is the block's log-likelihood ratio of added load (`+load_shift`) against
//! deflation (`-deflation_shift`), the sequential form of [`LoadSensitivity::discrimination`];
//! `Deflation` is the slope-decrease test against nominal (negative when the slope grew,
//! which is evidence against a diffusion).
//!
//! The driven axle's side contrast also carries traction slip, which grows as the inner
//! wheel unloads in a turn and changes with the road's friction and the drive force (on the
//! default front-driven car, about 15 % of the load-transfer slope, and it wanders by as much
//! over a drive). So by default only the free-rolling axle is tested
//! (`test_driven_axle = false`); the driven axle's slope change is still estimated and
//! reported. On an all-wheel-drive car both axles are tested.
//!
//! The longitudinal counterpart (front-rear contrast against longitudinal transfer) is not
//! used: on a two-wheel-drive car the driven wheels' traction slip moves that contrast about
//! ten times as much as the load transfer does.

use alloc::vec::Vec;

use itpms_core::decision::{Cusum, gaussian_shift_llr};
use itpms_core::estimation::Rls;
use itpms_core::inputs::{
    BlockTimer, DrivingLimits, TickClock, Welford, WheelInputs, read_accel_long,
};
use itpms_core::{
    Axle, DECISION_LEVEL, Detector, DrivenAxle, Error, Evidence, Hypothesis, Magnitude,
    OperatingZone, RoadLoad, SignalId, SignalSet, StateReader, StateWriter, Unavailable,
    VehicleContext, VehicleDescription, VehicleGeometry, VehicleSample, Wheel, WheelSet,
};
use nalgebra::{SMatrix, SVector};
use serde::{Deserialize, Serialize};

/// Ticks over which wheel-speed noise stays correlated (road, wheel hop, encoder), about
/// 0.1 s at the usual 12 ms tick.
const TICK_CORRELATION: f64 = 8.0;
/// A near-straight block residual this many block standard deviations from the intercept is
/// a jump of the intercept (a tyre's radius changed).
const INTERCEPT_JUMP_SIGMAS: f64 = 6.0;
/// Number of regressors of the side-contrast model.
const N: usize = 5;

/// Parameters of [`LoadSensitivity`]: its own tuning. The geometry, the road load and the
/// slope decrease a deflated tyre gives on each axle (from the tyre model's load sensitivity
/// at `design_loss`) are derived from the [`VehicleDescription`] by
/// [`build_for`](Self::build_for); the slopes themselves are learned after a reset. The load
/// shift is relative: the slope grows with the mass, so `load_shift` is the design added
/// load as a share of the curb mass.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LoadParams {
    /// Speed and acceleration limits.
    pub limits: DrivingLimits,
    /// Length of a block, s of valid driving.
    pub block_s: f64,
    /// Least valid driving to learn the slopes after a reset, s.
    pub learn_s: f64,
    /// Relative standard deviation of the learned slopes that ends learning.
    pub learn_slope_sd: f64,
    /// Blocks with less mean |lateral acceleration| carry no slope information and track the
    /// intercept instead, m/s^2.
    pub min_block_lat_mps2: f64,
    /// Memory of the intercept tracking, s of near-straight driving.
    pub intercept_memory_s: f64,
    /// Memory of the smoothed slope change, s of valid driving.
    pub slope_memory_s: f64,
    /// A standstill (or a silent bus) at least this long starts a new segment: load changes
    /// and tyre work happen there, so the slope change is estimated afresh, s.
    pub segment_stop_s: f64,
    /// Log-likelihood ratio at which [`LoadSensitivity::discrimination`] decides between
    /// added load and deflation.
    pub decision_llr: f64,
    /// How long after slip control the detector waits (low friction), s.
    pub low_friction_hold_s: f64,
    /// Relative slope change still taken as nominal (warm-up, a passenger), fraction.
    pub tolerance: f64,
    /// Relative slope increase the load test is designed for (the lateral load transfer
    /// grows with the mass: +300 kg on the default car is about +0.19).
    pub load_shift: f64,
    /// The share of their air the tyres of an axle have lost that the deflation test is
    /// designed for (0.2: -20 %).
    pub design_loss: f64,
    /// The share of the slope decrease the tyre model gives at that loss that the deflation
    /// test is designed for (about 0.11 with the default tyre, so 0.95 gives 0.10).
    pub deflation_share: f64,
    /// Least block standard deviation of the side contrast, fraction of radius.
    pub sigma_floor: f64,
    /// CUSUM threshold of the detector's own decisions.
    pub cusum_threshold: f64,
    /// Also test the driven axle's slope (its traction slip wanders with friction).
    pub test_driven_axle: bool,
}

impl Default for LoadParams {
    fn default() -> Self {
        LoadParams {
            limits: DrivingLimits {
                min_speed_mps: 40.0 / 3.6,
                max_accel_lat_mps2: 4.0,
                ..DrivingLimits::default()
            },
            block_s: 1.0,
            learn_s: 600.0,
            learn_slope_sd: 0.03,
            min_block_lat_mps2: 0.7,
            intercept_memory_s: 120.0,
            slope_memory_s: 3600.0,
            segment_stop_s: 60.0,
            decision_llr: 4.6,
            low_friction_hold_s: 600.0,
            tolerance: 0.05,
            load_shift: 0.15,
            design_loss: 0.2,
            deflation_share: 0.95,
            sigma_floor: 1e-4,
            cusum_threshold: 25.0,
            test_driven_axle: false,
        }
    }
}

/// What [`LoadSensitivity`] takes from the [`VehicleDescription`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LoadCar {
    /// The geometry.
    pub geometry: VehicleGeometry,
    /// The road load.
    pub road_load: RoadLoad,
    /// Front and rear: the relative slope decrease the deflation test is designed for.
    pub deflation_shift: [f64; 2],
}

impl LoadCar {
    /// What `params` make of `vehicle`.
    pub fn of(vehicle: &VehicleDescription, params: &LoadParams) -> Result<Self, Error> {
        vehicle.check()?;
        Error::check_range("design_loss", params.design_loss, 0.05, 0.5)?;
        Error::check_range("deflation_share", params.deflation_share, 0.05, 2.0)?;
        let mut deflation_shift = [0.0; 2];
        for (shift, axle) in deflation_shift.iter_mut().zip([Axle::Front, Axle::Rear]) {
            let tyre = vehicle.tyre(axle).check()?;
            let p = vehicle.axle(axle).placard_pressure_kpa * 1e3;
            let fall = 1.0
                - tyre.load_sensitivity_m_per_n((1.0 - params.design_loss) * p)
                    / tyre.load_sensitivity_m_per_n(p);
            *shift = Error::check_range(
                "deflation_shift",
                params.deflation_share * fall,
                params.tolerance + 1e-6,
                0.9,
            )?;
        }
        Ok(LoadCar {
            geometry: vehicle.geometry().check()?,
            road_load: vehicle.road_load(),
            deflation_shift,
        })
    }
}

impl LoadParams {
    /// Checks the parameters, naming the field in the error, and builds the detector for the
    /// default vehicle.
    pub fn build(self) -> Result<LoadSensitivity, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<LoadSensitivity, Error> {
        let car = LoadCar::of(vehicle, &self)?;
        self.build_with(car)
    }

    fn build_with(self, car: LoadCar) -> Result<LoadSensitivity, Error> {
        self.limits.check()?;
        Error::check_range("block_s", self.block_s, 0.05, 60.0)?;
        Error::check_positive("learn_s", self.learn_s)?;
        Error::check_range("learn_slope_sd", self.learn_slope_sd, 1e-4, 1.0)?;
        Error::check_range(
            "min_block_lat_mps2",
            self.min_block_lat_mps2,
            0.05,
            self.limits.max_accel_lat_mps2,
        )?;
        Error::check_positive("intercept_memory_s", self.intercept_memory_s)?;
        Error::check_positive("slope_memory_s", self.slope_memory_s)?;
        Error::check_range("segment_stop_s", self.segment_stop_s, 0.0, 1e6)?;
        Error::check_positive("decision_llr", self.decision_llr)?;
        Error::check_range("low_friction_hold_s", self.low_friction_hold_s, 0.0, 1e6)?;
        Error::check_range("tolerance", self.tolerance, 0.0, 0.5)?;
        Error::check_range("load_shift", self.load_shift, self.tolerance + 1e-6, 2.0)?;
        Error::check_positive("sigma_floor", self.sigma_floor)?;
        let cusum = Cusum::new(self.cusum_threshold)?;
        let model = Rls::new(SVector::zeros(), 1.0, 1.0)?;
        let zone = self
            .limits
            .zone(SignalSet::of(&[SignalId::WheelSpeed, SignalId::AccelLong]))?;
        Ok(LoadSensitivity {
            params: self,
            car,
            zone,
            clock: TickClock::new(0.5),
            low_friction_until_s: f64::NEG_INFINITY,
            stopped_since_s: None,
            last_time_s: f64::NAN,
            learned_s: 0.0,
            learned: false,
            axles: [AxleState::new(model, cusum); 2],
            block: BlockTimer::default(),
        })
    }
}

/// What the detector has learned and is testing on one axle.
#[derive(Clone, Copy, Debug)]
struct AxleState {
    /// Side-contrast model (frozen after learning).
    model: Rls<N>,
    /// Block residuals of the last third of learning.
    residuals: Welford,
    /// Intercept drift since learning.
    intercept: f64,
    /// The slope test waits until then for the intercept to settle, s.
    hold_until_s: f64,
    /// Inverse-variance weighted, exponentially forgetting sums of the slope change.
    weight: f64,
    weighted_change: f64,
    up: Cusum,
    down: Cusum,
    /// Sums of the block in progress: contrast, regressors, contrast moments.
    sum_c: f64,
    sum_phi: [f64; N],
    moments: Welford,
}

impl AxleState {
    fn new(model: Rls<N>, cusum: Cusum) -> Self {
        AxleState {
            model,
            residuals: Welford::default(),
            intercept: 0.0,
            hold_until_s: f64::NEG_INFINITY,
            weight: 0.0,
            weighted_change: 0.0,
            up: cusum,
            down: cusum,
            sum_c: 0.0,
            sum_phi: [0.0; N],
            moments: Welford::default(),
        }
    }

    fn clear_block(&mut self) {
        self.sum_c = 0.0;
        self.sum_phi = [0.0; N];
        self.moments = Welford::default();
    }

    /// Learned slope `k` and its standard deviation, from the block residual spread.
    fn slope(&self) -> (f64, f64) {
        let k = self.model.theta()[1];
        let var = self.residuals.variance() * self.model.covariance()[(1, 1)];
        (k, libm::sqrt(var.max(0.0)))
    }

    /// Relative slope change in the current segment and its standard deviation, which holds
    /// the uncertainty of the learned slope (NaN before any cornering block).
    fn change(&self) -> (f64, f64) {
        let (k, k_sd) = self.slope();
        if self.weight > 0.0 && k > 0.0 {
            let base = k_sd / k;
            (
                self.weighted_change / self.weight,
                libm::sqrt(1.0 / self.weight + base * base),
            )
        } else {
            (f64::NAN, f64::NAN)
        }
    }
}

/// What changed, when the detector can tell: see [`LoadSensitivity::discrimination`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LoadOrDeflation {
    /// The slope grew as added load makes it.
    LoadIncrease,
    /// The slope fell as under-inflated tyres make it.
    Deflation,
}

/// The detector's own decision: see [`LoadSensitivity::verdict`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LoadVerdict {
    /// The slope grew on an axle beyond the tolerance: load was added (no fault).
    pub load_increase: bool,
    /// The tyres on the axles whose slope fell: deflation.
    pub deflated: WheelSet,
}

/// The load-sensitivity detector; see the module documentation.
#[derive(Clone, Debug)]
pub struct LoadSensitivity {
    params: LoadParams,
    car: LoadCar,
    zone: OperatingZone,
    clock: TickClock,
    low_friction_until_s: f64,
    /// Start of the standstill in progress.
    stopped_since_s: Option<f64>,
    /// Time of the previous sample (for silent-bus gaps).
    last_time_s: f64,
    learned_s: f64,
    learned: bool,
    /// Front, rear.
    axles: [AxleState; 2],
    block: BlockTimer,
}

/// Log-likelihood ratio of a relative slope change `x` (standard deviation `sd`) under added
/// load (`+load_shift`) against deflation (`-deflation_shift`).
fn load_versus_deflation(p: &LoadParams, deflation_shift: f64, x: f64, sd: f64) -> f64 {
    let (hi, lo) = (p.load_shift, -deflation_shift);
    (hi - lo) * (x - 0.5 * (hi + lo)) / (sd * sd)
}

/// Whether axle `index` (front 0, rear 1) of a car driven on `driven` is tested with
/// parameters `p`.
fn tested(p: &LoadParams, driven: DrivenAxle, index: usize) -> bool {
    let driven = match driven {
        DrivenAxle::Front => index == 0,
        DrivenAxle::Rear => index == 1,
        DrivenAxle::All => false,
    };
    p.test_driven_axle || !driven
}

fn axle_wheels(index: usize) -> WheelSet {
    WheelSet::axle(if index == 0 { Axle::Front } else { Axle::Rear })
}

impl LoadSensitivity {
    /// The detector with default parameters.
    pub fn new() -> Result<Self, Error> {
        LoadParams::default().build()
    }

    /// The parameters.
    pub fn params(&self) -> &LoadParams {
        &self.params
    }

    /// Whether the slopes have been learned since the last reset.
    pub fn learned(&self) -> bool {
        self.learned
    }

    /// Learned slope of the side contrast against lateral acceleration per axle (front,
    /// rear), per m/s^2, with its standard deviation.
    pub fn learned_slopes(&self) -> [(f64, f64); 2] {
        self.axles.map(|a| a.slope())
    }

    /// Standard deviation of the learning blocks' side-contrast residuals per axle (front,
    /// rear), fraction of radius.
    pub fn residual_sd(&self) -> [f64; 2] {
        self.axles.map(|a| libm::sqrt(a.residuals.variance()))
    }

    /// Relative slope change since learning per axle (front, rear), smoothed over
    /// `slope_memory_s`, with its standard deviation; NaN before learning or cornering.
    pub fn slope_change(&self) -> [(f64, f64); 2] {
        if self.learned {
            self.axles.map(|a| a.change())
        } else {
            [(f64::NAN, f64::NAN); 2]
        }
    }

    /// Log-likelihood ratio of added load (a relative slope change of `+load_shift`) against
    /// deflation (`-deflation_shift`) from the tested axles' slope changes in the current
    /// segment; 0 before learning or cornering.
    pub fn load_versus_deflation_llr(&self) -> f64 {
        if !self.learned {
            return 0.0;
        }
        let p = &self.params;
        self.axles
            .iter()
            .enumerate()
            .filter(|(i, _)| tested(p, self.car.geometry.driven, *i))
            .map(|(i, a)| {
                let (x, sd) = a.change();
                let shift = self.car.deflation_shift.get(i).copied().unwrap_or(f64::NAN);
                let llr = load_versus_deflation(p, shift, x, sd);
                if llr.is_finite() { llr } else { 0.0 }
            })
            .sum()
    }

    /// Which of added load and deflation the slope change points to, once the evidence
    /// reaches `decision_llr` either way; `None` while undecided. This answers "which" when
    /// another detector (for example the GPS absolute radius) has seen all four radii
    /// shrink; it does not by itself say that anything changed (see
    /// [`verdict`](Self::verdict)).
    pub fn discrimination(&self) -> Option<LoadOrDeflation> {
        let llr = self.load_versus_deflation_llr();
        if llr >= self.params.decision_llr {
            Some(LoadOrDeflation::LoadIncrease)
        } else if llr <= -self.params.decision_llr {
            Some(LoadOrDeflation::Deflation)
        } else {
            None
        }
    }

    /// Starts a new segment: the slope change is estimated afresh.
    fn new_segment(&mut self, time_s: f64) {
        for a in &mut self.axles {
            a.weight = 0.0;
            a.weighted_change = 0.0;
            // Tyre work in the stop may have moved the intercept.
            a.hold_until_s = time_s + self.params.intercept_memory_s;
        }
    }

    /// The detector's own decision from its CUSUMs.
    pub fn verdict(&self) -> LoadVerdict {
        let mut v = LoadVerdict {
            load_increase: false,
            deflated: WheelSet::EMPTY,
        };
        for (i, a) in self.axles.iter().enumerate() {
            v.load_increase |= a.up.alarm();
            if a.down.alarm() {
                v.deflated = v.deflated.union(axle_wheels(i));
            }
        }
        v
    }

    /// Wheels whose tyres the detector takes as deflated (for harnesses that read a wheel
    /// set).
    pub fn alarm(&self) -> WheelSet {
        self.verdict().deflated
    }

    fn clear_blocks(&mut self) {
        for a in &mut self.axles {
            a.clear_block();
        }
    }

    /// Ends learning if enough driving and cornering were seen.
    fn try_finish_learning(&mut self) {
        let p = &self.params;
        let enough = self.axles.iter().enumerate().all(|(i, a)| {
            let (k, sd) = a.slope();
            !tested(p, self.car.geometry.driven, i)
                || (a.residuals.n >= 30 && k > 0.0 && sd <= p.learn_slope_sd * k)
        });
        if self.learned_s >= p.learn_s && enough {
            self.learned = true;
        }
    }

    /// Closes the block of axle `i` (mean contrast `c`, mean regressors `phi`, `n` ticks,
    /// `elapsed_s` of driving) and returns its evidence: (load-against-deflation LLR,
    /// slope-decrease LLR).
    fn close_block(
        &mut self,
        i: usize,
        c: f64,
        phi: &SVector<f64, N>,
        n: f64,
        elapsed_s: f64,
        time_s: f64,
    ) -> (f64, f64) {
        let p = self.params;
        let car = self.car;
        let deflation_shift = car.deflation_shift.get(i).copied().unwrap_or(f64::NAN);
        let Some(a) = self.axles.get_mut(i) else {
            return (0.0, 0.0);
        };
        if !self.learned {
            a.model.update(phi, c);
            if self.learned_s > p.learn_s * 2.0 / 3.0 {
                a.residuals.add(c - phi.dot(a.model.theta()));
            }
            return (0.0, 0.0);
        }
        let residual = c - phi.dot(a.model.theta()) - a.intercept;
        let a_y = phi[1];
        let within = a.moments.variance() * TICK_CORRELATION / n;
        let sigma = libm::sqrt(a.residuals.variance().max(within)).max(p.sigma_floor);
        if libm::fabs(a_y) < p.min_block_lat_mps2 {
            // Near-straight: the intercept (a single tyre's radius change moves it). A jump
            // far beyond the block noise is followed quickly, and the slope test waits until
            // the intercept has settled: an intercept error in a turn looks like a slope
            // change of either sign.
            let jump = libm::fabs(residual) > INTERCEPT_JUMP_SIGMAS * sigma;
            if jump {
                a.hold_until_s = time_s + p.intercept_memory_s;
            }
            let memory = if time_s < a.hold_until_s {
                p.intercept_memory_s / 6.0
            } else {
                p.intercept_memory_s
            };
            let k = (elapsed_s / memory).min(1.0);
            a.intercept += k * residual;
            return (0.0, 0.0);
        }
        if time_s < a.hold_until_s {
            return (0.0, 0.0);
        }
        let (slope, _) = a.slope();
        // One block cannot move the test by more than a few design shifts.
        let limit = 2.0 * (p.load_shift + deflation_shift);
        let x = (residual / (slope * a_y)).clamp(-limit, limit);
        let sd = sigma / libm::fabs(slope * a_y);
        if !(x.is_finite() && sd.is_finite() && sd > 0.0) {
            return (0.0, 0.0);
        }
        let forget = libm::exp(-elapsed_s / p.slope_memory_s);
        a.weight = forget * a.weight + 1.0 / (sd * sd);
        a.weighted_change = forget * a.weighted_change + x / (sd * sd);
        if !tested(&p, car.geometry.driven, i) {
            return (0.0, 0.0);
        }
        let up = gaussian_shift_llr(x - p.tolerance, p.load_shift - p.tolerance, sd);
        let down = gaussian_shift_llr(-x - p.tolerance, deflation_shift - p.tolerance, sd);
        a.up.update(up, time_s);
        a.down.update(down, time_s);
        // What `discrimination` sums, block by block.
        (load_versus_deflation(&p, deflation_shift, x, sd), down)
    }
}

impl Detector for LoadSensitivity {
    fn name(&self) -> &str {
        "load-sensitivity"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let p = self.params;
        if let Err(reason) = self.clock.advance(sample.time_s) {
            if reason == Unavailable::TimeGap {
                self.block.forget();
                self.clear_blocks();
                // A silent bus (ignition off) is a stop from the last sample on.
                if self.stopped_since_s.is_none() && self.last_time_s.is_finite() {
                    self.stopped_since_s = Some(self.last_time_s);
                }
            }
            return Evidence::unavailable(reason);
        }
        self.last_time_s = sample.time_s;
        let standstill = Wheel::ALL.iter().all(|&w| {
            sample.wheel_speed_radps[w]
                .finite()
                .is_some_and(|o| libm::fabs(o) * self.car.geometry.nominal_rolling_radius_m < 0.5)
        });
        if standstill {
            self.stopped_since_s.get_or_insert(sample.time_s);
        }
        let inputs = match WheelInputs::read(sample, &self.car.geometry, p.limits.min_speed_mps) {
            Ok(i) => i,
            Err(reason) => return Evidence::unavailable(reason),
        };
        if let Some(since) = self.stopped_since_s.take()
            && sample.time_s - since >= p.segment_stop_s
        {
            self.new_segment(sample.time_s);
        }
        let a_x = match read_accel_long(sample) {
            Ok(a) => a,
            Err(reason) => return Evidence::unavailable(reason),
        };
        let v = inputs.speed_mps;
        // Load transfer follows the lateral acceleration; the kinematic one from the yaw
        // rate stands in when the accelerometer is missing.
        let a_y = sample
            .accel_lat_mps2
            .finite()
            .unwrap_or(v * inputs.yaw_radps);
        let a_t = self.car.road_load.tractive_accel_mps2(a_x, v);
        if sample.abs_active.get() == Some(true) || sample.esc_active.get() == Some(true) {
            self.low_friction_until_s = sample.time_s + p.low_friction_hold_s;
        }
        if sample.braking_or_slip_control()
            || sample.time_s < self.low_friction_until_s
            || !p.limits.admits(a_x, a_y, a_t)
        {
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        let log_r = inputs.compensated().map(|w| -libm::log(w));
        let contrast = [log_r.fl - log_r.fr, log_r.rl - log_r.rr];
        let phi = [1.0, a_y, a_t * a_y, a_y / (v * v), 1.0 / v];
        let dt = self.block.tick(sample.time_s);
        if !self.learned {
            self.learned_s += dt;
        }
        for (a, c) in self.axles.iter_mut().zip(contrast) {
            a.sum_c += c;
            for (s, x) in a.sum_phi.iter_mut().zip(phi) {
                *s += x;
            }
            a.moments.add(c);
        }
        if !self.block.full(p.block_s) {
            return if self.learned {
                Evidence::available(1.0)
            } else {
                Evidence::unavailable(Unavailable::Learning)
            };
        }
        let n = self.block.n as f64;
        let elapsed = self.block.elapsed_s;
        self.block.restart();
        let was_learned = self.learned;
        let mut e = Evidence::available(1.0);
        for i in 0..2 {
            let Some(a) = self.axles.get(i) else { continue };
            let c = a.sum_c / n;
            let phi = SVector::from(a.sum_phi.map(|x| x / n));
            let (up, down) = self.close_block(i, c, &phi, n, elapsed, sample.time_s);
            if let Some(a) = self.axles.get_mut(i) {
                a.clear_block();
            }
            if !was_learned {
                continue;
            }
            let (change, sd) = self
                .axles
                .get(i)
                .map_or((f64::NAN, f64::NAN), |a| a.change());
            for w in axle_wheels(i).iter() {
                // Load evidence is the load-against-deflation test, scaled so that its
                // decision level is the discrimination's; deflation evidence is the
                // slope-decrease CUSUM's, scaled by its threshold.
                e.add(
                    w,
                    Hypothesis::LoadIncrease,
                    up * DECISION_LEVEL / p.decision_llr,
                );
                e.add(
                    w,
                    Hypothesis::Deflation,
                    down * DECISION_LEVEL / p.cusum_threshold,
                );
                if change.is_finite() {
                    e.set_magnitude(
                        w,
                        Hypothesis::LoadIncrease,
                        Magnitude {
                            relative_change: change,
                            sd,
                        },
                    );
                }
            }
        }
        if !was_learned {
            self.try_finish_learning();
            return Evidence::unavailable(Unavailable::Learning);
        }
        e
    }

    fn reset(&mut self) {
        if let Ok(fresh) = self.params.build_with(self.car) {
            *self = fresh;
        }
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        w.f64(self.learned_s).bool(self.learned);
        for a in &self.axles {
            w.f64s(a.model.theta().as_slice())
                .f64s(a.model.covariance().as_slice())
                .f64s(&a.residuals.to_parts())
                .f64(a.intercept)
                .f64(a.hold_until_s)
                .f64(a.weight)
                .f64(a.weighted_change);
            for c in [&a.up, &a.down] {
                w.f64(c.statistic()).f64(c.change_time_s());
            }
        }
        // What the original carries over a gap, so that a restored detector goes on as it
        // would.
        w.f64(self.low_friction_until_s)
            .f64(self.stopped_since_s.unwrap_or(f64::NAN))
            .f64(self.last_time_s)
            .f64(self.clock.last_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("load-sensitivity", state);
        let mut next = self.clone();
        next.learned_s = r.f64()?;
        next.learned = r.bool()?;
        for a in &mut next.axles {
            let mut theta = [0.0; N];
            let mut cov = [0.0; N * N];
            r.f64s(&mut theta)?;
            r.f64s(&mut cov)?;
            a.model
                .set(SVector::from(theta), SMatrix::from_column_slice(&cov))?;
            let mut parts = [0.0; 3];
            r.f64s(&mut parts)?;
            a.residuals = Welford::from_parts(parts);
            a.intercept = r.f64()?;
            a.hold_until_s = r.f64()?;
            a.weight = r.f64()?;
            a.weighted_change = r.f64()?;
            for c in [&mut a.up, &mut a.down] {
                let (s, t) = (r.f64()?, r.f64()?);
                c.restore(s, t)?;
            }
            a.clear_block();
        }
        let low_friction_until_s = r.f64()?;
        let stopped_since_s = r.f64()?;
        let last_time_s = r.f64()?;
        let clock_last_s = r.f64()?;
        r.finish()?;
        next.low_friction_until_s = if low_friction_until_s.is_nan() {
            f64::NEG_INFINITY
        } else {
            low_friction_until_s
        };
        next.stopped_since_s = stopped_since_s.is_finite().then_some(stopped_since_s);
        next.last_time_s = last_time_s;
        let finite = next.learned_s.is_finite()
            && next.axles.iter().all(|a| {
                a.intercept.is_finite() && a.weight.is_finite() && a.weighted_change.is_finite()
            });
        if !finite {
            return Err(Error::Snapshot {
                detector: "load-sensitivity".into(),
                reason: "state holds a non-finite value".into(),
            });
        }
        next.block.forget();
        next.clock.resume_at(clock_last_s);
        *self = next;
        Ok(())
    }
}
