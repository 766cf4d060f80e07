//! Second-order filter sections (Butterworth high- and low-pass biquads).

use core::f64::consts::PI;

/// A biquad section in direct form II transposed.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Biquad {
    b: [f64; 3],
    a: [f64; 2],
    z: [f64; 2],
}

impl Biquad {
    /// Second-order Butterworth high-pass at `fc` Hz for sampling rate `fs` (bilinear
    /// transform with pre-warping).
    pub fn high_pass(fc: f64, fs: f64) -> Self {
        let k = libm::tan(PI * fc / fs);
        let q = core::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        Biquad {
            b: [norm, -2.0 * norm, norm],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
            z: [0.0; 2],
        }
    }

    /// Second-order Butterworth low-pass at `fc` Hz for sampling rate `fs`.
    pub fn low_pass(fc: f64, fs: f64) -> Self {
        let k = libm::tan(PI * fc / fs);
        let q = core::f64::consts::FRAC_1_SQRT_2;
        let norm = 1.0 / (1.0 + k / q + k * k);
        Biquad {
            b: [k * k * norm, 2.0 * k * k * norm, k * k * norm],
            a: [2.0 * (k * k - 1.0) * norm, (1.0 - k / q + k * k) * norm],
            z: [0.0; 2],
        }
    }

    /// Filters one sample.
    #[inline]
    pub fn step(&mut self, x: f64) -> f64 {
        let y = self.b[0] * x + self.z[0];
        self.z[0] = self.b[1] * x - self.a[0] * y + self.z[1];
        self.z[1] = self.b[2] * x - self.a[1] * y;
        y
    }

    /// Clears the filter state.
    pub fn clear(&mut self) {
        self.z = [0.0; 2];
    }

    /// Gain at frequency `f` for sampling rate `fs` (for tests).
    pub fn gain(&self, f: f64, fs: f64) -> f64 {
        let w = 2.0 * PI * f / fs;
        let (c1, s1, c2, s2) = (
            libm::cos(w),
            libm::sin(w),
            libm::cos(2.0 * w),
            libm::sin(2.0 * w),
        );
        let num_re = self.b[0] + self.b[1] * c1 + self.b[2] * c2;
        let num_im = -(self.b[1] * s1 + self.b[2] * s2);
        let den_re = 1.0 + self.a[0] * c1 + self.a[1] * c2;
        let den_im = -(self.a[0] * s1 + self.a[1] * s2);
        libm::sqrt((num_re * num_re + num_im * num_im) / (den_re * den_re + den_im * den_im))
    }
}

/// A fourth-order band pass: two Butterworth high-pass sections at the lower edge, two
/// low-pass sections at the upper (each pair is -6 dB at its edge; a band of about an
/// octave peaks near 0.7).
///
/// ```
/// use itpms_core::dsp::{BandPass, Biquad};
/// let bp = BandPass::new([7.0, 15.0], 500.0);
/// let hp = Biquad::high_pass(7.0, 500.0);
/// let lp = Biquad::low_pass(15.0, 500.0);
/// let f = 10.0;
/// let product = (hp.gain(f, 500.0) * lp.gain(f, 500.0)).powi(2);
/// assert!((bp.gain(f) - product).abs() < 1e-12);
/// assert!(bp.gain(f) > 0.6 && bp.gain(1.0) < 1e-3 && bp.gain(100.0) < 1e-3);
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BandPass {
    sections: [Biquad; 4],
    fs: f64,
}

impl BandPass {
    /// The band `[low, high]` Hz at sampling rate `fs`.
    pub fn new([low, high]: [f64; 2], fs: f64) -> Self {
        BandPass {
            sections: [
                Biquad::high_pass(low, fs),
                Biquad::high_pass(low, fs),
                Biquad::low_pass(high, fs),
                Biquad::low_pass(high, fs),
            ],
            fs,
        }
    }

    /// Filters one sample.
    pub fn step(&mut self, x: f64) -> f64 {
        self.sections.iter_mut().fold(x, |x, f| f.step(x))
    }

    /// Clears the filter state.
    pub fn clear(&mut self) {
        for f in &mut self.sections {
            f.clear();
        }
    }

    /// Gain at frequency `f` Hz.
    pub fn gain(&self, f: f64) -> f64 {
        self.sections.iter().map(|s| s.gain(f, self.fs)).product()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn butterworth_corners_are_3_db() {
        let fs = 1000.0;
        let hp = Biquad::high_pass(25.0, fs);
        let lp = Biquad::low_pass(90.0, fs);
        assert!((hp.gain(25.0, fs) - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
        assert!((lp.gain(90.0, fs) - core::f64::consts::FRAC_1_SQRT_2).abs() < 1e-9);
        assert!(hp.gain(2.0, fs) < 0.01 && lp.gain(400.0, fs) < 0.05);
    }
}
