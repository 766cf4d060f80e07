//! [`CornerFeed`]: feeding each corner's road input and chassis acceleration to an
//! estimator in blocks of valid driving, the input stage the model-based and
//! chassis-acceleration detectors share.

use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::evidence::{Evidence, Unavailable};
use crate::inputs::{BlockTimer, TickClock};
use crate::sample::VehicleSample;
use crate::signal::{SignalId, SignalSet};
use crate::wheel::{PerWheel, Wheel};

/// Settings of [`CornerFeed`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct FeedParams {
    /// Below this speed the road excites the corners too little to estimate from, m/s.
    pub min_speed_mps: f64,
    /// Length of a block of valid driving, s.
    pub block_s: f64,
}

impl Default for FeedParams {
    fn default() -> Self {
        FeedParams {
            min_speed_mps: 20.0 / 3.6,
            block_s: 10.0,
        }
    }
}

impl FeedParams {
    /// Checks the settings, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("min_speed_mps", self.min_speed_mps, 0.0, 100.0)?;
        Error::check_range("block_s", self.block_s, 0.1, 3600.0)?;
        Ok(())
    }
}

/// One corner's share of a tick: aligned samples of road input `u` (m) and chassis
/// acceleration `y` (m/s^2), `period_s` apart (`u` is empty from a
/// [`CornerFeed::chassis_only`] feed).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerData<'a> {
    /// The corner.
    pub wheel: Wheel,
    /// Road input samples, m.
    pub u: &'a [f64],
    /// Chassis acceleration samples, m/s^2.
    pub y: &'a [f64],
    /// Sample spacing, s.
    pub period_s: f64,
    /// The data do not continue the previous tick's (a gap): restart the filters.
    pub restart: bool,
    /// The vehicle is inside the estimation conditions (speed): update the estimates.
    pub valid: bool,
}

/// Reads each corner's high-rate road input and chassis acceleration from the ticks, checks
/// that they line up and continue each other, and keeps time of valid driving in blocks.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CornerFeed {
    params: FeedParams,
    /// Rolling radius that turns wheel speed into vehicle speed when the bus has no
    /// reference speed, m (the car's).
    rolling_radius_m: f64,
    /// Whether the road input is read too (else only the chassis acceleration).
    road_input: bool,
    clock: TickClock,
    /// End time of the previous block of each corner (start of the next sample expected).
    next_start_s: PerWheel<f64>,
    block: BlockTimer,
}

impl CornerFeed {
    /// A feed with these settings on a car whose ABS ECU's rolling radius is
    /// `rolling_radius_m` (the vehicle description's).
    pub fn new(params: FeedParams, rolling_radius_m: f64) -> Result<Self, Error> {
        params.check()?;
        Error::check_range("rolling_radius_m", rolling_radius_m, 0.1, 1.0)?;
        Ok(CornerFeed {
            params,
            rolling_radius_m,
            road_input: true,
            clock: TickClock::new(0.5),
            next_start_s: PerWheel::splat(f64::NAN),
            block: BlockTimer::default(),
        })
    }

    /// A feed of the chassis acceleration alone (for detectors that estimate the road):
    /// [`CornerData::u`] is empty.
    pub fn chassis_only(params: FeedParams, rolling_radius_m: f64) -> Result<Self, Error> {
        Ok(CornerFeed {
            road_input: false,
            ..Self::new(params, rolling_radius_m)?
        })
    }

    /// The settings.
    pub fn params(&self) -> &FeedParams {
        &self.params
    }

    /// The signals the feed needs.
    pub fn required(&self) -> SignalSet {
        if self.road_input {
            SignalSet::of(&[SignalId::HighRateChassisAccel, SignalId::HighRateRoadInput])
        } else {
            SignalSet::of(&[SignalId::HighRateChassisAccel])
        }
    }

    /// The clock's last accepted time (for snapshots).
    pub fn last_time_s(&self) -> f64 {
        self.clock.last_s()
    }

    /// Resumes after a restore: the next tick is judged against `last_s`, and the filters
    /// restart.
    pub fn resume_at(&mut self, last_s: f64) {
        self.clock.resume_at(last_s);
        self.next_start_s = PerWheel::splat(f64::NAN);
        self.block.forget();
    }

    /// Starts afresh (after a reset).
    pub fn reset(&mut self) {
        self.clock.reset();
        self.next_start_s = PerWheel::splat(f64::NAN);
        self.block.forget();
    }

    /// Feeds one tick: calls `each` with every corner's data, and returns whether a block
    /// of valid driving closed with this tick; an error names why the tick was unusable.
    pub fn feed<F: FnMut(CornerData<'_>)>(
        &mut self,
        sample: &VehicleSample<'_>,
        mut each: F,
    ) -> Result<bool, Unavailable> {
        if let Err(reason) = self.clock.advance(sample.time_s) {
            if reason == Unavailable::TimeGap {
                self.block.forget();
                self.next_start_s = PerWheel::splat(f64::NAN);
            }
            return Err(reason);
        }
        let mut blocks = [None; 4];
        for (slot, w) in blocks.iter_mut().zip(Wheel::ALL) {
            let Some(y) = sample.chassis_accel_high_rate[w] else {
                return Err(Unavailable::MissingSignal(SignalId::HighRateChassisAccel));
            };
            if !y.is_well_formed() {
                return Err(Unavailable::InvalidSignal(SignalId::HighRateChassisAccel));
            }
            let u = if self.road_input {
                let Some(u) = sample.road_input_high_rate[w] else {
                    return Err(Unavailable::MissingSignal(SignalId::HighRateRoadInput));
                };
                if !(u.is_well_formed() && u.aligned_with(&y)) {
                    return Err(Unavailable::InvalidSignal(SignalId::HighRateRoadInput));
                }
                u.values
            } else {
                &[]
            };
            *slot = Some((u, y));
        }
        let speed = sample.speed_mps(self.rolling_radius_m);
        let valid = speed >= self.params.min_speed_mps;
        for (slot, w) in blocks.into_iter().zip(Wheel::ALL) {
            let Some((u, y)) = slot else { continue };
            let expected = self.next_start_s[w];
            // NaN (no previous block) restarts too.
            let continues = libm::fabs(y.start_time_s - expected) <= 1.5 * y.sample_period_s;
            let restart = !continues;
            self.next_start_s[w] = y.start_time_s + y.values.len() as f64 * y.sample_period_s;
            each(CornerData {
                wheel: w,
                u,
                y: y.values,
                period_s: y.sample_period_s,
                restart,
                valid,
            });
        }
        if !valid {
            return Err(Unavailable::OutsideConditions);
        }
        self.block.tick(sample.time_s);
        if self.block.full(self.params.block_s) {
            self.block.restart();
            return Ok(true);
        }
        Ok(false)
    }
}

/// The evidence of a block-wise detector on a tick that closed no block: unavailable
/// while `learning`, else available and neutral.
pub fn between_blocks(learning: bool) -> Evidence {
    if learning {
        Evidence::unavailable(Unavailable::Learning)
    } else {
        Evidence::available(1.0)
    }
}

/// The evidence of a block-wise detector on a tick that closed a block: `evidence` (the
/// block's increments) once learned and if some corner was `tested`, else unavailable with
/// the reason.
pub fn after_block(evidence: Evidence, learning: bool, tested: bool) -> Evidence {
    if learning {
        Evidence::unavailable(Unavailable::Learning)
    } else if !tested {
        Evidence::unavailable(Unavailable::InsufficientExcitation)
    } else {
        evidence
    }
}
