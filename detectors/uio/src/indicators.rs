//! The three tests' indicators of one window of the reconstructed road, each a ratio of
//! quadratic forms of the road estimate, so that the road's roughness and the speed drop
//! out.
//!
//! The observer inverts the nominal corner. When the tyre softens, `kt` in the inversion is
//! too high and the reconstruction gains `F (1/kt_true - 1/kt)`-shaped content: the tyre
//! force `F`, which resonates at the (now lower) wheel hop. A real road has nothing special
//! there (an ISO 8608 road's velocity spectrum is flat), so:
//!
//! 1. *parameter estimate on the reconstructed input*: the least-squares coefficient of the
//!    tyre force in the wheel-hop band of the road estimate, times the nominal `kt`, a
//!    tyre-compliance estimate relative to the nominal (falls as the tyre softens);
//! 2. *variance of the input estimate*: the road-velocity variance in the wheel-hop band
//!    over that in a reference band below it (falls);
//! 3. *phase portrait*: the mean angular rate of the wheel-hop band's phase portrait
//!    `(u, u')`, `sqrt(var u' / var u)` (falls with the wheel hop).

use itpms_core::dsp::BandPass;
use serde::{Deserialize, Serialize};

/// Bands of the indicators.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Bands {
    /// Wheel-hop band, Hz (spans a sound and a soft tyre's wheel hop).
    pub hop_hz: [f64; 2],
    /// Reference band of the road-velocity variance, Hz (below the wheel hop, above the
    /// body mode).
    pub reference_hz: [f64; 2],
}

impl Default for Bands {
    fn default() -> Self {
        Bands {
            hop_hz: [7.0, 15.0],
            reference_hz: [2.0, 5.0],
        }
    }
}

/// One window's indicators.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WindowIndicators {
    /// Test 1: tyre compliance in the reconstruction relative to the nominal (falls).
    pub compliance: f64,
    /// Test 2: natural log of the wheel-hop over the reference band's road-velocity
    /// variance (falls).
    pub band_ratio_ln: f64,
    /// Test 3: the wheel-hop band's phase-portrait rate, Hz (falls).
    pub portrait_hz: f64,
    /// RMS of the reconstructed road velocity in the wheel-hop band, m/s.
    pub hop_velocity_rms_mps: f64,
}

/// Accumulates a window's sums from the observer's output, sample by sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IndicatorWindow {
    bands: Bands,
    kt_nominal: f64,
    fs: f64,
    road_hop: BandPass,
    force_hop: BandPass,
    velocity_hop: BandPass,
    velocity_ref: BandPass,
    previous_road: f64,
    previous_hop: f64,
    /// Samples to skip after a restart while the filters settle.
    settle: u32,
    sums: [f64; 6],
    samples: u64,
}

impl IndicatorWindow {
    /// A window for `bands` at `fs` Hz; `kt_nominal` is the observer's tyre stiffness.
    pub fn new(bands: Bands, kt_nominal: f64, fs: f64) -> Self {
        let mut w = IndicatorWindow {
            bands,
            kt_nominal,
            fs,
            road_hop: BandPass::new(bands.hop_hz, fs),
            force_hop: BandPass::new(bands.hop_hz, fs),
            velocity_hop: BandPass::new(bands.hop_hz, fs),
            velocity_ref: BandPass::new(bands.reference_hz, fs),
            previous_road: f64::NAN,
            previous_hop: f64::NAN,
            settle: 0,
            sums: [0.0; 6],
            samples: 0,
        };
        w.restart();
        w
    }

    /// The sampling rate, Hz.
    pub fn sample_rate_hz(&self) -> f64 {
        self.fs
    }

    /// Restarts the filters (after a gap); the window's sums are kept.
    pub fn restart(&mut self) {
        for f in [
            &mut self.road_hop,
            &mut self.force_hop,
            &mut self.velocity_hop,
            &mut self.velocity_ref,
        ] {
            f.clear();
        }
        self.previous_road = f64::NAN;
        self.previous_hop = f64::NAN;
        // Two periods of the lowest band edge.
        self.settle = libm::ceil(2.0 * self.fs / self.bands.reference_hz[0]).min(1e6) as u32;
    }

    /// Adds one sample of the reconstructed road (m) and tyre force (N).
    pub fn push(&mut self, road_m: f64, tyre_force_n: f64) {
        if !(road_m.is_finite() && tyre_force_n.is_finite()) {
            self.restart();
            return;
        }
        let v = (road_m - self.previous_road) * self.fs;
        self.previous_road = road_m;
        if !v.is_finite() {
            return;
        }
        let u = self.road_hop.step(road_m);
        let f = self.force_hop.step(tyre_force_n / self.kt_nominal);
        let vh = self.velocity_hop.step(v);
        let vr = self.velocity_ref.step(v);
        let du = (u - self.previous_hop) * self.fs;
        self.previous_hop = u;
        if self.settle > 0 {
            self.settle -= 1;
            return;
        }
        let terms = [u * f, f * f, vh * vh, vr * vr, du * du, u * u];
        for (s, t) in self.sums.iter_mut().zip(terms) {
            *s += t;
        }
        self.samples += 1;
    }

    /// Samples summed in the window.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// The window's indicators (`None` for an empty or degenerate window); starts a new
    /// window.
    pub fn finish(&mut self) -> Option<WindowIndicators> {
        let [uf, ff, vh, vr, du, uu] = self.sums;
        let n = self.samples;
        self.sums = [0.0; 6];
        self.samples = 0;
        if n == 0 || !(ff > 0.0 && vr > 0.0 && uu > 0.0) {
            return None;
        }
        let out = WindowIndicators {
            compliance: uf / ff,
            band_ratio_ln: libm::log(vh / vr),
            portrait_hz: libm::sqrt(du / uu) / (2.0 * core::f64::consts::PI),
            hop_velocity_rms_mps: libm::sqrt(vh / n as f64),
        };
        [
            out.compliance,
            out.band_ratio_ln,
            out.portrait_hz,
            out.hop_velocity_rms_mps,
        ]
        .iter()
        .all(|x| x.is_finite())
        .then_some(out)
    }
}
