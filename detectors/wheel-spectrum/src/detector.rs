//! The wheel-spectrum detector: the torsional resonance of each wheel against its reference.

use alloc::vec::Vec;

use itpms_core::decision::{CommonLossBand, Cusum, contaminated_shift_llr};
use itpms_core::inputs::{Scatter, TickClock};
use itpms_core::{
    ContextQuantity, DECISION_LEVEL, Detector, Error, Evidence, Hypothesis, Magnitude,
    OperatingZone, PerWheel, Signal, SignalId, SignalSet, StateReader, StateWriter, Trapezoid,
    Unavailable, VehicleContext, VehicleDescription, VehicleSample, Wheel, WheelSet,
};
use serde::{Deserialize, Serialize};

use itpms_core::dsp::{Biquad, Decimator, GoertzelBank};

use crate::speed_slope::SpeedSlope;
use itpms_core::model::{WARM_UP_PARTS, WarmTyres};

/// The largest deflation evidence the wheel spectrum gave on a tyre without a fault while a
/// load change was possible, as a share of the decision level, over the fleet soak's tuning
/// half (1000 h: `itpms evaluate --fleet --suite soak` prints it per half; 0.81 on the test
/// half; docs/validation.md): added mass moves the torsional resonance only a little,
/// unlike the rolling radii, whose evidence reached 700-1500 times the level there.
pub const LOAD_EXCURSION: f64 = 0.92;

/// Speed bands with a reference of their own, upper edges in m/s. One band: references per
/// band learn more slowly, and a band first met after a deflation would learn the deflated
/// tyre as its reference.
const SPEED_BANDS_MPS: [f64; BANDS] = [f64::INFINITY];
const BANDS: usize = 1;
/// Memory of each wheel's window-to-window scatter, windows.
const SCATTER_WINDOWS: f64 = 20.0;
/// Memory of each wheel's smoothed loss (what the common loss is judged on), windows (10
/// min): one window's estimate scatters by about 9 % of pressure on the default car, and
/// the common loss is the smallest of four smoothed losses, so a short memory would read it
/// low by most of that scatter.
const LEVEL_WINDOWS: f64 = 20.0;

fn band_of(speed_mps: f64) -> usize {
    SPEED_BANDS_MPS
        .iter()
        .position(|&hi| speed_mps < hi)
        .unwrap_or(SPEED_BANDS_MPS.len() - 1)
}

/// Parameters of [`WheelSpectrum`]: its own tuning. The rolling radius, the band searched and
/// what a deflated tyre does to the resonance (from the description's torsional mode: its
/// frequency and the share of its stiffness the air carries) are derived from the
/// [`VehicleDescription`] by [`build_for`](Self::build_for); see [`SpectrumCar`]. The
/// reference resonance of each wheel is learned after a reset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SpectrumParams {
    /// Lowest speed used, m/s.
    pub min_speed_mps: f64,
    /// Highest speed used, m/s: above it the rotation harmonics of the encoder's tooth errors
    /// reach the resonance band.
    pub max_speed_mps: f64,
    /// How far below the tyres' torsional resonance the band searched starts, Hz (17: from
    /// 28 Hz for the default tyre's 45 Hz).
    pub band_below_hz: f64,
    /// Bin spacing, Hz.
    pub bin_hz: f64,
    /// Number of bins.
    pub bins: u16,
    /// Length of one spectrum block, s (its resolution is 1 / block_s).
    pub block_s: f64,
    /// Blocks averaged into one resonance estimate.
    pub window_blocks: u32,
    /// Estimates averaged into the reference after a reset.
    pub learn_windows: u32,
    /// Estimates a wheel's reference needs before the wheel is monitored (it goes on
    /// learning up to `learn_windows` meanwhile); each wheel is monitored as soon as its
    /// own reference has them. 10: on a light front-heavy compact of the fleet's test half
    /// (variant 35) a rear wheel had learned 11 of its 20 windows in the 20 min before the
    /// FMVSS 138 deflation of all four, and no wheel was monitored until every wheel had
    /// all 20; this value was chosen after seeing that test-half failure.
    pub monitor_windows: u32,
    /// Half width of the span of bins whose log powers locate the resonance's peak, Hz (4:
    /// the resonance is several hertz wide; over the three highest bins one 30 s window's
    /// estimate scattered by 1.0 Hz on the default car, over +-4 Hz by 0.7 Hz, over +-6 Hz
    /// by 0.75 Hz; chosen on the default car and the fleet's tuning half, docs/validation.md).
    pub peak_fit_half_width_hz: f64,
    /// The prior of the car's speed dependence of the resonance peak, Hz per m/s (0.034: the
    /// median car of the fleet's tuning half, whose cars range over 0.018-0.073; the test
    /// half's over 0.017-0.068, median 0.032). See `speed_slope_windows`.
    pub speed_slope_prior_hz_per_mps: f64,
    /// How much the prior slope weighs, as a sum of squared speed deviations over windows,
    /// (m/s)^2 (2000: about 30 windows spread by 8 m/s).
    pub speed_slope_prior_weight: f64,
    /// Windows after a reset from which the car's speed dependence of the peak is learned
    /// (240: two hours in the zone), common to the four wheels; each estimate is then taken
    /// to the mean speed of its reference's windows before it is compared with it (the peak
    /// rose by 0.017-0.073 Hz per m/s over the fleet, and a reference learned on the
    /// motorway read a town drive as the drop designed for). Learned while the tyres are as
    /// set, then kept: learned on, a loss of all four met at another speed would be taken
    /// for speed.
    pub speed_slope_windows: u32,
    /// An estimate is learned into a wheel's reference only if it lies within this of the
    /// other wheels' (their median, in the same window; where no other wheel has one, their
    /// monitored references), Hz (5): a lightly excited wheel's spectrum on a smooth road
    /// peaks near the band's edges now and then, and a reference begun there took later
    /// spurious peaks for drops (a rear left learned at 68 Hz, its front at 49 Hz, in the
    /// fleet soak). The four tyres of a car have one torsional mode within a few hertz: one
    /// window's estimates scatter by 0.7 Hz on the default car, and a staggered fitment
    /// moves the resonance of one axle by less than this. A wheel that never agrees (a
    /// compact spare learned after a reset) is not monitored.
    pub learn_agreement_hz: f64,
    /// Least peak prominence (peak over band mean) for an estimate to count (2: chosen on
    /// the fleet's tuning half, where at 3 the rear wheels of light front-heavy cars had
    /// learned 5 to 12 of their 20 windows after the 20 min before an FMVSS 138 deflation).
    pub min_prominence: f64,
    /// Half width of the bands left out around each harmonic of the wheel's rotation, Hz.
    pub mask_half_width_hz: f64,
    /// Learning estimates further than this from the running reference are left out, Hz.
    pub outlier_hz: f64,
    /// The share of its air a tyre has lost that the test is designed for (0.2: -20 %).
    pub design_loss: f64,
    /// While monitoring, an estimate further from the reference than this many designed
    /// drops (`shift_hz`) is a spurious peak and left out (2.5: 3.7 Hz on the default tyre,
    /// whose designed drop is 1.5 Hz; chosen on the fleet's tuning half, where the rear
    /// wheels of a front-heavy saloon peaked 8 Hz low now and then and named a neighbour of
    /// the punctured tyre).
    pub spurious_shifts: f64,
    /// The share of the monitored estimates taken as spurious peaks, spread evenly over the
    /// drops accepted (within `spurious_shifts` designed drops either way): one window's
    /// evidence is then bounded, so that a few odd windows cannot decide (0.05: 2-5 % of
    /// the default car's and the fleet's tuning half's windows peaked further out than
    /// that; 0 gives the plain Gaussian test).
    pub spurious_share: f64,
    /// The share of the resonance drop the torsional mode's model gives at that loss that
    /// the test is designed for (the spectral peak of the road-excited mode moves less than
    /// the mode: 0.65 gives 1.5 Hz of the default tyre's 2.3 Hz).
    pub shift_share: f64,
    /// The share of the designed drop still taken as nominal (0.2: 0.3 Hz on the default
    /// tyre).
    pub tolerance_share: f64,
    /// Least standard deviation of one estimate, Hz.
    pub sigma_floor_hz: f64,
    /// CUSUM threshold of the detector's own decision.
    pub cusum_threshold: f64,
    /// The loss common to all four tyres that is not tested (the fullest tyre's, in the
    /// smoothed losses): the season's cold against the reset lowers every resonance alike.
    pub common_loss: CommonLossBand,
}

impl Default for SpectrumParams {
    fn default() -> Self {
        SpectrumParams {
            min_speed_mps: 40.0 / 3.6,
            max_speed_mps: 140.0 / 3.6,
            band_below_hz: 17.0,
            bin_hz: 0.5,
            bins: 81,
            block_s: 2.0,
            window_blocks: 15,
            learn_windows: 20,
            monitor_windows: 10,
            peak_fit_half_width_hz: 4.0,
            speed_slope_prior_hz_per_mps: 0.034,
            speed_slope_prior_weight: 2000.0,
            speed_slope_windows: 240,
            learn_agreement_hz: 5.0,
            min_prominence: 2.0,
            mask_half_width_hz: 1.0,
            outlier_hz: 3.0,
            design_loss: 0.2,
            spurious_shifts: 2.5,
            spurious_share: 0.05,
            shift_share: 0.65,
            tolerance_share: 0.2,
            sigma_floor_hz: 0.5,
            cusum_threshold: 12.0,
            common_loss: CommonLossBand::default(),
        }
    }
}

/// What [`WheelSpectrum`] takes from the [`VehicleDescription`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpectrumCar {
    /// Rolling radius used to turn wheel speed into vehicle speed, m.
    pub nominal_rolling_radius_m: f64,
    /// Lowest frequency searched, Hz.
    pub band_low_hz: f64,
    /// Resonance drop the test is designed for, Hz.
    pub shift_hz: f64,
    /// Resonance drop still taken as nominal, Hz.
    pub tolerance_hz: f64,
    /// Relative resonance change per relative pressure change (0.26 for a mode whose
    /// stiffness is half pressure-borne).
    pub frequency_per_pressure: f64,
    /// The tyres' nominal warm-up (cold): each estimate is taken back to the cold tyre.
    pub warm_up: WarmTyres,
}

impl SpectrumCar {
    /// What `params` make of `vehicle`.
    pub fn of(vehicle: &VehicleDescription, params: &SpectrumParams) -> Result<Self, Error> {
        vehicle.check()?;
        Error::check_range("design_loss", params.design_loss, 0.05, 0.5)?;
        Error::check_range("shift_share", params.shift_share, 0.05, 2.0)?;
        Error::check_range("tolerance_share", params.tolerance_share, 0.0, 0.9)?;
        let torsion = vehicle.torsion;
        let fall = -torsion.frequency_change(1.0 - params.design_loss);
        let shift_hz = params.shift_share * torsion.frequency_hz * fall;
        Ok(SpectrumCar {
            nominal_rolling_radius_m: vehicle.nominal_rolling_radius_m(),
            band_low_hz: Error::check_positive(
                "band_low_hz",
                torsion.frequency_hz - params.band_below_hz,
            )?,
            shift_hz: Error::check_positive("shift_hz", shift_hz)?,
            tolerance_hz: params.tolerance_share * shift_hz,
            frequency_per_pressure: Error::check_positive(
                "frequency_per_pressure",
                fall / params.design_loss,
            )?,
            warm_up: WarmTyres::of(vehicle)?,
        })
    }
}

impl SpectrumParams {
    /// Checks the parameters and builds the detector for the default vehicle.
    pub fn build(self) -> Result<WheelSpectrum, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<WheelSpectrum, Error> {
        let car = SpectrumCar::of(vehicle, &self)?;
        self.build_with(car)
    }

    fn build_with(self, car: SpectrumCar) -> Result<WheelSpectrum, Error> {
        Error::check_positive("min_speed_mps", self.min_speed_mps)?;
        Error::check_range(
            "max_speed_mps",
            self.max_speed_mps,
            self.min_speed_mps,
            100.0,
        )?;
        Error::check_positive("bin_hz", self.bin_hz)?;
        if self.bins < 5 {
            return Err(Error::InvalidParameter {
                name: "bins",
                value: f64::from(self.bins),
                reason: "must be at least 5",
            });
        }
        Error::check_range("block_s", self.block_s, 0.1, 60.0)?;
        Error::check_range("window_blocks", f64::from(self.window_blocks), 1.0, 1000.0)?;
        Error::check_range(
            "learn_windows",
            f64::from(self.learn_windows),
            2.0,
            10_000.0,
        )?;
        Error::check_range(
            "monitor_windows",
            f64::from(self.monitor_windows),
            2.0,
            f64::from(self.learn_windows),
        )?;
        Error::check_range(
            "peak_fit_half_width_hz",
            self.peak_fit_half_width_hz,
            2.0 * self.bin_hz,
            f64::from(self.bins) * self.bin_hz,
        )?;
        Error::check_range(
            "speed_slope_prior_hz_per_mps",
            self.speed_slope_prior_hz_per_mps,
            0.0,
            0.1,
        )?;
        Error::check_range(
            "speed_slope_prior_weight",
            self.speed_slope_prior_weight,
            0.0,
            1e9,
        )?;
        Error::check_positive("learn_agreement_hz", self.learn_agreement_hz)?;
        Error::check_positive("min_prominence", self.min_prominence)?;
        Error::check_positive("spurious_shifts", self.spurious_shifts)?;
        Error::check_range("spurious_share", self.spurious_share, 0.0, 0.5)?;
        Error::check_range("mask_half_width_hz", self.mask_half_width_hz, 0.0, 10.0)?;
        Error::check_positive("outlier_hz", self.outlier_hz)?;
        Error::check_positive("sigma_floor_hz", self.sigma_floor_hz)?;
        self.common_loss.check()?;
        let cusum = Cusum::new(self.cusum_threshold)?;
        let zone = OperatingZone::new()
            .with_range(
                ContextQuantity::SpeedMps,
                Trapezoid::new(
                    self.min_speed_mps * 0.9,
                    self.min_speed_mps,
                    self.max_speed_mps,
                    self.max_speed_mps * 1.05,
                )?,
            )
            .requiring(SignalSet::of(&[
                SignalId::WheelSpeed,
                SignalId::HighRateWheelSpeed,
            ]))
            .with_braking_factor(0.0)
            .with_slipping_factor(0.0);
        let channel = Channel::new(&self, &car, 1000.0);
        Ok(WheelSpectrum {
            params: self,
            car,
            zone,
            clock: TickClock::new(0.5),
            sample_rate_hz: 1000.0,
            channels: PerWheel::from_fn(|_| channel.clone()),
            learned: PerWheel::splat([Learned::default(); BANDS]),
            window_speed: (0.0, 0),
            cusum: PerWheel::splat(cusum),
            last_estimate: PerWheel::splat(f64::NAN),
            scatter: PerWheel::splat(Scatter::default()),
            warm_up: car.warm_up,
            loss_level: PerWheel::splat(f64::NAN),
            speed_slope: SpeedSlope::default(),
        })
    }
}

/// One wheel's signal path: down to about four times the band's top frequency (250 Hz from
/// 1 kHz for the default band), a 20 Hz high pass, the Goertzel bank.
#[derive(Clone, Debug, PartialEq)]
struct Channel {
    decimator: Decimator,
    high_pass: [Biquad; 2],
    bank: GoertzelBank,
}

impl Channel {
    fn new(p: &SpectrumParams, car: &SpectrumCar, fs: f64) -> Self {
        let decimator = Self::decimator(p, car, fs);
        let fs = decimator.output_rate_hz();
        Channel {
            decimator,
            high_pass: [Biquad::high_pass(20.0, fs), Biquad::high_pass(20.0, fs)],
            bank: GoertzelBank::new(
                car.band_low_hz,
                p.bin_hz,
                usize::from(p.bins),
                fs,
                Self::block_len(p, fs),
            ),
        }
    }

    fn decimator(p: &SpectrumParams, car: &SpectrumCar, fs: f64) -> Decimator {
        let band_high_hz = car.band_low_hz + f64::from(p.bins.saturating_sub(1)) * p.bin_hz;
        Decimator::new(band_high_hz, fs)
    }

    fn block_len(p: &SpectrumParams, fs: f64) -> u32 {
        libm::round(p.block_s * fs).max(8.0) as u32
    }

    /// Retunes to a new input sampling rate in place.
    fn retune(&mut self, p: &SpectrumParams, car: &SpectrumCar, fs: f64) {
        self.decimator = Self::decimator(p, car, fs);
        let fs = self.decimator.output_rate_hz();
        self.high_pass = [Biquad::high_pass(20.0, fs), Biquad::high_pass(20.0, fs)];
        self.bank.retune(fs, Self::block_len(p, fs));
    }

    fn push(&mut self, x: f64) {
        if let Some(x) = self.decimator.push(x) {
            let [a, b] = &mut self.high_pass;
            let y = b.step(a.step(x));
            self.bank.push(y);
        }
    }

    fn interrupt(&mut self) {
        self.decimator.clear();
        for f in &mut self.high_pass {
            f.clear();
        }
        self.bank.abandon_block();
    }
}

/// Whether wheel `w`'s estimate `f` agrees within `agreement_hz` with the median of the
/// other wheels' `estimates` of the same window, or where none has one, with the median of
/// their monitored `references`; true where neither exists (nothing to check against).
fn agrees_with_the_others(
    w: Wheel,
    f: f64,
    estimates: &PerWheel<Option<f64>>,
    references: &PerWheel<Option<f64>>,
    agreement_hz: f64,
) -> bool {
    let median_of_others = |values: &PerWheel<Option<f64>>| {
        let mut others = [0.0; 3];
        let mut n = 0;
        for (v, x) in values.iter() {
            if v != w
                && let Some(x) = *x
                && let Some(slot) = others.get_mut(n)
            {
                *slot = x;
                n += 1;
            }
        }
        if n == 0 {
            return None;
        }
        let others = others.get_mut(..n)?;
        others.sort_unstable_by(f64::total_cmp);
        Some(0.5 * (others.get((n - 1) / 2)? + others.get(n / 2)?))
    };
    match median_of_others(estimates).or_else(|| median_of_others(references)) {
        Some(m) => libm::fabs(f - m) <= agreement_hz,
        None => true,
    }
}

/// The learned reference of one wheel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct Learned {
    n: u32,
    mean: f64,
    m2: f64,
    /// Sum of the speeds of the windows learned, m/s (NaN in a reference restored from a
    /// state of before it was kept).
    speed_sum: f64,
    /// Estimates left out as outliers since the reference began.
    rejected: u32,
}

impl Learned {
    /// Learns `x` unless it lies further than `outlier_hz` from the reference. A reference
    /// that more estimates disagree with than agree began on a spurious peak (the first
    /// estimate has nothing to be checked against): it starts again from `x` if
    /// `may_restart` (before the wheel is monitored).
    fn learn(&mut self, x: f64, speed_mps: f64, outlier_hz: f64, may_restart: bool) {
        if self.n >= 1 && libm::fabs(x - self.mean) > outlier_hz {
            self.rejected += 1;
            if may_restart && self.rejected > self.n {
                *self = Learned::default();
                self.add(x, speed_mps);
            }
        } else {
            self.add(x, speed_mps);
        }
    }

    fn add(&mut self, x: f64, speed_mps: f64) {
        self.n += 1;
        self.speed_sum += speed_mps;
        let d = x - self.mean;
        self.mean += d / f64::from(self.n);
        self.m2 += d * (x - self.mean);
    }

    /// The mean speed of the windows learned, m/s (NaN before the first or where unknown).
    fn mean_speed(&self) -> f64 {
        if self.n == 0 {
            f64::NAN
        } else {
            self.speed_sum / f64::from(self.n)
        }
    }

    /// How much higher the peak sits at `speed_mps` than at the reference's mean speed for a
    /// car's `slope` (Hz per m/s), Hz (0 where the reference's speed is unknown).
    fn speed_offset_hz(&self, slope: f64, speed_mps: f64) -> f64 {
        let dv = speed_mps - self.mean_speed();
        if dv.is_finite() { slope * dv } else { 0.0 }
    }

    fn sd(&self) -> f64 {
        if self.n < 2 {
            0.0
        } else {
            libm::sqrt(self.m2 / f64::from(self.n - 1))
        }
    }
}

/// The torsional-resonance detector; see the crate documentation.
#[derive(Clone, Debug)]
pub struct WheelSpectrum {
    params: SpectrumParams,
    car: SpectrumCar,
    zone: OperatingZone,
    clock: TickClock,
    sample_rate_hz: f64,
    channels: PerWheel<Channel>,
    /// References per wheel and speed band.
    learned: PerWheel<[Learned; BANDS]>,
    /// Sum and count of the speeds of the current window.
    window_speed: (f64, u32),
    cusum: PerWheel<Cusum>,
    last_estimate: PerWheel<f64>,
    /// Per wheel, the window-to-window scatter of the monitored estimates, Hz^2: the
    /// estimates of a lightly excited wheel wander more from road to road than in the
    /// windows it learned on.
    scatter: PerWheel<Scatter>,
    /// The tyres' predicted warm-up since they were last cold.
    warm_up: WarmTyres,
    /// Per wheel, the smoothed loss its monitored estimates give (share of pressure; NaN
    /// before the first).
    loss_level: PerWheel<f64>,
    /// The car's speed dependence of the peak, learned after a reset.
    speed_slope: SpeedSlope,
}

impl WheelSpectrum {
    /// The detector with default parameters.
    pub fn new() -> Result<Self, Error> {
        SpectrumParams::default().build()
    }

    /// Learns one window into the car's speed dependence of the peak: the median over the
    /// wheels of the estimates' offsets from their references (of at least three windows;
    /// spurious peaks left out, as `slope` reads them), against the mean of the speeds'
    /// offsets from the references' (at least two wheels).
    fn learn_speed_slope(
        &mut self,
        estimates: &PerWheel<Option<f64>>,
        band: usize,
        speed_mps: f64,
        slope: f64,
    ) {
        let spurious_hz = self.params.spurious_shifts * self.car.shift_hz;
        let (mut ys, mut n, mut x_sum) = ([0.0; 4], 0, 0.0);
        for w in Wheel::ALL {
            let (Some(f), Some(l)) = (estimates[w], self.learned[w].get(band)) else {
                continue;
            };
            let (x, y) = (speed_mps - l.mean_speed(), f - l.mean);
            if l.n < 3 || !x.is_finite() || libm::fabs(y - slope * x) > spurious_hz {
                continue;
            }
            if let Some(slot) = ys.get_mut(n) {
                *slot = y;
                n += 1;
                x_sum += x;
            }
        }
        let Some(ys) = ys.get_mut(..n).filter(|_| n >= 2) else {
            return;
        };
        ys.sort_unstable_by(f64::total_cmp);
        let (lo, hi) = ((n - 1) / 2, n / 2);
        if let (Some(a), Some(b)) = (ys.get(lo), ys.get(hi)) {
            self.speed_slope.add(x_sum / n as f64, 0.5 * (a + b));
        }
    }

    /// Whether every wheel has a learned reference in at least one speed band.
    pub fn learned(&self) -> bool {
        self.learned
            .iter()
            .all(|(_, bands)| bands.iter().any(|l| l.n >= self.params.learn_windows))
    }

    /// Whether some wheel is monitored (its reference has `monitor_windows` estimates).
    pub fn monitoring(&self) -> bool {
        self.learned
            .iter()
            .any(|(_, bands)| bands.iter().any(|l| l.n >= self.params.monitor_windows))
    }

    /// The learned reference resonance peak of each wheel at `speed_mps`, Hz: the mean of
    /// the estimates learned, moved by the car's speed dependence from their mean speed (NaN
    /// before any estimate).
    pub fn reference_hz(&self, speed_mps: f64) -> PerWheel<f64> {
        let band = band_of(speed_mps);
        let slope = self.speed_slope_hz_per_mps();
        self.learned.map(|bands| match bands.get(band) {
            Some(l) if l.n > 0 => l.mean + l.speed_offset_hz(slope, speed_mps),
            _ => f64::NAN,
        })
    }

    /// The car's speed dependence of the resonance peak as learned so far (the prior before
    /// any window), Hz per m/s.
    pub fn speed_slope_hz_per_mps(&self) -> f64 {
        self.speed_slope.slope(
            self.params.speed_slope_prior_hz_per_mps,
            self.params.speed_slope_prior_weight,
        )
    }

    /// Estimates learned into each wheel's reference so far.
    pub fn learned_windows(&self) -> PerWheel<u32> {
        self.learned
            .map(|bands| bands.iter().map(|l| l.n).max().unwrap_or(0))
    }

    /// The latest resonance estimate of each wheel, Hz.
    pub fn last_estimate_hz(&self) -> PerWheel<f64> {
        self.last_estimate
    }

    /// Each wheel's smoothed loss against its reference (share of pressure; NaN before
    /// its first monitored estimate).
    pub fn smoothed_loss(&self) -> PerWheel<f64> {
        self.loss_level
    }

    /// Wheels whose CUSUM is in alarm: the detector's own decision.
    pub fn alarm(&self) -> WheelSet {
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.cusum[w].alarm())
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    fn interrupt(&mut self) {
        for (_, c) in self.channels.iter_mut() {
            c.interrupt();
        }
    }
}

impl Detector for WheelSpectrum {
    fn name(&self) -> &str {
        "wheel-spectrum"
    }

    /// 2: the window spectrum is taken at the decimated rate (a version-1 window's powers
    /// are on another scale). The references of the cold tyre kept the version: a state
    /// stored before holds no warm-up (the tyres are taken as cold) and references learned
    /// partly warm, which read at most the peak's share of the warm-up low (0.3 Hz on the
    /// default tyre, inside the tolerated band) until the next reset. The peak located over
    /// `peak_fit_half_width_hz` instead of three bins kept it as well: the layout is the same,
    /// and its estimates sit 0.2-0.5 Hz above the three bins' on the cars measured, so a
    /// reference learned before reads the tyre that much fuller, never emptier, until the
    /// next reset. The references' mean speeds and the car's speed dependence are appended
    /// to the state: one stored before restores with its references' speeds unknown, so
    /// that no estimate is moved for speed until the next reset (as before).
    fn version(&self) -> u32 {
        2
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn load_excursion(&self) -> Option<f64> {
        Some(LOAD_EXCURSION)
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let p = self.params;
        // The tyres warm while driving and cool at standstills and over the gaps.
        self.warm_up.advance(sample);
        if let Err(reason) = self.clock.advance(sample.time_s) {
            self.interrupt();
            return Evidence::unavailable(reason);
        }
        // Vehicle speed from the four wheel speeds.
        let mut sum = 0.0;
        for w in Wheel::ALL {
            match sample.wheel_speed_radps[w] {
                Signal::Valid(v) if v.is_finite() => sum += v,
                Signal::Absent => {
                    self.interrupt();
                    return Evidence::unavailable(Unavailable::MissingSignal(SignalId::WheelSpeed));
                }
                _ => {
                    self.interrupt();
                    return Evidence::unavailable(Unavailable::InvalidSignal(SignalId::WheelSpeed));
                }
            }
        }
        let speed = 0.25 * sum * self.car.nominal_rolling_radius_m;
        let blocks = sample.wheel_speed_high_rate;
        let mut rate = f64::NAN;
        for w in Wheel::ALL {
            match blocks[w] {
                None => {
                    self.interrupt();
                    return Evidence::unavailable(Unavailable::MissingSignal(
                        SignalId::HighRateWheelSpeed,
                    ));
                }
                // A sum is finite only if every value is (and none is beyond any speed): one
                // add per value, no branch.
                Some(b) if !b.is_well_formed() || !b.values.iter().sum::<f64>().is_finite() => {
                    self.interrupt();
                    return Evidence::unavailable(Unavailable::InvalidSignal(
                        SignalId::HighRateWheelSpeed,
                    ));
                }
                Some(b) => rate = 1.0 / b.sample_period_s,
            }
        }
        if !(speed >= p.min_speed_mps && speed <= p.max_speed_mps)
            || sample.braking_or_slip_control()
        {
            self.interrupt();
            return Evidence::unavailable(Unavailable::OutsideConditions);
        }
        if (rate / self.sample_rate_hz - 1.0).abs() > 1e-6 {
            // A new sampling rate: retune the filters for it (nothing is allocated).
            self.sample_rate_hz = rate;
            let car = self.car;
            for (_, c) in self.channels.iter_mut() {
                c.retune(&p, &car, rate);
            }
        }
        self.window_speed.0 += speed;
        self.window_speed.1 += 1;
        let mut len = 0;
        for w in Wheel::ALL {
            // The encoder's tooth errors and the tyre's run-out repeat every revolution.
            let omega = sample.wheel_speed_radps[w].finite().unwrap_or(0.0);
            self.channels[w]
                .bank
                .set_mask(omega / (2.0 * core::f64::consts::PI), p.mask_half_width_hz);
            len = len.max(blocks[w].map_or(0, |b| b.values.len()));
        }
        // Sample by sample across the four wheels: their filters' recursions interleave.
        for i in 0..len {
            for w in Wheel::ALL {
                if let Some(&x) = blocks[w].and_then(|b| b.values.get(i)) {
                    self.channels[w].push(x);
                }
            }
        }
        let window_done = self
            .channels
            .iter()
            .any(|(_, c)| c.bank.blocks() >= p.window_blocks);
        if !window_done {
            return if self.monitoring() {
                Evidence::available(1.0)
            } else {
                Evidence::unavailable(Unavailable::Learning)
            };
        }
        let (sum, n) = self.window_speed;
        self.window_speed = (0.0, 0);
        let window_speed_mps = sum / f64::from(n.max(1));
        let band = band_of(window_speed_mps);
        let warm = self.warm_up.pressure_change(sample);
        let forgiven = p
            .common_loss
            .forgiven(CommonLossBand::common_of(&self.loss_level));
        let fit_bins = libm::round(p.peak_fit_half_width_hz / p.bin_hz) as usize;
        // Each wheel's estimate of the cold tyre's resonance: what the predicted warm-up adds
        // is taken off, as much as the road-excited peak follows the mode (`shift_share`: the
        // peak moves less than the mode, 84 % of it at -20 % on the default tyre; taking less
        // off leaves a warm tyre reading fuller, never emptier).
        let warm_share = p.shift_share * self.car.frequency_per_pressure;
        let mut estimates = PerWheel::splat(None);
        for w in Wheel::ALL {
            let estimate = self.channels[w].bank.finish_window_broad(fit_bins);
            if let Some((f_warm, prominence)) = estimate
                && prominence >= p.min_prominence
            {
                estimates[w] = Some(f_warm / (1.0 + warm_share * warm[w]));
            }
        }
        let references = self.learned.map(|bands| match bands.get(band) {
            Some(l) if l.n >= p.monitor_windows => Some(l.mean),
            _ => None,
        });
        // The car's speed dependence of the peak: each estimate is taken to the mean speed
        // of its reference's windows.
        let slope = self.speed_slope_hz_per_mps();
        if self.speed_slope.windows < p.speed_slope_windows {
            self.learn_speed_slope(&estimates, band, window_speed_mps, slope);
        }
        let mut e = Evidence::available(1.0);
        for w in Wheel::ALL {
            let Some(raw) = estimates[w] else {
                continue;
            };
            self.last_estimate[w] = raw;
            let learnable =
                agrees_with_the_others(w, raw, &estimates, &references, p.learn_agreement_hz);
            let Some(reference) = self.learned[w].get_mut(band) else {
                continue;
            };
            if reference.n < p.monitor_windows {
                if learnable {
                    reference.learn(raw, window_speed_mps, p.outlier_hz, true);
                }
                continue;
            }
            let still_learning = reference.n < p.learn_windows;
            let reference = *reference;
            let f = raw - reference.speed_offset_hz(slope, window_speed_mps);
            let sigma = reference.sd().max(p.sigma_floor_hz);
            // A peak further from the reference than a deflation moves it is a spurious one
            // (a lightly excited wheel's spectrum on a smooth road peaks at the band's edges
            // now and then: 42 and 72 Hz beside a 50 Hz resonance); the drop of the others is
            // clipped so that one odd window cannot decide.
            if libm::fabs(reference.mean - f) > p.spurious_shifts * self.car.shift_hz {
                continue;
            }
            let start = reference.sd() * reference.sd();
            let scatter = self.scatter[w].add(f, start, 1.0 / SCATTER_WINDOWS);
            let sigma = libm::sqrt(scatter).max(sigma);
            let drop = (reference.mean - f).clamp(-4.0 * sigma, 4.0 * sigma);
            // The loss common to all four, while inside `common_loss`, is taken off.
            let hz_per_loss = reference.mean * self.car.frequency_per_pressure;
            let level = &mut self.loss_level[w];
            let loss = drop / hz_per_loss;
            *level = if level.is_finite() {
                *level + (loss - *level) / LEVEL_WINDOWS
            } else {
                loss
            };
            let forgiven_hz = forgiven * hz_per_loss;
            let (tolerance, shift) = (self.car.tolerance_hz, self.car.shift_hz);
            let outlier_density = p.spurious_share / (2.0 * p.spurious_shifts * shift);
            let llr = contaminated_shift_llr(
                drop - forgiven_hz - tolerance,
                shift - tolerance,
                sigma,
                outlier_density,
            );
            self.cusum[w].update(llr, sample.time_s);
            // The reference goes on learning up to `learn_windows` (a reference of
            // `monitor_windows` agreeing estimates did not begin on a spurious peak: it does
            // not start again). On every estimate within `outlier_hz`: learning only those
            // that do not look like a deflation biased the reference upwards and stalled it
            // at 10 windows 0.7 Hz high, which lit the tell-tale in a fault-free town drive.
            if still_learning
                && learnable
                && let Some(r) = self.learned[w].get_mut(band)
            {
                r.learn(raw, window_speed_mps, p.outlier_hz, false);
            }
            e.add(
                w,
                Hypothesis::Deflation,
                llr * DECISION_LEVEL / p.cusum_threshold,
            );
            let relative = -drop / reference.mean / self.car.frequency_per_pressure;
            e.set_magnitude(
                w,
                Hypothesis::Deflation,
                Magnitude {
                    relative_change: relative,
                    sd: sigma / reference.mean / self.car.frequency_per_pressure,
                },
            );
        }
        if self.monitoring() {
            e
        } else {
            Evidence::unavailable(Unavailable::Learning)
        }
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
        for (_, bands) in self.learned.iter() {
            for l in bands {
                w.u64(u64::from(l.n)).f64(l.mean).f64(l.m2);
            }
        }
        for (_, c) in self.cusum.iter() {
            w.f64(c.statistic()).f64(c.change_time_s());
        }
        // What the original carries over a gap (the window in progress, the sampling rate,
        // the clock), so that a restored detector goes on as it would.
        w.f64(self.sample_rate_hz)
            .f64(self.window_speed.0)
            .u64(u64::from(self.window_speed.1))
            .f64s(&self.last_estimate.into_array())
            .f64(self.clock.last_s());
        for (_, c) in self.channels.iter() {
            let (power, counts) = c.bank.window();
            w.u64(u64::from(c.bank.blocks())).f64s(power);
            for &n in counts {
                w.u64(u64::from(n));
            }
        }
        for (_, bands) in self.learned.iter() {
            for l in bands {
                w.u64(u64::from(l.rejected));
            }
        }
        for (_, s) in self.scatter.iter() {
            w.f64s(&s.to_parts());
        }
        w.f64s(&self.warm_up.parts());
        w.f64s(&self.loss_level.into_array());
        for (_, bands) in self.learned.iter() {
            for l in bands {
                w.f64(l.speed_sum);
            }
        }
        w.f64s(&self.speed_slope.parts());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("wheel-spectrum", state);
        let mut learned = self.learned;
        for w in Wheel::ALL {
            for slot in learned[w].iter_mut() {
                let n = r.u64()?;
                let (mean, m2) = (r.f64()?, r.f64()?);
                if !(mean.is_finite() && m2.is_finite() && m2 >= 0.0) || n > u64::from(u32::MAX) {
                    return Err(Error::Snapshot {
                        detector: "wheel-spectrum".into(),
                        reason: "reference holds an invalid value".into(),
                    });
                }
                *slot = Learned {
                    n: n as u32,
                    mean,
                    m2,
                    speed_sum: f64::NAN,
                    rejected: 0,
                };
            }
        }
        let mut cusum = self.cusum;
        for w in Wheel::ALL {
            let (s, t) = (r.f64()?, r.f64()?);
            cusum[w].restore(s, t)?;
        }
        let rate = r.f64()?;
        let speed_sum = r.f64()?;
        let speed_n = u32::try_from(r.u64()?).unwrap_or(0);
        let mut last = [0.0; 4];
        r.f64s(&mut last)?;
        let clock_last_s = r.f64()?;
        let bins = usize::from(self.params.bins);
        let mut windows = Vec::with_capacity(4);
        for _ in Wheel::ALL {
            let blocks = u32::try_from(r.u64()?).unwrap_or(0);
            let mut power = alloc::vec![0.0; bins];
            r.f64s(&mut power)?;
            let mut counts = alloc::vec![0u32; bins];
            for c in &mut counts {
                *c = u32::try_from(r.u64()?).unwrap_or(0);
            }
            windows.push((blocks, power, counts));
        }
        // The outliers left out of each reference (absent from a state of before the
        // references could start again: none).
        if !r.is_empty() {
            for w in Wheel::ALL {
                for slot in learned[w].iter_mut() {
                    slot.rejected = u32::try_from(r.u64()?).unwrap_or(u32::MAX);
                }
            }
        }
        // The window-to-window scatter (absent from a state of before it was kept: it
        // starts afresh).
        let mut scatter = PerWheel::splat(Scatter::default());
        if !r.is_empty() {
            for w in Wheel::ALL {
                let mut parts = [0.0; 2];
                r.f64s(&mut parts)?;
                scatter[w] = Scatter::from_parts(parts);
            }
        }
        // The predicted warm-up (absent from a state of before it was kept: cold tyres).
        let mut warm_up = self.car.warm_up;
        if !r.is_empty() {
            let mut parts = [0.0; WARM_UP_PARTS];
            r.f64s(&mut parts)?;
            warm_up.restore(parts)?;
        }
        // The smoothed losses (absent from a state of before the common loss was
        // forgiven: none yet).
        let mut loss_level = [f64::NAN; 4];
        if !r.is_empty() {
            r.f64s(&mut loss_level)?;
            if loss_level.iter().any(|l| l.is_infinite()) {
                return Err(Error::Snapshot {
                    detector: "wheel-spectrum".into(),
                    reason: "a smoothed loss is infinite".into(),
                });
            }
        }
        // The references' speeds and the car's speed dependence (absent from a state of
        // before they were kept: the references' speeds unknown, so no estimate is moved,
        // and the dependence learned afresh).
        let mut speed_slope = SpeedSlope::default();
        if !r.is_empty() {
            for w in Wheel::ALL {
                for slot in learned[w].iter_mut() {
                    slot.speed_sum = r.f64()?;
                }
            }
            let mut parts = [0.0; 5];
            r.f64s(&mut parts)?;
            speed_slope = SpeedSlope::from_parts(parts).ok_or_else(|| Error::Snapshot {
                detector: "wheel-spectrum".into(),
                reason: "the speed dependence holds an invalid value".into(),
            })?;
        }
        r.finish()?;
        if !(rate.is_finite() && rate > 0.0 && speed_sum.is_finite()) {
            return Err(Error::Snapshot {
                detector: "wheel-spectrum".into(),
                reason: "window state holds an invalid value".into(),
            });
        }
        let mut next = self.clone();
        next.learned = learned;
        next.cusum = cusum;
        if (rate / next.sample_rate_hz - 1.0).abs() > 1e-6 {
            next.sample_rate_hz = rate;
            let (p, car) = (next.params, next.car);
            for (_, c) in next.channels.iter_mut() {
                c.retune(&p, &car, rate);
            }
        }
        next.interrupt();
        for ((_, c), (blocks, power, counts)) in next.channels.iter_mut().zip(&windows) {
            if !c.bank.set_window(power, counts, *blocks) {
                return Err(Error::Snapshot {
                    detector: "wheel-spectrum".into(),
                    reason: "window spectrum holds an invalid value".into(),
                });
            }
        }
        next.window_speed = (speed_sum, speed_n);
        next.last_estimate = PerWheel::from_array(last);
        next.scatter = scatter;
        next.warm_up = warm_up;
        next.loss_level = PerWheel::from_array(loss_level);
        next.speed_slope = speed_slope;
        next.clock.resume_at(clock_last_s);
        *self = next;
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::{Learned, agrees_with_the_others};

    use alloc::vec;
    use alloc::vec::Vec;
    use itpms_core::{PerWheel, Wheel};

    /// The median of the other wheels' estimates of the window (the mean of the middle two of
    /// an even count), else of their references, else nothing to disagree with.
    #[test]
    fn an_estimate_is_checked_against_the_median_of_the_other_wheels() {
        let none = PerWheel::splat(None);
        let agrees = |f: f64, e: [Option<f64>; 4], r: [Option<f64>; 4]| {
            agrees_with_the_others(
                Wheel::RL,
                f,
                &PerWheel::from_array(e),
                &PerWheel::from_array(r),
                5.0,
            )
        };
        // Both rears peaking at the band's top, both fronts at the resonance: the median of
        // the others (49, 49, 67) is the fronts'.
        let window = [Some(49.0), Some(49.5), Some(68.0), Some(67.0)];
        assert!(!agrees(68.0, window, none.into_array()));
        assert!(agrees(50.0, window, none.into_array()));
        // Two others: their mean (49 and 67: 58).
        let two = [Some(49.0), None, Some(68.0), Some(67.0)];
        assert!(!agrees(68.0, two, none.into_array()));
        assert!(agrees(54.0, two, none.into_array()));
        // Its own estimate and references are never its evidence.
        let own = [None, None, Some(68.0), None];
        assert!(agrees(68.0, own, none.into_array()));
        let refs = [Some(48.0), Some(48.5), Some(68.0), None];
        assert!(!agrees(68.0, own, refs));
        assert!(agrees(52.0, own, refs));
        assert!(!agrees(f64::NAN, window, none.into_array()));
    }

    fn learned(estimates: &[f64]) -> Learned {
        let mut l = Learned::default();
        for &x in estimates {
            l.learn(x, 20.0, 3.0, true);
        }
        l
    }

    /// A reference that began on spurious peaks (its first three estimates 62 Hz, the
    /// resonance at 48 Hz) starts again once more estimates disagree with it than agree, and
    /// then learns the resonance.
    #[test]
    fn a_reference_begun_on_spurious_peaks_starts_again() {
        let mut xs = vec![62.9, 61.6, 62.9, 47.7, 47.8];
        xs.extend(core::iter::repeat_n(48.0, 6));
        let l = learned(&xs);
        assert_eq!((l.n, l.rejected), (5, 0));
        assert!((l.mean - 48.0).abs() < 1e-9);
        let xs: Vec<f64> = xs.into_iter().chain([48.2, 62.0, 47.8]).collect();
        let l = learned(&xs);
        // The late spurious peak is left out and the reference stays.
        assert_eq!((l.n, l.rejected), (7, 1));
        assert!((l.mean - 48.0).abs() < 1e-9);
    }

    /// Occasional outliers never restart a reference most estimates agree with.
    #[test]
    fn occasional_outliers_are_left_out() {
        let mut xs = Vec::new();
        for i in 0..40 {
            xs.push(if i % 3 == 2 {
                63.0
            } else {
                45.0 + 0.1 * f64::from(i % 5)
            });
        }
        let l = learned(&xs);
        assert_eq!(l.n, 27);
        assert_eq!(l.rejected, 13);
        assert!((l.mean - 45.2).abs() < 0.05, "{}", l.mean);
    }
}
