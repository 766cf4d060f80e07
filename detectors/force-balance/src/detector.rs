//! The [`ForceBalance`] detector: per block of driving, each corner's `ks/ms` and `Bs/ms`
//! by least squares on its sprung mass's force balance, tested by a [`SuspensionMonitor`].

use alloc::vec::Vec;

use itpms_core::decision::{MonitorSettings, SuspensionMonitor, SuspensionMonitors};
use itpms_core::estimation::{BlockFit, StateVariableFilter};
use itpms_core::frames::{after_block, between_blocks};
use itpms_core::inputs::{BlockTimer, TickClock};
use itpms_core::{
    BodyAccelerometers, ContextQuantity, Detector, Error, Evidence, OperatingZone, PerWheel,
    SignalId, SignalSet, StateReader, StateWriter, Trapezoid, Unavailable, VehicleContext,
    VehicleDescription, VehicleSample, Wheel,
};
use serde::{Deserialize, Serialize};

/// Regressors of one corner: its deflection and deflection rate; the lateral and
/// longitudinal accelerations and their rates (the load transfer that rolls and pitches the
/// body through the springs and the dampers without accelerating it vertically); a constant
/// (the ride-height sensor's offset).
const CORNER_TERMS: usize = 7;
/// Regressors of the rear pair under one rear-centre accelerometer: each rear corner's
/// deflection and rate, the two accelerations and their rates, a constant.
const PAIR_TERMS: usize = 9;
/// Deflections enter the fits in millimetres (the normal equations stay well scaled).
const MM: f64 = 1e3;
/// Time after a restart in which the filters settle and nothing is fitted, s.
const SETTLE_S: f64 = 1.0;

/// Parameters of [`ForceBalance`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ForceBalanceParams {
    /// Below this speed the road excites the body too little, m/s.
    pub min_speed_mps: f64,
    /// Length of a block of valid driving (one estimate per corner), s.
    pub block_s: f64,
    /// Corner frequency of the state-variable filter that gives the deflection rate (and
    /// filters every signal alike), Hz: above the body mode, below where the ride-height
    /// sensor's noise takes over.
    pub filter_hz: f64,
    /// Rate the fits run at, Hz: the high-rate signals are averaged over groups of samples
    /// (every signal alike, so the force balance holds between the means) before the
    /// filters; well above `filter_hz`.
    pub fit_rate_hz: f64,
    /// A block whose `ks/ms` or `Bs/ms` has a larger relative standard error is left out
    /// (too little excitation: a smooth road, a short stretch above the speed).
    pub max_relative_sd: f64,
    /// Blocks ignored after a reset.
    pub settle_blocks: u32,
    /// Blocks learned after those before testing.
    pub learn_blocks: u32,
    /// Relative change still taken as nominal (the springs' and dampers' spread with
    /// temperature and amplitude).
    pub tolerance: f64,
    /// Relative fall of `ks` the spring test is designed for.
    pub spring_shift: f64,
    /// Relative fall of `Bs` the damper test is designed for.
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
    /// The most one block adds to a test, as a share of `cusum_threshold`: a block the fit
    /// got wrong (a bump, a load moved mid-block) cannot decide alone, three in a row can.
    pub max_block_share: f64,
    /// Time constant of the body's roll and pitch following the load transfer, s: the
    /// lateral and longitudinal accelerations enter the fit through this lag.
    pub transfer_lag_s: f64,
    /// Give evidence of added load (the supervisor then calls a change of two or more tyres'
    /// radii added mass while it lasts).
    pub load_evidence: bool,
}

impl Default for ForceBalanceParams {
    fn default() -> Self {
        ForceBalanceParams {
            min_speed_mps: 20.0 / 3.6,
            block_s: 10.0,
            filter_hz: 5.0,
            fit_rate_hz: 100.0,
            max_relative_sd: 0.1,
            settle_blocks: 3,
            learn_blocks: 30,
            tolerance: 0.08,
            spring_shift: 0.25,
            damper_shift: 0.3,
            load_shift: 0.15,
            sd_floor: 0.01,
            clip_shifts: 3.0,
            cusum_threshold: 25.0,
            max_block_share: 0.34,
            transfer_lag_s: 0.15,
            load_evidence: false,
        }
    }
}

impl ForceBalanceParams {
    /// Checks the settings, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        Error::check_range("min_speed_mps", self.min_speed_mps, 0.0, 100.0)?;
        Error::check_range("block_s", self.block_s, 1.0, 3600.0)?;
        Error::check_range("filter_hz", self.filter_hz, 0.5, 50.0)?;
        Error::check_range(
            "fit_rate_hz",
            self.fit_rate_hz,
            8.0 * self.filter_hz,
            10_000.0,
        )?;
        Error::check_range("max_relative_sd", self.max_relative_sd, 1e-3, 10.0)?;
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
        Error::check_range("transfer_lag_s", self.transfer_lag_s, 0.0, 2.0)?;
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
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<ForceBalance, Error> {
        vehicle.check()?;
        ForceBalance::new(
            self,
            vehicle.sensors.body_accelerometers,
            vehicle.nominal_rolling_radius_m(),
        )
    }
}

/// The filters of every signal: each with the same state-variable filter, so the force
/// balance holds between the filtered signals as between the raw ones.
#[derive(Clone, Copy, Debug)]
struct Filters {
    deflection: PerWheel<StateVariableFilter<2>>,
    accel: PerWheel<StateVariableFilter<2>>,
    rear_centre: StateVariableFilter<2>,
    lat: StateVariableFilter<2>,
    long: StateVariableFilter<2>,
    /// The lateral and longitudinal accelerations through the transfer lag, m/s^2 (NaN:
    /// start from the next value).
    lagged: [f64; 2],
    /// Time left before the filters have settled, s.
    settling_s: f64,
    /// Sums of the current group of high-rate samples: each corner's deflection and
    /// acceleration, the rear centre's acceleration.
    sums: Sums,
    /// Samples in the current group.
    grouped: usize,
}

/// Sums over a group of high-rate samples.
#[derive(Clone, Copy, Debug, Default)]
struct Sums {
    deflection: [f64; 4],
    accel: [f64; 4],
    rear_centre: f64,
}

impl Filters {
    fn new(filter_hz: f64) -> Result<Self, Error> {
        let f = StateVariableFilter::<2>::new(2.0 * core::f64::consts::PI * filter_hz)?;
        Ok(Filters {
            deflection: PerWheel::splat(f),
            accel: PerWheel::splat(f),
            rear_centre: f,
            lat: f,
            long: f,
            lagged: [f64::NAN; 2],
            settling_s: SETTLE_S,
            sums: Sums::default(),
            grouped: 0,
        })
    }

    fn restart(&mut self) {
        for (_, f) in self.deflection.iter_mut() {
            f.reset();
        }
        for (_, f) in self.accel.iter_mut() {
            f.reset();
        }
        for f in [&mut self.rear_centre, &mut self.lat, &mut self.long] {
            f.reset();
        }
        self.lagged = [f64::NAN; 2];
        self.settling_s = SETTLE_S;
        self.sums = Sums::default();
        self.grouped = 0;
    }
}

/// The signals of one tick, checked.
struct TickData<'a> {
    deflection: PerWheel<&'a [f64]>,
    accel: PerWheel<&'a [f64]>,
    rear_centre: &'a [f64],
    period_s: f64,
    start_s: f64,
}

/// Spring and damper faults from body acceleration and ride height; see the crate
/// documentation.
#[derive(Clone, Debug)]
pub struct ForceBalance {
    params: ForceBalanceParams,
    layout: BodyAccelerometers,
    zone: OperatingZone,
    clock: TickClock,
    block: BlockTimer,
    next_start_s: f64,
    filters: Filters,
    corners: PerWheel<BlockFit<CORNER_TERMS>>,
    pair: BlockFit<PAIR_TERMS>,
    monitors: SuspensionMonitors,
    last: PerWheel<Option<[f64; 2]>>,
    /// The high-rate signals' sample period, s.
    period_s: f64,
    /// The ECU's rolling radius, m (the speed from the wheels without a reference speed).
    rolling_radius_m: f64,
    /// Whether the blocks and filters are empty since the last forget (a car without ride
    /// height forgets nothing every tick).
    forgotten: bool,
}

impl ForceBalance {
    /// A detector with these settings on a car whose body accelerometers sit as `layout`
    /// says and whose ABS ECU's rolling radius is `rolling_radius_m`.
    pub fn new(
        params: ForceBalanceParams,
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
            .requiring(SignalSet::of(&[
                SignalId::HighRateSuspensionDeflection,
                SignalId::AccelLat,
                SignalId::AccelLong,
            ]));
        Ok(ForceBalance {
            params,
            layout,
            zone,
            clock: TickClock::new(0.5),
            block: BlockTimer::default(),
            next_start_s: f64::NAN,
            filters: Filters::new(params.filter_hz)?,
            corners: PerWheel::splat(BlockFit::new()),
            pair: BlockFit::new(),
            monitors: SuspensionMonitors::new(&params.monitor())?,
            last: PerWheel::splat(None),
            period_s: f64::NAN,
            rolling_radius_m,
            forgotten: true,
        })
    }

    /// The settings.
    pub fn params(&self) -> &ForceBalanceParams {
        &self.params
    }

    /// The corner monitors.
    pub fn monitors(&self) -> &PerWheel<SuspensionMonitor> {
        &self.monitors.corners
    }

    /// Whether every corner has learned its reference.
    pub fn learned(&self) -> bool {
        self.monitors.corners.iter().all(|(_, m)| m.learned())
    }

    /// Each corner's last block estimate of `[ks/ms (1/s^2), Bs/ms (1/s)]`, if it had one.
    pub fn last_estimates(&self) -> PerWheel<Option<[f64; 2]>> {
        self.last
    }

    fn forget_blocks(&mut self) {
        if self.forgotten {
            return;
        }
        self.forgotten = true;
        self.block.forget();
        self.next_start_s = f64::NAN;
        self.filters.restart();
        for (_, f) in self.corners.iter_mut() {
            f.clear();
        }
        self.pair.clear();
    }

    /// The tick's high-rate blocks, checked against each other.
    fn read<'a>(&self, sample: &VehicleSample<'a>) -> Result<TickData<'a>, Unavailable> {
        let missing = |id| Err(Unavailable::MissingSignal(id));
        let mut deflection = PerWheel::splat(&[][..]);
        let mut accel = PerWheel::splat(&[][..]);
        let Some(first) = sample.suspension_deflection_high_rate.fl else {
            return missing(SignalId::HighRateSuspensionDeflection);
        };
        let lines_up = |b: &itpms_core::Block<'_>| b.is_well_formed() && first.aligned_with(b);
        for w in Wheel::ALL {
            match sample.suspension_deflection_high_rate[w] {
                None => return missing(SignalId::HighRateSuspensionDeflection),
                Some(b) if !lines_up(&b) => {
                    return Err(Unavailable::InvalidSignal(
                        SignalId::HighRateSuspensionDeflection,
                    ));
                }
                Some(b) => deflection[w] = b.values,
            }
            if own_accelerometer(self.layout, w) {
                match sample.chassis_accel_high_rate[w] {
                    None => return missing(SignalId::HighRateChassisAccel),
                    Some(b) if !lines_up(&b) => {
                        return Err(Unavailable::InvalidSignal(SignalId::HighRateChassisAccel));
                    }
                    Some(b) => accel[w] = b.values,
                }
            }
        }
        let rear_centre = match self.layout {
            BodyAccelerometers::Corners => &[][..],
            BodyAccelerometers::FrontCornersRearCentre => {
                match sample.chassis_accel_rear_centre_high_rate {
                    None => return missing(SignalId::HighRateRearCentreAccel),
                    Some(b) if !lines_up(&b) => {
                        return Err(Unavailable::InvalidSignal(
                            SignalId::HighRateRearCentreAccel,
                        ));
                    }
                    Some(b) => b.values,
                }
            }
        };
        Ok(TickData {
            deflection,
            accel,
            rear_centre,
            period_s: first.sample_period_s,
            start_s: first.start_time_s,
        })
    }

    /// High-rate samples averaged per fitted sample.
    fn group(&self) -> usize {
        libm::round(1.0 / (self.period_s * self.params.fit_rate_hz)).max(1.0) as usize
    }

    /// Averages the tick's samples in groups, filters the means and, if `fit`, adds them to
    /// the block's fits.
    fn feed(&mut self, data: &TickData<'_>, lat: f64, long: f64, fit: bool) {
        let group = self.group();
        let dt = data.period_s * group as f64;
        let pair = self.layout == BodyAccelerometers::FrontCornersRearCentre;
        let gain = if self.params.transfer_lag_s > 0.0 {
            1.0 - libm::exp(-dt / self.params.transfer_lag_s)
        } else {
            1.0
        };
        let value = |v: &[f64], k: usize| v.get(k).copied().unwrap_or(f64::NAN);
        for k in 0..data.deflection.fl.len() {
            let f = &mut self.filters;
            for (i, w) in Wheel::ALL.into_iter().enumerate() {
                if let (Some(d), Some(a)) = (f.sums.deflection.get_mut(i), f.sums.accel.get_mut(i))
                {
                    *d += value(data.deflection[w], k);
                    if own_accelerometer(self.layout, w) {
                        *a += value(data.accel[w], k);
                    }
                }
            }
            if pair {
                f.sums.rear_centre += value(data.rear_centre, k);
            }
            f.grouped += 1;
            if f.grouped < group {
                continue;
            }
            let n = f.grouped as f64;
            let sums = core::mem::take(&mut f.sums);
            f.grouped = 0;
            for (l, x) in f.lagged.iter_mut().zip([lat, long]) {
                *l = if l.is_finite() {
                    *l + gain * (x - *l)
                } else {
                    x
                };
            }
            let [lat_lag, long_lag] = f.lagged;
            f.lat.step_linear(lat_lag, dt);
            f.long.step_linear(long_lag, dt);
            let transfer = [
                f.lat.derivative(0),
                f.lat.derivative(1),
                f.long.derivative(0),
                f.long.derivative(1),
            ];
            let [y0, y1, x0, x1] = transfer;
            let mut d = PerWheel::splat([0.0; 2]);
            for (i, w) in Wheel::ALL.into_iter().enumerate() {
                let mean = |v: &[f64; 4]| v.get(i).map_or(f64::NAN, |x| x / n);
                let fd = &mut f.deflection[w];
                fd.step_linear(mean(&sums.deflection), dt);
                d[w] = [MM * fd.derivative(0), MM * fd.derivative(1)];
                if own_accelerometer(self.layout, w) {
                    f.accel[w].step_linear(mean(&sums.accel), dt);
                }
            }
            if pair {
                f.rear_centre.step_linear(sums.rear_centre / n, dt);
            }
            if f.settling_s > 0.0 {
                f.settling_s -= dt;
                continue;
            }
            if !fit {
                continue;
            }
            for w in Wheel::ALL {
                if own_accelerometer(self.layout, w) {
                    let [x, v] = d[w];
                    self.corners[w].add(&[x, v, y0, y1, x0, x1, 1.0], f.accel[w].derivative(0));
                }
            }
            if pair {
                let ([xl, vl], [xr, vr]) = (d.rl, d.rr);
                self.pair.add(
                    &[xl, vl, xr, vr, y0, y1, x0, x1, 1.0],
                    f.rear_centre.derivative(0),
                );
            }
        }
    }

    /// Closes a block: each corner's `[ks/ms, Bs/ms]` if it is well determined.
    fn close(&mut self) -> PerWheel<Option<[f64; 2]>> {
        let p = self.params;
        // Samples over the filter's memory count as one.
        let inflation = 1.0 / (self.period_s * self.group() as f64 * 2.0 * p.filter_hz);
        let judge = |k: f64, sk: f64, b: f64, sb: f64| {
            (k > 0.0 && b > 0.0 && sk < p.max_relative_sd * k && sb < p.max_relative_sd * b)
                .then_some([k, b])
        };
        let mut out = PerWheel::splat(None);
        let pair = self.layout == BodyAccelerometers::FrontCornersRearCentre;
        for w in Wheel::ALL {
            if !own_accelerometer(self.layout, w) {
                continue;
            }
            if let Some(e) = self.corners[w].solve(inflation) {
                let [k, b, ..] = e.theta;
                let [sk, sb, ..] = e.sd;
                out[w] = judge(-k * MM, sk * MM, -b * MM, sb * MM);
            }
            self.corners[w].clear();
        }
        if pair {
            if let Some(e) = self.pair.solve(inflation) {
                // The rear centre feels the mean of the two corners: twice each one's share.
                let [kl, bl, kr, br, ..] = e.theta;
                let [skl, sbl, skr, sbr, ..] = e.sd;
                let s = 2.0 * MM;
                out.rl = judge(-kl * s, skl * s, -bl * s, sbl * s);
                out.rr = judge(-kr * s, skr * s, -br * s, sbr * s);
            }
            self.pair.clear();
        }
        out
    }
}

impl Detector for ForceBalance {
    fn name(&self) -> &str {
        "force-balance"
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
        let data = match self.read(sample) {
            Ok(d) => d,
            Err(reason) => {
                self.forget_blocks();
                return Evidence::unavailable(reason);
            }
        };
        let (Some(lat), Some(long)) = (
            sample.accel_lat_mps2.finite(),
            sample.accel_long_mps2.finite(),
        ) else {
            self.forget_blocks();
            return Evidence::unavailable(Unavailable::MissingSignal(SignalId::AccelLat));
        };
        self.forgotten = false;
        // NaN (no previous tick) restarts too.
        if libm::fabs(data.start_s - self.next_start_s) > 1.5 * data.period_s
            || libm::fabs(data.period_s / self.period_s - 1.0) > 1e-9
        {
            self.filters.restart();
        }
        self.next_start_s = data.start_s + data.deflection.fl.len() as f64 * data.period_s;
        self.period_s = data.period_s;
        let valid = sample.speed_mps(self.rolling_radius_m) >= self.params.min_speed_mps;
        self.feed(&data, lat, long, valid);
        let learning = !self.learned();
        if !valid {
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        self.block.tick(sample.time_s);
        if !self.block.full(self.params.block_s) {
            return between_blocks(learning);
        }
        self.block.restart();
        let estimates = self.close();
        self.last = estimates;
        let p = self.params;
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
        let mut r = StateReader::new("force-balance", state);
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

/// Whether corner `w` has its own body accelerometer in `layout` (else the rear centre one
/// feels it with its neighbour).
fn own_accelerometer(layout: BodyAccelerometers, w: Wheel) -> bool {
    match layout {
        BodyAccelerometers::Corners => true,
        BodyAccelerometers::FrontCornersRearCentre => w.axle() == itpms_core::Axle::Front,
    }
}
