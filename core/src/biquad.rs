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
