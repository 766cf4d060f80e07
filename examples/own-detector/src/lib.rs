//! A detector from outside itpms: the speed ratio of the two wheels of each axle on straight
//! roads, learned after a reset. A tyre that lost air rolls on a smaller radius and turns
//! faster than the other wheel of its axle; the detector gives deflation evidence for it.
//!
//! Everything a detector crate needs: parameters with serde defaults and a `check`, the
//! [`Detector`] implementation (name, version, zone, update, reset, snapshot, restore), and a
//! [`DetectorParams`] implementation so that the registry can build it from a configuration
//! file by its tag.
//!
//! ```
//! use itpms_detectors::{Config, Registry};
//! use itpms_example_own_detector::SideRatioParams;
//!
//! let mut registry = Registry::builtin();
//! registry.register::<SideRatioParams>()?;
//! let config = Config::from_toml("[[detector]]\ntype = \"side-ratio\"\nlearn_s = 100.0")?;
//! let supervisor = config.build(&registry)?;
//! assert_eq!(supervisor.detector_names(), ["side-ratio"]);
//! # Ok::<(), itpms_detectors::ConfigError>(())
//! ```

use itpms_core::decision::gaussian_shift_llr;
use itpms_core::inputs::TickClock;
use itpms_core::{
    Axle, ContextQuantity, DECISION_LEVEL, Detector, Error, Evidence, Hypothesis, OperatingZone,
    PerWheel, SignalId, SignalSet, StateReader, StateWriter, Trapezoid, Unavailable,
    VehicleContext, VehicleDescription, VehicleSample, Wheel,
};
use itpms_detectors::DetectorParams;
use serde::{Deserialize, Serialize};

/// Parameters of [`SideRatio`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SideRatioParams {
    /// Valid straight driving to learn the ratios after a reset, s.
    pub learn_s: f64,
    /// Largest |yaw rate| that counts as straight, rad/s.
    pub max_yaw_radps: f64,
    /// Relative speed difference still taken as nominal.
    pub tolerance: f64,
    /// Relative speed difference the test is designed for (0.005: about -20 % pressure).
    pub shift: f64,
    /// Standard deviation of one tick's ratio.
    pub sigma: f64,
    /// Time constant of the smoothed ratio, s.
    pub smoothing_s: f64,
}

impl Default for SideRatioParams {
    fn default() -> Self {
        SideRatioParams {
            learn_s: 600.0,
            max_yaw_radps: 0.01,
            tolerance: 0.002,
            shift: 0.005,
            sigma: 0.004,
            smoothing_s: 60.0,
        }
    }
}

impl SideRatioParams {
    /// Checks the parameters, naming the field, and builds the detector.
    pub fn build(self) -> Result<SideRatio, Error> {
        Error::check_positive("learn_s", self.learn_s)?;
        Error::check_positive("max_yaw_radps", self.max_yaw_radps)?;
        Error::check_range("tolerance", self.tolerance, 0.0, 0.05)?;
        Error::check_range("shift", self.shift, self.tolerance + 1e-6, 0.1)?;
        Error::check_positive("sigma", self.sigma)?;
        Error::check_positive("smoothing_s", self.smoothing_s)?;
        let zone = OperatingZone::new()
            .with_range(ContextQuantity::SpeedMps, Trapezoid::at_least(8.0, 11.0)?)
            .requiring(SignalSet::of(&[SignalId::WheelSpeed, SignalId::YawRate]))
            .with_braking_factor(0.0)
            .with_slipping_factor(0.0);
        Ok(SideRatio {
            params: self,
            zone,
            clock: TickClock::new(0.5),
            learned_s: 0.0,
            baseline: [0.0; 2],
            smoothed: [0.0; 2],
        })
    }
}

impl DetectorParams for SideRatioParams {
    const TAG: &'static str = "side-ratio";
    /// This detector's thresholds are its own tuning; one whose expectations depend on the
    /// car derives them from `vehicle` here (the built-in radius deviation takes each axle's
    /// radius change of a deflated tyre from `VehicleDescription::radius_change`).
    fn build_detector(self, _vehicle: &VehicleDescription) -> Result<Box<dyn Detector>, Error> {
        Ok(Box::new(self.build()?))
    }
}

/// The side-ratio detector; see the crate documentation.
#[derive(Clone, Debug)]
pub struct SideRatio {
    params: SideRatioParams,
    zone: OperatingZone,
    clock: TickClock,
    learned_s: f64,
    /// Learned `ln(w_L / w_R)` per axle (front, rear).
    baseline: [f64; 2],
    /// Smoothed change of it since learning.
    smoothed: [f64; 2],
}

impl Detector for SideRatio {
    fn name(&self) -> &str {
        "side-ratio"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let p = self.params;
        let dt = match self.clock.advance(sample.time_s) {
            Ok(dt) => dt.unwrap_or(0.0),
            Err(reason) => return Evidence::unavailable(reason),
        };
        let mut w = PerWheel::splat(0.0);
        for wheel in Wheel::ALL {
            match sample.wheel_speed_radps[wheel].finite() {
                Some(v) if v > 1.0 => w[wheel] = v,
                Some(_) => return Evidence::unavailable(Unavailable::OutsideConditions),
                None => {
                    return Evidence::unavailable(Unavailable::InvalidSignal(SignalId::WheelSpeed));
                }
            }
        }
        let Some(yaw) = sample.yaw_rate_radps.finite() else {
            return Evidence::unavailable(Unavailable::MissingSignal(SignalId::YawRate));
        };
        if yaw.abs() > p.max_yaw_radps || sample.braking_or_slip_control() {
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        let ratio = [(w.fl / w.fr).ln(), (w.rl / w.rr).ln()];
        if self.learned_s < p.learn_s {
            self.learned_s += dt;
            let k = (dt / self.learned_s.max(dt)).min(1.0);
            for (b, r) in self.baseline.iter_mut().zip(ratio) {
                *b += k * (r - *b);
            }
            return Evidence::unavailable(Unavailable::Learning);
        }
        let k = (dt / p.smoothing_s).min(1.0);
        let mut e = Evidence::available(1.0);
        for (i, axle) in [Axle::Front, Axle::Rear].into_iter().enumerate() {
            let (Some(b), Some(s), Some(r)) =
                (self.baseline.get(i), self.smoothed.get_mut(i), ratio.get(i))
            else {
                continue;
            };
            let change = r - b;
            *s += k * (change - *s);
            // A positive change: the left wheel turns faster, its tyre is smaller.
            let (left, right) = match axle {
                Axle::Front => (Wheel::FL, Wheel::FR),
                Axle::Rear => (Wheel::RL, Wheel::RR),
            };
            let scale = DECISION_LEVEL / 60.0;
            for (wheel, x) in [(left, change), (right, -change)] {
                let llr = gaussian_shift_llr(x - p.tolerance, p.shift - p.tolerance, p.sigma);
                e.add(wheel, Hypothesis::Deflation, llr * scale);
            }
        }
        e
    }

    fn reset(&mut self) {
        self.learned_s = 0.0;
        self.baseline = [0.0; 2];
        self.smoothed = [0.0; 2];
        self.clock.reset();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        StateWriter::new(out)
            .f64(self.learned_s)
            .f64s(&self.baseline)
            .f64s(&self.smoothed)
            .f64(self.clock.last_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("side-ratio", state);
        let learned_s = r.f64()?;
        let mut baseline = [0.0; 2];
        let mut smoothed = [0.0; 2];
        r.f64s(&mut baseline)?;
        r.f64s(&mut smoothed)?;
        let _last = r.f64()?;
        r.finish()?;
        self.learned_s = learned_s;
        self.baseline = baseline;
        self.smoothed = smoothed;
        self.clock.reset();
        Ok(())
    }
}
