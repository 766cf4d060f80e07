//! The [`BodyMode`] detector: per block of driving, each corner's body mode from an
//! autoregressive model of its body acceleration, its `omega^2` and `2 zeta omega` tested by
//! a [`SuspensionMonitor`].

use alloc::vec::Vec;

use itpms_core::decision::{MonitorSettings, SuspensionMonitor, SuspensionMonitors};
use itpms_core::estimation::{BlockFit, StateVariableFilter};
use itpms_core::frames::{after_block, between_blocks};
use itpms_core::inputs::{BlockTimer, TickClock};
use itpms_core::{
    Axle, BodyAccelerometers, ContextQuantity, Detector, Error, Evidence, OperatingZone, PerWheel,
    SignalId, SignalSet, StateReader, StateWriter, Trapezoid, Unavailable, VehicleContext,
    VehicleDescription, VehicleSample, Wheel,
};
use serde::{Deserialize, Serialize};

use crate::mode::{Mode, body_mode};

/// Order of the autoregressive model: the body mode, the wheel hop's remains, the
/// anti-alias filter and the road's colour.
pub const AR_ORDER: usize = 6;
/// Regressors of the model: the `AR_ORDER` previous samples and a constant.
const TERMS: usize = AR_ORDER + 1;
/// Time after a restart in which the filters settle and nothing is fitted, s.
const SETTLE_S: f64 = 1.0;

/// Parameters of [`BodyMode`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BodyModeParams {
    /// Below this speed the road excites the body too little, m/s.
    pub min_speed_mps: f64,
    /// Length of a block of valid driving (one mode per corner), s.
    pub block_s: f64,
    /// Corner frequency of the anti-alias filter (a second-order state-variable filter)
    /// before the decimation, Hz.
    pub anti_alias_hz: f64,
    /// Corner frequency of the leaky integrator that turns the body acceleration into its
    /// velocity before the model, Hz (the road's velocity is white on ISO 8608 roads, so the
    /// body velocity has no zero at 0 Hz an autoregressive model could not follow).
    pub integrator_hz: f64,
    /// Rate the body acceleration is decimated to for the model, Hz.
    pub model_rate_hz: f64,
    /// Lowest body-mode frequency searched, Hz.
    pub band_low_hz: f64,
    /// Highest body-mode frequency searched, Hz.
    pub band_high_hz: f64,
    /// A block whose mode is damped more than this is left out (no resonance found).
    pub max_damping: f64,
    /// Blocks ignored after a reset.
    pub settle_blocks: u32,
    /// Blocks learned after those before testing.
    pub learn_blocks: u32,
    /// Relative change still taken as nominal.
    pub tolerance: f64,
    /// Relative fall of `omega/(2 zeta)` (the spring proxy `ks/Bs`) the spring test is
    /// designed for.
    pub spring_shift: f64,
    /// Relative fall of `2 zeta omega / omega^2` the damper test is designed for.
    pub damper_shift: f64,
    /// Relative rise of the corner's sprung mass the load test is designed for.
    pub load_shift: f64,
    /// Least standard deviation of a block's indicator (log ratio).
    pub sd_floor: f64,
    /// A block indicator farther than this many design shifts from the learned mean counts
    /// at this distance.
    pub clip_shifts: f64,
    /// CUSUM threshold of the detector's own decisions.
    pub cusum_threshold: f64,
    /// The most one block adds to a test, as a share of `cusum_threshold`.
    pub max_block_share: f64,
    /// Give evidence of added load.
    pub load_evidence: bool,
}

impl Default for BodyModeParams {
    fn default() -> Self {
        BodyModeParams {
            min_speed_mps: 20.0 / 3.6,
            block_s: 40.0,
            anti_alias_hz: 4.0,
            integrator_hz: 0.1,
            model_rate_hz: 20.0,
            band_low_hz: 0.6,
            band_high_hz: 3.0,
            max_damping: 0.8,
            settle_blocks: 1,
            learn_blocks: 15,
            tolerance: 0.08,
            spring_shift: 0.25,
            damper_shift: 0.3,
            load_shift: 0.15,
            sd_floor: 0.02,
            clip_shifts: 3.0,
            cusum_threshold: 25.0,
            max_block_share: 0.34,
            load_evidence: false,
        }
    }
}

impl BodyModeParams {
    /// Checks the settings, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("min_speed_mps", self.min_speed_mps, 0.0, 100.0)?;
        Error::check_range("block_s", self.block_s, 2.0, 3600.0)?;
        Error::check_range("model_rate_hz", self.model_rate_hz, 4.0, 200.0)?;
        Error::check_range(
            "anti_alias_hz",
            self.anti_alias_hz,
            0.1,
            0.5 * self.model_rate_hz,
        )?;
        Error::check_range("integrator_hz", self.integrator_hz, 0.001, 0.5)?;
        Error::check_range("band_low_hz", self.band_low_hz, 0.1, 10.0)?;
        Error::check_range(
            "band_high_hz",
            self.band_high_hz,
            self.band_low_hz + 0.1,
            0.45 * self.model_rate_hz,
        )?;
        Error::check_range("max_damping", self.max_damping, 0.05, 1.0)?;
        Error::check_range("settle_blocks", f64::from(self.settle_blocks), 0.0, 1e6)?;
        Error::check_range("learn_blocks", f64::from(self.learn_blocks), 3.0, 1e6)?;
        Error::check_range("tolerance", self.tolerance, 0.0, 0.5)?;
        for (name, s) in [
            ("spring_shift", self.spring_shift),
            ("damper_shift", self.damper_shift),
            ("load_shift", self.load_shift),
        ] {
            Error::check_range(name, s, self.tolerance + 1e-6, 0.95)?;
        }
        Error::check_positive("sd_floor", self.sd_floor)?;
        Error::check_range("clip_shifts", self.clip_shifts, 1.0, 100.0)?;
        Error::check_positive("cusum_threshold", self.cusum_threshold)?;
        Error::check_range("max_block_share", self.max_block_share, 0.01, 10.0)?;
        Ok(())
    }

    /// The settings of the corners' [`SuspensionMonitor`]s.
    pub fn monitor(&self) -> MonitorSettings {
        MonitorSettings {
            settle_blocks: self.settle_blocks,
            learn_blocks: self.learn_blocks,
            tolerance: self.tolerance,
            spring_shift: self.spring_shift,
            damper_shift: self.damper_shift,
            load_shift: self.load_shift,
            sd_floor: self.sd_floor,
            clip_shifts: self.clip_shifts,
            cusum_threshold: self.cusum_threshold,
            max_block_share: self.max_block_share,
        }
    }

    /// The detector for `vehicle`: where its body accelerometers sit.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<BodyMode, Error> {
        vehicle.check()?;
        BodyMode::new(
            self,
            vehicle.sensors.body_accelerometers,
            vehicle.nominal_rolling_radius_m(),
        )
    }
}

/// One corner's decimated body acceleration and its block's model fit.
#[derive(Clone, Copy, Debug)]
struct CornerModel {
    /// The body's vertical velocity: the acceleration through a leaky integrator, m/s.
    velocity_mps: f64,
    anti_alias: StateVariableFilter<2>,
    /// The last `AR_ORDER` decimated samples, newest first.
    history: [f64; AR_ORDER],
    /// Decimated samples in `history` since the last restart (at most `AR_ORDER`).
    filled: usize,
    fit: BlockFit<TERMS>,
}

impl CornerModel {
    fn new(anti_alias_hz: f64) -> Result<Self, Error> {
        Ok(CornerModel {
            velocity_mps: 0.0,
            anti_alias: StateVariableFilter::new(2.0 * core::f64::consts::PI * anti_alias_hz)?,
            history: [0.0; AR_ORDER],
            filled: 0,
            fit: BlockFit::new(),
        })
    }

    fn restart(&mut self) {
        self.velocity_mps = 0.0;
        self.anti_alias.reset();
        self.filled = 0;
    }

    /// Takes one decimated sample: into the fit once the history is full.
    fn push(&mut self, y: f64, fit: bool) {
        if !y.is_finite() {
            self.filled = 0;
            return;
        }
        if fit && self.filled >= AR_ORDER {
            let mut phi = [1.0; TERMS];
            phi[..AR_ORDER].copy_from_slice(&self.history);
            self.fit.add(&phi, y);
        }
        self.history.copy_within(0..AR_ORDER - 1, 1);
        self.history[0] = y;
        self.filled = (self.filled + 1).min(AR_ORDER);
    }
}

/// Spring and damper faults from the body accelerometers alone; see the crate documentation.
#[derive(Clone, Debug)]
pub struct BodyMode {
    params: BodyModeParams,
    layout: BodyAccelerometers,
    zone: OperatingZone,
    clock: TickClock,
    block: BlockTimer,
    next_start_s: f64,
    /// Time left before the filters have settled, s.
    settling_s: f64,
    /// High-rate samples since the last decimated one.
    phase: usize,
    corners: PerWheel<CornerModel>,
    monitors: SuspensionMonitors,
    last: PerWheel<Option<Mode>>,
    /// The high-rate signals' sample period, s.
    period_s: f64,
    /// The ECU's rolling radius, m.
    rolling_radius_m: f64,
}

impl BodyMode {
    /// A detector with these settings on a car whose body accelerometers sit as `layout`
    /// says (with three, the rear corners are not tested: the rear centre one feels both)
    /// and whose ABS ECU's rolling radius is `rolling_radius_m`.
    pub fn new(
        params: BodyModeParams,
        layout: BodyAccelerometers,
        rolling_radius_m: f64,
    ) -> Result<Self, Error> {
        params.check()?;
        Error::check_range("rolling_radius_m", rolling_radius_m, 0.1, 1.0)?;
        let zone = OperatingZone::new()
            .with_range(
                ContextQuantity::SpeedMps,
                Trapezoid::at_least(params.min_speed_mps * 0.8, params.min_speed_mps)?,
            )
            .requiring(SignalSet::of(&[SignalId::HighRateChassisAccel]));
        Ok(BodyMode {
            params,
            layout,
            zone,
            clock: TickClock::new(0.5),
            block: BlockTimer::default(),
            next_start_s: f64::NAN,
            settling_s: SETTLE_S,
            phase: 0,
            corners: PerWheel::splat(CornerModel::new(params.anti_alias_hz)?),
            monitors: SuspensionMonitors::new(&params.monitor())?,
            last: PerWheel::splat(None),
            period_s: f64::NAN,
            rolling_radius_m,
        })
    }

    /// The settings.
    pub fn params(&self) -> &BodyModeParams {
        &self.params
    }

    /// The corner monitors (a corner without its own accelerometer never learns).
    pub fn monitors(&self) -> &PerWheel<SuspensionMonitor> {
        &self.monitors.corners
    }

    /// Whether every tested corner has learned its reference.
    pub fn learned(&self) -> bool {
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.tests(w))
            .all(|w| self.monitors.corners[w].learned())
    }

    /// Each corner's last block's body mode, if it had one.
    pub fn last_modes(&self) -> PerWheel<Option<Mode>> {
        self.last
    }

    /// Whether corner `w` has its own accelerometer and is tested.
    fn tests(&self, w: Wheel) -> bool {
        self.layout == BodyAccelerometers::Corners || w.axle() == Axle::Front
    }

    fn restart(&mut self) {
        for (_, c) in self.corners.iter_mut() {
            c.restart();
        }
        self.settling_s = SETTLE_S;
        self.phase = 0;
    }

    fn forget_blocks(&mut self) {
        self.block.forget();
        self.next_start_s = f64::NAN;
        self.restart();
        for (_, c) in self.corners.iter_mut() {
            c.fit.clear();
        }
    }

    /// The tick's accelerometer blocks of the tested corners, checked against each other:
    /// their values, sample period and start time.
    fn read<'a>(
        &self,
        sample: &VehicleSample<'a>,
    ) -> Result<(PerWheel<&'a [f64]>, f64, f64), Unavailable> {
        let missing = Err(Unavailable::MissingSignal(SignalId::HighRateChassisAccel));
        let Some(first) = sample.chassis_accel_high_rate.fl else {
            return missing;
        };
        let mut values = PerWheel::splat(&[][..]);
        for w in Wheel::ALL.into_iter().filter(|&w| self.tests(w)) {
            match sample.chassis_accel_high_rate[w] {
                None => return missing,
                Some(b) if !(b.is_well_formed() && first.aligned_with(&b)) => {
                    return Err(Unavailable::InvalidSignal(SignalId::HighRateChassisAccel));
                }
                Some(b) => values[w] = b.values,
            }
        }
        Ok((values, first.sample_period_s, first.start_time_s))
    }

    /// Filters the tick's samples, decimates them and, if `fit`, adds them to the block's
    /// models.
    fn feed(&mut self, values: &PerWheel<&[f64]>, fit: bool) {
        let dt = self.period_s;
        let step = libm::round(1.0 / (dt * self.params.model_rate_hz)).max(1.0) as usize;
        let tested = Wheel::ALL.map(|w| self.tests(w));
        let leak = 2.0 * core::f64::consts::PI * self.params.integrator_hz;
        for k in 0..values.fl.len() {
            for (w, &t) in Wheel::ALL.into_iter().zip(&tested) {
                if t {
                    let a = values[w].get(k).copied().unwrap_or(f64::NAN);
                    let c = &mut self.corners[w];
                    c.velocity_mps += dt * (a - leak * c.velocity_mps);
                    c.anti_alias.step_linear(c.velocity_mps, dt);
                }
            }
            if self.settling_s > 0.0 {
                self.settling_s -= dt;
                continue;
            }
            self.phase += 1;
            if self.phase < step {
                continue;
            }
            self.phase = 0;
            for (w, &t) in Wheel::ALL.into_iter().zip(&tested) {
                if t {
                    let c = &mut self.corners[w];
                    let y = c.anti_alias.derivative(0);
                    c.push(y, fit);
                }
            }
        }
    }

    /// Closes a block: each tested corner's body mode, if its model has one in the band.
    fn close(&mut self) -> PerWheel<Option<Mode>> {
        let p = self.params;
        let step = libm::round(1.0 / (self.period_s * p.model_rate_hz)).max(1.0);
        let rate_hz = 1.0 / (step * self.period_s);
        let mut out = PerWheel::splat(None);
        for w in Wheel::ALL {
            let c = &mut self.corners[w];
            if let Some(e) = c.fit.solve(1.0) {
                let mut a = [0.0; AR_ORDER];
                a.copy_from_slice(&e.theta[..AR_ORDER]);
                out[w] = body_mode(&a, rate_hz, (p.band_low_hz, p.band_high_hz))
                    .filter(|m| m.damping > 0.0 && m.damping <= p.max_damping);
            }
            c.fit.clear();
        }
        out
    }
}

impl Detector for BodyMode {
    fn name(&self) -> &str {
        "body-mode"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, context: &VehicleContext) -> Evidence {
        let _ = context;
        if let Err(reason) = self.clock.advance(sample.time_s) {
            if reason == Unavailable::TimeGap {
                self.forget_blocks();
            }
            return Evidence::unavailable(reason);
        }
        let (values, period_s, start_s) = match self.read(sample) {
            Ok(d) => d,
            Err(reason) => {
                self.forget_blocks();
                return Evidence::unavailable(reason);
            }
        };
        // NaN (no previous tick) restarts too.
        if libm::fabs(start_s - self.next_start_s) > 1.5 * period_s
            || libm::fabs(period_s / self.period_s - 1.0) > 1e-9
        {
            self.restart();
        }
        self.period_s = period_s;
        self.next_start_s = start_s + values.fl.len() as f64 * period_s;
        let valid = sample.speed_mps(self.rolling_radius_m) >= self.params.min_speed_mps;
        if !valid {
            // The decimated history spans the gap otherwise.
            self.restart();
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        self.feed(&values, true);
        let learning = !self.learned();
        self.block.tick(sample.time_s);
        if !self.block.full(self.params.block_s) {
            return between_blocks(learning);
        }
        self.block.restart();
        let modes = self.close();
        self.last = modes;
        let p = self.params;
        let estimates = modes.map(|m| m.map(|m| [m.stiffness_per_mass(), m.damping_per_mass()]));
        let (e, tested) =
            self.monitors
                .test_block(&p.monitor(), &estimates, sample.time_s, p.load_evidence);
        after_block(e, !self.learned() && learning, tested)
    }

    fn reset(&mut self) {
        if let Ok(m) = SuspensionMonitors::new(&self.params.monitor()) {
            self.monitors = m;
        }
        self.clock.reset();
        self.last = PerWheel::splat(None);
        self.forget_blocks();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        self.monitors.write(&mut w);
        w.f64(self.clock.last_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("body-mode", state);
        let mut next = self.clone();
        next.monitors.read(&mut r)?;
        let last = r.f64()?;
        r.finish()?;
        next.clock.resume_at(last);
        next.last = PerWheel::splat(None);
        next.forget_blocks();
        *self = next;
        Ok(())
    }
}
