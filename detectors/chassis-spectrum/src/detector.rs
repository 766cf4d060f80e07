//! The chassis-acceleration spectrum detector: per corner, the wheel-hop band of the chassis
//! vertical acceleration, normalised for road roughness, against the spectrum learned after
//! a reset.

use alloc::vec;
use alloc::vec::Vec;

use itpms_core::decision::{Direction, ShiftParams};
use itpms_core::dsp::GoertzelBank;
use itpms_core::frames::{
    CornerData, CornerIndicators, FeedParams, IndicatorDetector, IndicatorTests,
};
use itpms_core::{
    Axle, Error, Magnitude, PerWheel, StateReader, StateWriter, VehicleDescription, VehicleSample,
};
use serde::{Deserialize, Serialize};

/// Parameters of [`ChassisSpectrum`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ChassisSpectrumParams {
    /// Which data are used; `block_s` is the length of a spectrum window of valid driving.
    pub feed: FeedParams,
    /// Lowest bin, Hz (above the body mode).
    pub band_low_hz: f64,
    /// Bin spacing, Hz.
    pub bin_hz: f64,
    /// Number of bins (the band spans the wheel hop of a sound and of a soft tyre).
    pub bins: u16,
    /// Length of each Hann-windowed frame of the spectrum, s (its resolution is about
    /// `1 / frame_s`).
    pub frame_s: f64,
    /// Fewest frames a window needs to be tested.
    pub min_frames: u16,
    /// Least RMS of the chassis acceleration in the band for a window to be tested, m/s^2
    /// (a smoother road leaves the band to the sensor's noise).
    pub min_band_rms_mps2: f64,
    /// Windows ignored after a reset.
    pub settle_windows: u32,
    /// Windows learned after those before testing.
    pub learn_windows: u32,
    /// Relative fall of the band centroid still taken as nominal.
    pub tolerance: f64,
    /// Relative fall of the band centroid the tyre test is designed for.
    pub shift: f64,
    /// Least standard deviation of a window's centroid (relative).
    pub sd_floor: f64,
    /// A window farther than this many design shifts counts at this distance.
    pub clip_shifts: f64,
    /// CUSUM threshold of the detector's own decision.
    pub cusum_threshold: f64,
    /// Suspension over tyre vertical stiffness `ks / kt` of the corner, to turn a wheel-hop
    /// frequency change into a tyre-stiffness change (`f^2 ~ ks + kt`): the car's, from the
    /// vehicle description ([`build_for`](Self::build_for) sets it per axle; not read from
    /// configuration).
    #[serde(skip)]
    pub spring_to_tyre_stiffness: f64,
}

impl Default for ChassisSpectrumParams {
    fn default() -> Self {
        ChassisSpectrumParams {
            feed: FeedParams {
                block_s: 10.0,
                ..FeedParams::default()
            },
            band_low_hz: 5.0,
            bin_hz: 0.5,
            bins: 26,
            frame_s: 1.0,
            min_frames: 5,
            min_band_rms_mps2: 0.1,
            settle_windows: 1,
            learn_windows: 30,
            // Tyre warm-up stiffens by about 3 %: the wheel hop rises 1.4 %.
            tolerance: 0.02,
            // -13 % tyre stiffness.
            shift: 0.06,
            sd_floor: 0.003,
            clip_shifts: 3.0,
            cusum_threshold: 25.0,
            spring_to_tyre_stiffness: 15_000.0 / 200_000.0,
        }
    }
}

impl ChassisSpectrumParams {
    /// Checks the parameters, naming the field in the error.
    pub fn check(&self) -> Result<(), Error> {
        self.feed.check()?;
        Error::check_range("band_low_hz", self.band_low_hz, 0.5, 200.0)?;
        Error::check_range("bin_hz", self.bin_hz, 0.05, 10.0)?;
        Error::check_range("bins", f64::from(self.bins), 3.0, 512.0)?;
        Error::check_range("frame_s", self.frame_s, 0.1, 10.0)?;
        Error::check_range("min_frames", f64::from(self.min_frames), 1.0, 1e4)?;
        Error::check_range("min_band_rms_mps2", self.min_band_rms_mps2, 0.0, 100.0)?;
        Error::check_range("tolerance", self.tolerance, 0.0, 0.5)?;
        Error::check_range("shift", self.shift, self.tolerance + 1e-6, 0.9)?;
        Error::check_range(
            "spring_to_tyre_stiffness",
            self.spring_to_tyre_stiffness,
            0.0,
            10.0,
        )?;
        if self.feed.block_s < self.frame_s * f64::from(self.min_frames) {
            return Err(Error::InvalidParameter {
                name: "feed.block_s",
                value: self.feed.block_s,
                reason: "must hold at least min_frames frames",
            });
        }
        self.test().check()
    }

    /// The centroid test's settings (on the natural log of the centroid).
    pub fn test(&self) -> ShiftParams {
        ShiftParams {
            settle_blocks: self.settle_windows,
            learn_blocks: self.learn_windows,
            tolerance: libm::log(1.0 / (1.0 - self.tolerance.clamp(0.0, 0.9))),
            shift: libm::log(1.0 / (1.0 - self.shift.clamp(0.0, 0.9))),
            sd_floor: self.sd_floor,
            clip_shifts: self.clip_shifts,
            cusum_threshold: self.cusum_threshold,
            direction: Direction::Fall,
        }
    }

    /// Checks the parameters and builds the detector for the default vehicle.
    pub fn build(self) -> Result<ChassisSpectrum, Error> {
        self.build_for(&VehicleDescription::default())
    }

    /// Checks the parameters and builds the detector for `vehicle`.
    pub fn build_for(self, vehicle: &VehicleDescription) -> Result<ChassisSpectrum, Error> {
        vehicle.check()?;
        self.check()?;
        let corner = |axle| {
            let c = vehicle.corner(axle);
            ChassisCorner::new(&ChassisSpectrumParams {
                spring_to_tyre_stiffness: c.ks_n_per_m / c.kt_n_per_m,
                ..self
            })
        };
        let (front, rear) = (corner(Axle::Front), corner(Axle::Rear));
        IndicatorDetector::new(
            "chassis-spectrum",
            PerWheel::from_fn(|w| match w.axle() {
                Axle::Front => front.clone(),
                Axle::Rear => rear.clone(),
            }),
            self.feed,
            vehicle.nominal_rolling_radius_m(),
            IndicatorTests {
                tests: [self.test()],
                votes: 1,
            },
        )
    }

    /// The tyre-stiffness change that moves the wheel hop by the relative change `df`:
    /// `(1 + df)^2 (1 + q) - q - 1`, `q = ks / kt`.
    pub fn stiffness_change(&self, df: f64) -> f64 {
        itpms_core::model::tyre_stiffness_change(1.0 + df, self.spring_to_tyre_stiffness)
    }
}

/// What one window of a corner gave.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowStats {
    /// RMS of the chassis acceleration in the band, m/s^2.
    pub band_rms_mps2: f64,
    /// The power-weighted mean frequency of the band, Hz.
    pub centroid_hz: f64,
    /// Thesis eq 3.2 summed over the band: the squared bin-wise difference of the window's
    /// normalised spectrum and the learned one (NaN while learning).
    pub distance: f64,
}

/// The sampling rate the banks are built for until the data say otherwise, Hz.
const DEFAULT_RATE_HZ: f64 = 500.0;

/// The chassis-acceleration spectrum detector (thesis 3.1.1): a soft tyre lowers the
/// wheel-hop resonance, which the chassis feels at each corner; built by
/// [`ChassisSpectrumParams::build`].
///
/// Per corner, the high-rate chassis vertical acceleration passes a Goertzel filter bank on
/// the wheel-hop band (5-18 Hz by default, 0.5 Hz bins, 1 s Hann frames; constant memory, no
/// FFT, nothing allocated after construction). The frames of each window of valid driving
/// (10 s) are averaged and normalised to unit band power: an ISO 8608 road excites the
/// band with a flat velocity spectrum whose level grows with roughness and speed, so the
/// normalised shape is the corner's, not the road's. The shape is compared with the one
/// learned after a reset by the thesis's bin-wise squared difference (eq 3.2, reported) and
/// by its power-weighted mean frequency, the band centroid, whose fall is the tyre test:
/// the wheel hop `sqrt((ks + kt) / mus)` falls about 15 % when `kt` falls 30 %, while added
/// load barely moves it (it moves the body mode, below the band). Windows whose band RMS is
/// below `min_band_rms_mps2` (a smooth road, the sensor's noise) are not tested.
///
/// ```
/// use itpms_chassis_spectrum::ChassisSpectrumParams;
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// let mut d = ChassisSpectrumParams::default().build()?;
/// // A car without chassis accelerometers: unavailable, with the reason.
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available() && e.is_neutral());
/// # Ok::<(), itpms_core::Error>(())
/// ```
pub type ChassisSpectrum = IndicatorDetector<ChassisCorner, 1>;

/// One corner of [`ChassisSpectrum`]: its filter bank and the learned normalised spectrum.
#[derive(Clone, Debug, PartialEq)]
pub struct ChassisCorner {
    params: ChassisSpectrumParams,
    bank: GoertzelBank,
    sample_rate_hz: f64,
    scratch: Vec<f64>,
    /// Sum of the learning windows' normalised spectra, and their count.
    baseline: Vec<f64>,
    baseline_windows: u32,
    last: Option<WindowStats>,
}

impl ChassisCorner {
    fn new(params: &ChassisSpectrumParams) -> Self {
        let bins = usize::from(params.bins);
        ChassisCorner {
            params: *params,
            bank: GoertzelBank::new(
                params.band_low_hz,
                params.bin_hz,
                bins,
                DEFAULT_RATE_HZ,
                frame_len(params.frame_s, DEFAULT_RATE_HZ),
            ),
            sample_rate_hz: DEFAULT_RATE_HZ,
            scratch: vec![0.0; bins],
            baseline: vec![0.0; bins],
            baseline_windows: 0,
            last: None,
        }
    }

    /// The last tested window (`None` before one).
    pub fn last(&self) -> Option<WindowStats> {
        self.last
    }
}

fn frame_len(frame_s: f64, rate_hz: f64) -> u32 {
    libm::round(frame_s * rate_hz).clamp(1.0, 1e6) as u32
}

impl CornerIndicators<1> for ChassisCorner {
    fn feed(&mut self, data: &CornerData<'_>, _sample: &VehicleSample<'_>) {
        let rate = 1.0 / data.period_s;
        if libm::fabs(rate / self.sample_rate_hz - 1.0) > 1e-6 && rate.is_finite() && rate > 0.0 {
            self.sample_rate_hz = rate;
            self.bank.retune(rate, frame_len(self.params.frame_s, rate));
        }
        if data.restart || !data.valid {
            self.bank.abandon_block();
        }
        if data.valid {
            for &y in data.y {
                self.bank.push(y);
            }
        }
    }

    fn finish(&mut self, learning: bool) -> Option<[f64; 1]> {
        let params = &self.params;
        let frames = self.bank.take_mean_power(&mut self.scratch);
        if frames < u32::from(params.min_frames) {
            return None;
        }
        // Mean power per bin -> variance per bin: white noise of variance s^2 gives s^2 in
        // each bin (3 N / 8 is the Hann window's power gain); a bin spans 2 df / fs of it.
        let n = f64::from(self.bank.block_len());
        let to_variance = 8.0 / (3.0 * n) * 2.0 * params.bin_hz / self.sample_rate_hz;
        let (mut total, mut moment) = (0.0, 0.0);
        for (k, p) in self.scratch.iter().enumerate() {
            if !p.is_finite() {
                return None;
            }
            total += p;
            moment += p * self.bank.bin_hz(k);
        }
        let band_rms = libm::sqrt(total * to_variance);
        if !(band_rms >= params.min_band_rms_mps2 && total > 0.0) {
            return None;
        }
        let centroid = moment / total;
        for p in self.scratch.iter_mut() {
            *p /= total;
        }
        let distance = if learning {
            for (b, p) in self.baseline.iter_mut().zip(&self.scratch) {
                *b += p;
            }
            self.baseline_windows += 1;
            f64::NAN
        } else {
            let scale = 1.0 / f64::from(self.baseline_windows.max(1));
            self.scratch
                .iter()
                .zip(&self.baseline)
                .map(|(p, b)| (p - b * scale) * (p - b * scale))
                .sum()
        };
        self.last = Some(WindowStats {
            band_rms_mps2: band_rms,
            centroid_hz: centroid,
            distance,
        });
        Some([libm::log(centroid)])
    }

    fn restart(&mut self) {
        self.bank.clear_window();
        self.bank.abandon_block();
        self.last = None;
    }

    /// From the centroid's change: the wheel hop `~ sqrt(ks + kt)`.
    fn magnitude(&self, changes: &[f64; 1], sds: &[f64; 1]) -> Option<Magnitude> {
        let df = libm::expm1(changes[0]);
        df.is_finite().then(|| Magnitude {
            relative_change: self.params.stiffness_change(df),
            sd: 2.0 * (1.0 + self.params.spring_to_tyre_stiffness) * sds[0],
        })
    }

    fn snapshot(&self, out: &mut StateWriter<'_>) {
        out.u64(u64::from(self.baseline_windows));
        out.f64s(&self.baseline);
    }

    fn restore(&mut self, state: &mut StateReader<'_>) -> Result<(), Error> {
        let windows = u32::try_from(state.u64()?).unwrap_or(u32::MAX);
        let mut baseline = self.baseline.clone();
        state.f64s(&mut baseline)?;
        if baseline.iter().any(|b| !(b.is_finite() && *b >= 0.0)) {
            return Err(Error::InvalidParameter {
                name: "chassis-spectrum baseline",
                value: f64::NAN,
                reason: "must be finite and not negative",
            });
        }
        self.baseline = baseline;
        self.baseline_windows = windows;
        Ok(())
    }
}
