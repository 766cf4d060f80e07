//! Sampling-rate reduction: a linear-phase FIR anti-alias low pass evaluated only at the
//! kept samples (polyphase decimation), in constant memory.

use core::f64::consts::PI;

/// Filter length (Hamming-windowed sinc: transition band about `3.3 fs / TAPS` wide,
/// stop band about 50 dB down).
const TAPS: usize = 32;

/// Lowers the sampling rate of a signal whose content of interest lies below
/// `passband_hz` by an integer factor: a 32-tap Hamming-windowed-sinc low pass cut at the
/// output's Nyquist frequency, computed only for every `factor`-th input sample.
///
/// The factor is the largest whose output rate leaves room for the filter's transition
/// band between the passband edge and the first frequency that folds onto the passband
/// (`fs_out - passband_hz`): `fs / factor >= 2 passband_hz + 3.3 fs / 32`. Then the passband
/// is flat within 0.1 dB and the folding band is at least 40 dB down. The factor is 1 (every
/// sample passes unfiltered) when the input rate leaves no such room.
///
/// ```
/// use itpms_core::dsp::Decimator;
/// let mut d = Decimator::new(68.0, 1000.0);
/// assert_eq!(d.factor(), 4);
/// assert_eq!(d.output_rate_hz(), 250.0);
/// let kept = (0..1000).filter_map(|i| d.push(f64::from(i % 7))).count();
/// assert_eq!(kept, 250);
/// assert_eq!(Decimator::new(68.0, 200.0).factor(), 1);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Decimator {
    taps: [f64; TAPS],
    /// The last `TAPS` inputs, written twice so that they always lie contiguous, oldest
    /// first, at `history[pos..pos + TAPS]`.
    history: [f64; 2 * TAPS],
    pos: usize,
    factor: u32,
    phase: u32,
    fs: f64,
}

impl Decimator {
    /// The decimator for content below `passband_hz` sampled at `fs` Hz.
    pub fn new(passband_hz: f64, fs: f64) -> Self {
        let room = fs / (2.0 * passband_hz + 3.3 * fs / TAPS as f64);
        let factor = if room.is_finite() && room >= 2.0 {
            libm::floor(room.min(1e6)) as u32
        } else {
            1
        };
        // Windowed sinc cut at the output Nyquist frequency, normalised to unit DC gain.
        let cut = 0.5 / f64::from(factor);
        let centre = (TAPS - 1) as f64 / 2.0;
        let mut taps = [0.0; TAPS];
        for (k, t) in taps.iter_mut().enumerate() {
            let x = k as f64 - centre;
            let sinc = libm::sin(2.0 * PI * cut * x) / (PI * x);
            let window = 0.54 - 0.46 * libm::cos(2.0 * PI * k as f64 / (TAPS - 1) as f64);
            *t = sinc * window;
        }
        let sum: f64 = taps.iter().sum();
        for t in &mut taps {
            *t /= sum;
        }
        Decimator {
            taps,
            history: [0.0; 2 * TAPS],
            pos: 0,
            factor,
            phase: 0,
            fs,
        }
    }

    /// Samples in per sample out.
    pub fn factor(&self) -> u32 {
        self.factor
    }

    /// The output sampling rate, Hz.
    pub fn output_rate_hz(&self) -> f64 {
        self.fs / f64::from(self.factor)
    }

    /// Feeds one input sample; every `factor`-th call returns the filtered output sample.
    #[inline]
    pub fn push(&mut self, x: f64) -> Option<f64> {
        if self.factor == 1 {
            return Some(x);
        }
        if let Some(slot) = self.history.get_mut(self.pos) {
            *slot = x;
        }
        if let Some(slot) = self.history.get_mut(self.pos + TAPS) {
            *slot = x;
        }
        self.pos = (self.pos + 1) % TAPS;
        self.phase += 1;
        if self.phase < self.factor {
            return None;
        }
        self.phase = 0;
        let window = self.history.get(self.pos..self.pos + TAPS)?;
        // Four partial sums: independent chains the processor overlaps.
        let (taps, _) = self.taps.as_chunks::<4>();
        let (window, _) = window.as_chunks::<4>();
        let mut acc = [0.0; 4];
        for (h, x) in taps.iter().zip(window) {
            acc[0] += h[0] * x[0];
            acc[1] += h[1] * x[1];
            acc[2] += h[2] * x[2];
            acc[3] += h[3] * x[3];
        }
        Some((acc[0] + acc[1]) + (acc[2] + acc[3]))
    }

    /// Clears the filter's history and restarts the output phase (after a gap).
    pub fn clear(&mut self) {
        self.history = [0.0; 2 * TAPS];
        self.pos = 0;
        self.phase = 0;
    }

    /// Power gain of the anti-alias filter at `f` Hz (1 when the factor is 1).
    pub fn power_gain(&self, f: f64) -> f64 {
        if self.factor == 1 {
            return 1.0;
        }
        let w = 2.0 * PI * f / self.fs;
        let (re, im) = self
            .taps
            .iter()
            .enumerate()
            .fold((0.0, 0.0), |(re, im), (k, h)| {
                let phase = w * k as f64;
                (re + h * libm::cos(phase), im - h * libm::sin(phase))
            });
        re * re + im * im
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn db(power: f64) -> f64 {
        10.0 * libm::log10(power)
    }

    #[test]
    fn passes_the_band_and_stops_what_folds_onto_it() {
        let d = Decimator::new(68.0, 1000.0);
        assert_eq!(d.factor(), 4);
        // Passband flat within 0.1 dB.
        for f in [0.0, 20.0, 45.0, 68.0] {
            assert!(
                db(d.power_gain(f)).abs() < 0.1,
                "{f} Hz: {} dB",
                db(d.power_gain(f))
            );
        }
        // What folds onto 0-68 Hz at 250 Hz: 182-318 Hz, 432-500 Hz; at least 40 dB down.
        let mut f = 182.0;
        while f <= 500.0 {
            if !(318.0..432.0).contains(&f) {
                assert!(
                    db(d.power_gain(f)) < -40.0,
                    "{f} Hz: {} dB",
                    db(d.power_gain(f))
                );
            }
            f += 0.5;
        }
    }

    #[test]
    fn a_tone_comes_out_as_the_gain_says() {
        for f in [45.0, 120.0, 200.0] {
            let mut d = Decimator::new(68.0, 1000.0);
            let (mut sum, mut n) = (0.0, 0);
            for i in 0..40_000 {
                let x = libm::sin(2.0 * PI * f * f64::from(i) / 1000.0);
                if let Some(y) = d.push(x)
                    && i > 100
                {
                    sum += y * y;
                    n += 1;
                }
            }
            let power = sum / f64::from(n) / 0.5;
            assert!(
                (power / d.power_gain(f) - 1.0).abs() < 0.02,
                "{f} Hz: {power}"
            );
        }
    }

    #[test]
    fn the_output_is_the_convolution_at_every_factor_th_sample() {
        let mut d = Decimator::new(68.0, 1000.0);
        let xs: [f64; 200] = core::array::from_fn(|i| libm::sin(i as f64 * 0.37) + (i % 5) as f64);
        let out: alloc::vec::Vec<f64> = xs.iter().filter_map(|&x| d.push(x)).collect();
        assert_eq!(out.len(), 50);
        // Output m is taken after input 4 m + 3: sum over k of h[k] x[4 m + 3 - (TAPS-1) + k].
        for (m, y) in out.iter().enumerate() {
            let last = 4 * m + 3;
            let direct: f64 = (0..TAPS)
                .filter_map(|k| {
                    let i = (last + k + 1).checked_sub(TAPS)?;
                    Some(d.taps[k] * xs[i])
                })
                .sum();
            assert!((y - direct).abs() < 1e-12, "{m}: {y} vs {direct}");
        }
        d.clear();
        assert_eq!(d, Decimator::new(68.0, 1000.0));
    }

    #[test]
    fn factors_follow_the_rate() {
        assert_eq!(Decimator::new(68.0, 500.0).factor(), 2);
        assert_eq!(Decimator::new(68.0, 2000.0).factor(), 5);
        assert_eq!(Decimator::new(f64::NAN, 500.0).factor(), 1);
        assert_eq!(Decimator::new(68.0, 0.0).factor(), 1);
        let mut one = Decimator::new(68.0, 150.0);
        assert_eq!(one.push(2.5), Some(2.5));
        assert_eq!(one.power_gain(50.0), 1.0);
    }
}
