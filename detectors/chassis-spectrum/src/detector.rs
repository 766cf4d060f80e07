//! The chassis-acceleration spectrum detector: per corner, the wheel-hop band of the chassis
//! vertical acceleration, normalised for road roughness, against the spectrum learned after
//! a reset.

use alloc::vec;
use alloc::vec::Vec;

use itpms_core::{
    ContextQuantity, CornerData, CornerFeed, Detector, Direction, Error, Evidence, FeedParams,
    GoertzelBank, Hypothesis, Magnitude, OperatingZone, PerWheel, SHIFT_TEST_PARTS, ShiftParams,
    ShiftTest, StateReader, StateWriter, Trapezoid, VehicleContext, VehicleSample, Wheel, WheelSet,
    after_block, between_blocks,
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
    /// Suspension over tyre vertical stiffness `ks / kt` of the car, to turn a wheel-hop
    /// frequency change into a tyre-stiffness change (`f^2 ~ ks + kt`).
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

    /// Checks the parameters and builds the detector.
    pub fn build(self) -> Result<ChassisSpectrum, Error> {
        ChassisSpectrum::with_params(self)
    }

    /// The tyre-stiffness change that moves the wheel hop by the relative change `df`:
    /// `(1 + df)^2 (1 + q) - q - 1`, `q = ks / kt`.
    pub fn stiffness_change(&self, df: f64) -> f64 {
        let q = self.spring_to_tyre_stiffness;
        (1.0 + df) * (1.0 + df) * (1.0 + q) - q - 1.0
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

/// One corner: its filter bank, the learned normalised spectrum and the centroid test.
#[derive(Clone, Debug, PartialEq)]
struct Corner {
    bank: GoertzelBank,
    sample_rate_hz: f64,
    scratch: Vec<f64>,
    /// Sum of the learning windows' normalised spectra, and their count.
    baseline: Vec<f64>,
    baseline_windows: u32,
    test: ShiftTest,
    last: Option<WindowStats>,
}

/// The chassis-acceleration spectrum detector (thesis 3.1.1): a soft tyre lowers the
/// wheel-hop resonance, which the chassis feels at each corner.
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
/// use itpms_chassis_spectrum::ChassisSpectrum;
/// use itpms_core::{Detector, VehicleContext, VehicleSample};
/// let mut d = ChassisSpectrum::new()?;
/// // A car without chassis accelerometers: unavailable, with the reason.
/// let e = d.update(&VehicleSample { time_s: 1.0, ..Default::default() }, &VehicleContext::default());
/// assert!(!e.is_available() && e.is_neutral());
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Debug)]
pub struct ChassisSpectrum {
    params: ChassisSpectrumParams,
    zone: OperatingZone,
    feed: CornerFeed,
    fresh: Corner,
    corners: PerWheel<Corner>,
}

/// The sampling rate the banks are built for until the data say otherwise, Hz.
const DEFAULT_RATE_HZ: f64 = 500.0;

impl ChassisSpectrum {
    /// The detector with default parameters.
    pub fn new() -> Result<Self, Error> {
        Self::with_params(ChassisSpectrumParams::default())
    }

    /// The detector with `params`.
    pub fn with_params(params: ChassisSpectrumParams) -> Result<Self, Error> {
        params.check()?;
        let feed = CornerFeed::chassis_only(params.feed)?;
        let v = params.feed.min_speed_mps;
        let zone = OperatingZone::new()
            .with_range(ContextQuantity::SpeedMps, Trapezoid::at_least(v * 0.8, v)?)
            .requiring(feed.required());
        let bins = usize::from(params.bins);
        let fresh = Corner {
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
            test: ShiftTest::new(params.test())?,
            last: None,
        };
        Ok(ChassisSpectrum {
            params,
            zone,
            feed,
            corners: PerWheel::from_fn(|_| fresh.clone()),
            fresh,
        })
    }

    /// The parameters.
    pub fn params(&self) -> &ChassisSpectrumParams {
        &self.params
    }

    /// Whether every corner has learned its spectrum.
    pub fn learned(&self) -> bool {
        self.corners.iter().all(|(_, c)| c.test.learned())
    }

    /// The corners whose tyre test has decided.
    pub fn alarm(&self) -> WheelSet {
        Wheel::ALL
            .into_iter()
            .filter(|&w| self.corners[w].test.alarm())
            .fold(WheelSet::EMPTY, WheelSet::with)
    }

    /// Each corner's last tested window (`None` before one).
    pub fn last_windows(&self) -> PerWheel<Option<WindowStats>> {
        PerWheel::from_fn(|w| self.corners[w].last)
    }

    /// Each corner's learned band centroid, Hz (NaN before learning began).
    pub fn learned_centroid_hz(&self) -> PerWheel<f64> {
        PerWheel::from_fn(|w| libm::exp(self.corners[w].test.learned_mean()))
    }

    /// Each corner's last relative change of the band centroid since learning.
    pub fn centroid_changes(&self) -> PerWheel<f64> {
        PerWheel::from_fn(|w| libm::expm1(self.corners[w].test.last_change()))
    }

    fn feed_corner(corner: &mut Corner, params: &ChassisSpectrumParams, data: &CornerData<'_>) {
        let rate = 1.0 / data.period_s;
        if libm::fabs(rate / corner.sample_rate_hz - 1.0) > 1e-6 {
            corner.sample_rate_hz = rate;
            corner.bank.retune(rate, frame_len(params.frame_s, rate));
        }
        if data.restart || !data.valid {
            corner.bank.abandon_block();
        }
        if data.valid {
            for &y in data.y {
                corner.bank.push(y);
            }
        }
    }

    /// Closes a window of `corner`: its statistics, and the test's increment once learned.
    fn close_window(
        corner: &mut Corner,
        params: &ChassisSpectrumParams,
        time_s: f64,
    ) -> Option<(WindowStats, Option<f64>)> {
        let frames = corner.bank.take_mean_power(&mut corner.scratch);
        if frames < u32::from(params.min_frames) {
            return None;
        }
        // Mean power per bin -> variance per bin: white noise of variance s^2 gives s^2 in
        // each bin (3 N / 8 is the Hann window's power gain); a bin spans 2 df / fs of it.
        let n = f64::from(corner.bank.block_len());
        let to_variance = 8.0 / (3.0 * n) * 2.0 * params.bin_hz / corner.sample_rate_hz;
        let (mut total, mut moment) = (0.0, 0.0);
        for (k, p) in corner.scratch.iter().enumerate() {
            if !p.is_finite() {
                return None;
            }
            total += p;
            moment += p * corner.bank.bin_hz(k);
        }
        let band_rms = libm::sqrt(total * to_variance);
        if !(band_rms >= params.min_band_rms_mps2 && total > 0.0) {
            return None;
        }
        let centroid = moment / total;
        for p in corner.scratch.iter_mut() {
            *p /= total;
        }
        let learning = !corner.test.learned();
        let distance = if learning {
            f64::NAN
        } else {
            let scale = 1.0 / f64::from(corner.baseline_windows.max(1));
            corner
                .scratch
                .iter()
                .zip(&corner.baseline)
                .map(|(p, b)| (p - b * scale) * (p - b * scale))
                .sum()
        };
        let llr = corner.test.add(libm::log(centroid), time_s);
        if learning {
            for (b, p) in corner.baseline.iter_mut().zip(&corner.scratch) {
                *b += p;
            }
            corner.baseline_windows += 1;
        }
        let stats = WindowStats {
            band_rms_mps2: band_rms,
            centroid_hz: centroid,
            distance,
        };
        corner.last = Some(stats);
        Some((stats, llr))
    }
}

fn frame_len(frame_s: f64, rate_hz: f64) -> u32 {
    libm::round(frame_s * rate_hz).clamp(1.0, 1e6) as u32
}

impl Detector for ChassisSpectrum {
    fn name(&self) -> &str {
        "chassis-spectrum"
    }

    fn version(&self) -> u32 {
        1
    }

    fn zone(&self) -> &OperatingZone {
        &self.zone
    }

    fn update(&mut self, sample: &VehicleSample<'_>, _context: &VehicleContext) -> Evidence {
        let (corners, params) = (&mut self.corners, &self.params);
        let closed = match self.feed.feed(sample, |data| {
            Self::feed_corner(&mut corners[data.wheel], params, &data);
        }) {
            Ok(closed) => closed,
            Err(reason) => return Evidence::unavailable(reason),
        };
        let learning = !self.learned();
        if !closed {
            return between_blocks(learning);
        }
        let mut e = Evidence::available(1.0);
        let mut tested = false;
        let scale = itpms_core::DECISION_LEVEL / self.params.cusum_threshold;
        for w in Wheel::ALL {
            let corner = &mut self.corners[w];
            let Some((_, llr)) = Self::close_window(corner, &self.params, sample.time_s) else {
                continue;
            };
            tested = true;
            if let Some(llr) = llr {
                e.add(w, Hypothesis::Deflation, llr * scale);
                let df = libm::expm1(corner.test.last_change());
                let sd = corner.test.learned_sd();
                let slope = 2.0 * (1.0 + self.params.spring_to_tyre_stiffness);
                e.set_magnitude(
                    w,
                    Hypothesis::Deflation,
                    Magnitude {
                        relative_change: self.params.stiffness_change(df),
                        sd: slope * sd,
                    },
                );
            }
        }
        after_block(e, learning, tested)
    }

    fn reset(&mut self) {
        self.corners = PerWheel::from_fn(|_| self.fresh.clone());
        self.feed.reset();
    }

    fn snapshot(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out);
        for wheel in Wheel::ALL {
            let c = &self.corners[wheel];
            w.f64s(&c.test.to_parts());
            w.u64(u64::from(c.baseline_windows));
            w.f64s(&c.baseline);
        }
        w.f64(self.feed.last_time_s());
    }

    fn restore(&mut self, state: &[u8]) -> Result<(), Error> {
        let mut r = StateReader::new("chassis-spectrum", state);
        let mut next = self.clone();
        for wheel in Wheel::ALL {
            let c = &mut next.corners[wheel];
            let mut parts = [0.0; SHIFT_TEST_PARTS];
            r.f64s(&mut parts)?;
            c.test.restore(&parts)?;
            c.baseline_windows = u32::try_from(r.u64()?).unwrap_or(u32::MAX);
            r.f64s(&mut c.baseline)?;
            if c.baseline.iter().any(|b| !(b.is_finite() && *b >= 0.0)) {
                return Err(Error::InvalidParameter {
                    name: "chassis-spectrum baseline",
                    value: f64::NAN,
                    reason: "must be finite and not negative",
                });
            }
            c.bank.clear_window();
            c.bank.abandon_block();
            c.last = None;
        }
        let last = r.f64()?;
        r.finish()?;
        next.feed.resume_at(last);
        *self = next;
        Ok(())
    }
}
