//! The beta comparator (thesis 5.7, eq 5.102): the diagonal sums of the wheel speeds.
//!
//! `beta = |(w_FL + w_RR) - (w_FR + w_RL)| / w_mean`. A smaller (deflated) tyre turns faster,
//! so one deflated tyre or a deflated diagonal pair moves beta, while two tyres on one axle,
//! two on one side, or all four cancel (thesis Table 5.11). The detector learns the signed
//! beta of the fitted tyres after a reset (their manufacturing spread), divides out the
//! cornering geometry (the thesis's proposed improvement, 5.7.2), and gives evidence for the
//! diagonal pair the shift points at: it cannot tell the two tyres of a pair apart.

use alloc::vec::Vec;

use itpms_core::decision::{Cusum, gaussian_shift_llr};
use itpms_core::inputs::TickClock;
use itpms_core::{
    DECISION_LEVEL, Detector, Error, Evidence, Hypothesis, Magnitude, OperatingZone, PerWheel,
    SignalId, SignalSet, StateReader, StateWriter, Unavailable, VehicleContext, VehicleSample,
    Wheel, WheelSet,
};
use serde::{Deserialize, Serialize};

use itpms_core::inputs::{BlockTimer, Welford, WheelInputs, steady_driving_zone};
use itpms_core::{Axle, VehicleDescription, VehicleGeometry};

/// The inflation measure of eq 5.102: `|(w_FL + w_RR) - (w_FR + w_RL)| / mean(w)`.
///
/// ```
/// use itpms_core::PerWheel;
/// use itpms_wheel_speed::beta;
/// // Thesis Table 5.11, taking -20 % pressure as +20 % angular speed.
/// assert_eq!(beta(&PerWheel::new(1.0, 1.0, 1.0, 1.0)), 0.0);
/// assert!((beta(&PerWheel::new(1.2, 1.0, 1.0, 1.0)) - 0.19).abs() < 0.005);
/// ```
pub fn beta(omega: &PerWheel<f64>) -> f64 {
    libm::fabs(signed_beta(omega))
}

/// Eq 5.102 without the absolute value: positive when FL or RR turns faster.
pub fn signed_beta(omega: &PerWheel<f64>) -> f64 {
    ((omega.fl + omega.rr) - (omega.fr + omega.rl)) / omega.mean()
}

/// Parameters of [`BetaComparator`]: its own tuning. The geometry and the beta shift a
/// deflated tyre gives on this car are derived from the [`VehicleDescription`] by
/// [`build_for`](Self::build_for).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BetaParams {
    /// Divide out the cornering geometry (yaw rate or steering angle).
    pub compensate_cornering: bool,
    /// Lowest speed used, m/s.
    pub min_speed_mps: f64,
    /// Largest |longitudinal acceleration| used, m/s^2.
    pub max_accel_long_mps2: f64,
    /// Largest |lateral acceleration| used, m/s^2.
    pub max_accel_lat_mps2: f64,
    /// Valid driving time to learn the tyres after a reset, s.
    pub learn_s: f64,
    /// Length of the blocks evidence is computed on, s of valid driving.
    pub block_s: f64,
    /// The share of its air a tyre has lost that the test is designed for (0.2: -20 %).
    pub design_loss: f64,
    /// The shift of signed beta the test is designed for, as a share of the smaller of the
    /// two axles' radius decreases at that loss (a tyre's radius decrease is its wheel's
    /// beta: 0.49 % for a -20 % tyre on the default car, so 0.7 gives 0.0034).
    pub shift_share: f64,
    /// Least block standard deviation assumed (slow biases the blocks do not show).
    pub sigma_floor: f64,
    /// CUSUM threshold of the detector's own decision.
    pub cusum_threshold: f64,
}

impl Default for BetaParams {
    fn default() -> Self {
        BetaParams {
            compensate_cornering: true,
            min_speed_mps: 30.0 / 3.6,
            max_accel_long_mps2: 1.5,
            max_accel_lat_mps2: 3.0,
            learn_s: 180.0,
            block_s: 1.0,
            design_loss: 0.2,
            shift_share: 0.7,
            sigma_floor: 0.0008,
            cusum_threshold: 60.0,
        }
    }
}

impl BetaParams {
    /// Checks the parameters and builds the detector for the default vehicle.
    pub fn build(self) -> Result<BetaComparator, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<BetaComparator, Error> {
        vehicle.check()?;
        let geometry = vehicle.geometry().check()?;
        Error::check_range("design_loss", self.design_loss, 0.05, 0.5)?;
        Error::check_range("shift_share", self.shift_share, 0.05, 2.0)?;
        let decrease = [Axle::Front, Axle::Rear]
            .map(|a| -vehicle.radius_change(a, 1.0 - self.design_loss))
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        Error::check_positive("min_speed_mps", self.min_speed_mps)?;
        Error::check_positive("max_accel_long_mps2", self.max_accel_long_mps2)?;
        Error::check_positive("max_accel_lat_mps2", self.max_accel_lat_mps2)?;
        Error::check_positive("learn_s", self.learn_s)?;
        Error::check_range("block_s", self.block_s, 0.05, 60.0)?;
        let shift = Error::check_positive("shift", self.shift_share * decrease)?;
        Error::check_positive("sigma_floor", self.sigma_floor)?;
        let cusum = Cusum::new(self.cusum_threshold)?;
        let zone = steady_driving_zone(
            self.min_speed_mps,
            self.max_accel_long_mps2,
            self.max_accel_lat_mps2,
            SignalSet::of(&[SignalId::WheelSpeed]),
        )?;
        Ok(BetaComparator {
            params: self,
            geometry,
            shift,
            zone,
            clock: TickClock::new(0.5),
            learned_s: 0.0,
            baseline: Welford::default(),
            block_means: Welford::default(),
            block: BlockTimer::default(),
            block_sum: 0.0,
            cusum: [cusum; 2],
            last_shift: f64::NAN,
        })
    }
}

/// The beta comparator detector; see the module documentation.
#[derive(Clone, Debug)]
pub struct BetaComparator {
    params: BetaParams,
    geometry: VehicleGeometry,
    /// The shift of signed beta the test is designed for on this car.
    shift: f64,
    zone: OperatingZone,
    clock: TickClock,
    learned_s: f64,
    baseline: Welford,
    block_means: Welford,
    block: BlockTimer,
    block_sum: f64,
    /// Diagonal {FL, RR} and diagonal {FR, RL}.
    cusum: [Cusum; 2],
    last_shift: f64,
}

/// The diagonal pairs beta can see.
pub const DIAGONALS: [[Wheel; 2]; 2] = [[Wheel::FL, Wheel::RR], [Wheel::FR, Wheel::RL]];

impl BetaComparator {
    /// The detector with default parameters.
    pub fn new() -> Result<Self, Error> {
        BetaParams::default().build()
    }

    /// Whether the tyres have been learned since the last reset.
    pub fn learned(&self) -> bool {
        self.learned_s >= self.params.learn_s
    }

    /// The diagonal pairs whose CUSUM is in alarm (the deflated tyre is one of them).
    pub fn alarm(&self) -> WheelSet {
        self.cusum
            .iter()
            .zip(DIAGONALS)
            .filter(|(c, _)| c.alarm())
            .fold(WheelSet::EMPTY, |s, (_, d)| s.with(d[0]).with(d[1]))
    }

    /// The latest block's shift of signed beta from the learned baseline.
    pub fn last_shift(&self) -> f64 {
        self.last_shift
    }

    fn sigma(&self) -> f64 {
        libm::sqrt(self.block_means.variance()).max(self.params.sigma_floor)
    }
}

impl Detector for BetaComparator {
    fn name(&self) -> &str {
        "beta-comparator"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let p = self.params;
        match self.clock.advance(sample.time_s) {
            Ok(_) => {}
            Err(reason) => {
                if reason == Unavailable::TimeGap {
                    self.block.forget();
                    self.block_sum = 0.0;
                }
                return Evidence::unavailable(reason);
            }
        }
        let inputs = match WheelInputs::read(sample, &self.geometry, p.min_speed_mps) {
            Ok(i) => i,
            Err(reason) => return Evidence::unavailable(reason),
        };
        let too_hard =
            |s: itpms_core::Signal<f64>, max: f64| s.finite().is_some_and(|a| libm::fabs(a) > max);
        if sample.braking_or_slip_control()
            || too_hard(sample.accel_long_mps2, p.max_accel_long_mps2)
            || too_hard(sample.accel_lat_mps2, p.max_accel_lat_mps2)
        {
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        let omega = if p.compensate_cornering {
            inputs.compensated()
        } else {
            inputs.omega_radps
        };
        let b = signed_beta(&omega);
        let dt = self.block.tick(sample.time_s);
        self.block_sum += b;
        if !self.learned() {
            self.learned_s += dt;
            self.baseline.add(b);
        }
        if !self.block.full(p.block_s) {
            return if self.learned() {
                Evidence::available(1.0)
            } else {
                Evidence::unavailable(Unavailable::Learning)
            };
        }
        let mean = self.block_sum / self.block.n as f64;
        self.block.restart();
        self.block_sum = 0.0;
        if !self.learned() {
            self.block_means.add(mean - self.baseline.mean);
            return Evidence::unavailable(Unavailable::Learning);
        }
        let x = mean - self.baseline.mean;
        self.last_shift = x;
        let sigma = self.sigma();
        let mut e = Evidence::available(1.0);
        for (k, (diagonal, sign)) in DIAGONALS.into_iter().zip([1.0, -1.0]).enumerate() {
            let llr = gaussian_shift_llr(sign * x, self.shift, sigma);
            if let Some(c) = self.cusum.get_mut(k) {
                c.update(llr, sample.time_s);
            }
            for w in diagonal {
                e.add(
                    w,
                    Hypothesis::Deflation,
                    llr * DECISION_LEVEL / p.cusum_threshold,
                );
                // One tyre of the pair: a -20 % tyre moves signed beta by about 0.005.
                e.set_magnitude(
                    w,
                    Hypothesis::Deflation,
                    Magnitude {
                        relative_change: -0.2 * (sign * x).max(0.0) / 0.005,
                        sd: 0.2 * sigma / 0.005,
                    },
                );
            }
        }
        e
    }

    fn reset(&mut self) {
        self.learned_s = 0.0;
        self.baseline = Welford::default();
        self.block_means = Welford::default();
        self.block.forget();
        self.block_sum = 0.0;
        for c in &mut self.cusum {
            c.reset();
        }
        self.last_shift = f64::NAN;
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        w.f64(self.learned_s)
            .f64s(&self.baseline.to_parts())
            .f64s(&self.block_means.to_parts());
        for c in &self.cusum {
            w.f64(c.statistic()).f64(c.change_time_s());
        }
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("beta-comparator", state);
        let learned_s = r.f64()?;
        let mut parts = [0.0; 3];
        r.f64s(&mut parts)?;
        let baseline = Welford::from_parts(parts);
        r.f64s(&mut parts)?;
        let block_means = Welford::from_parts(parts);
        let mut cusum = self.cusum;
        for c in &mut cusum {
            let (s, t) = (r.f64()?, r.f64()?);
            c.restore(s, t)?;
        }
        r.finish()?;
        if !learned_s.is_finite() {
            return Err(Error::Snapshot {
                detector: "beta-comparator".into(),
                reason: "learned time is not finite".into(),
            });
        }
        self.learned_s = learned_s;
        self.baseline = baseline;
        self.block_means = block_means;
        self.cusum = cusum;
        self.block.forget();
        self.block_sum = 0.0;
        self.clock.reset();
        Ok(())
    }
}
