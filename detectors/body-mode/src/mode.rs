//! [`body_mode`]: the body mode (natural frequency and damping ratio) of an autoregressive
//! model of the body acceleration: the least damped of the model's poles in the body-mode
//! band.

use core::f64::consts::PI;

/// A complex number, just what the root polishing needs.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Complex {
    re: f64,
    im: f64,
}

impl Complex {
    fn add(self, o: Complex) -> Complex {
        Complex {
            re: self.re + o.re,
            im: self.im + o.im,
        }
    }
    fn mul(self, o: Complex) -> Complex {
        Complex {
            re: self.re * o.re - self.im * o.im,
            im: self.re * o.im + self.im * o.re,
        }
    }
    fn div(self, o: Complex) -> Option<Complex> {
        let d = o.re * o.re + o.im * o.im;
        (d > 0.0).then(|| Complex {
            re: (self.re * o.re + self.im * o.im) / d,
            im: (self.im * o.re - self.re * o.im) / d,
        })
    }
    fn neg(self) -> Complex {
        Complex {
            re: -self.re,
            im: -self.im,
        }
    }
    fn abs(self) -> f64 {
        libm::hypot(self.re, self.im)
    }
}

/// A body mode: natural frequency and damping ratio.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mode {
    /// Undamped natural frequency, Hz.
    pub frequency_hz: f64,
    /// Damping ratio.
    pub damping: f64,
}

impl Mode {
    /// `omega^2` (1/s^2): the spring's stiffness over the sprung mass it carries (with the
    /// tyre's in series).
    pub fn stiffness_per_mass(&self) -> f64 {
        let w = 2.0 * PI * self.frequency_hz;
        w * w
    }

    /// `2 zeta omega` (1/s): the damper's rate over the sprung mass.
    pub fn damping_per_mass(&self) -> f64 {
        4.0 * PI * self.damping * self.frequency_hz
    }
}

/// `A(z) = z^P - a_1 z^(P-1) - ... - a_P` and its derivative at `z`.
fn characteristic<const P: usize>(a: &[f64; P], z: Complex) -> (Complex, Complex) {
    let mut value = Complex { re: 1.0, im: 0.0 };
    let mut slope = Complex { re: 0.0, im: 0.0 };
    for &c in a {
        slope = slope.mul(z).add(value);
        value = value.mul(z).add(Complex { re: -c, im: 0.0 });
    }
    (value, slope)
}

/// Iterations of the simultaneous root search (it converges in tens for the models here).
const ITERATIONS: usize = 500;

/// The roots of `A(z)`: Durand-Kerner's simultaneous iteration, each root then polished by
/// Newton's method; `None` if it does not converge.
fn roots<const P: usize>(a: &[f64; P]) -> Option<[Complex; P]> {
    // Distinct starting points on a spiral inside the unit circle.
    let seed = Complex { re: 0.4, im: 0.9 };
    let mut z = [Complex { re: 1.0, im: 0.0 }; P];
    let mut power = seed;
    for zi in z.iter_mut() {
        *zi = power;
        power = power.mul(seed);
    }
    for _ in 0..ITERATIONS {
        let mut largest = 0.0f64;
        for i in 0..P {
            let zi = *z.get(i)?;
            let mut denominator = Complex { re: 1.0, im: 0.0 };
            for (j, zj) in z.iter().enumerate() {
                if j != i {
                    denominator = denominator.mul(zi.add(zj.neg()));
                }
            }
            let (v, _) = characteristic(a, zi);
            let step = v.div(denominator)?;
            *z.get_mut(i)? = zi.add(step.neg());
            largest = largest.max(step.abs());
        }
        if largest < 1e-14 {
            break;
        }
    }
    for zi in z.iter_mut() {
        for _ in 0..3 {
            let (v, d) = characteristic(a, *zi);
            match v.div(d) {
                Some(step) if step.abs() < 1e-3 => *zi = zi.add(step.neg()),
                _ => break,
            }
        }
        let (v, _) = characteristic(a, *zi);
        if v.abs().is_nan() || v.abs() >= 1e-8 {
            return None;
        }
    }
    Some(z)
}

/// The body mode of the autoregressive model `y_k = a_1 y_(k-1) + ... + a_P y_(k-P) + e_k`
/// sampled at `rate_hz`: of the model's stable complex poles whose natural frequency lies
/// between `band_hz.0` and `band_hz.1`, the least damped; `None` if it has none.
///
/// ```
/// use itpms_body_mode::body_mode;
/// // The AR(2) of a 1.2 Hz mode with 25 % damping sampled at 20 Hz.
/// let (f, zeta, fs) = (1.2f64, 0.25f64, 20.0f64);
/// let w = 2.0 * std::f64::consts::PI * f;
/// let r = (-zeta * w / fs).exp();
/// let theta = w * (1.0 - zeta * zeta).sqrt() / fs;
/// let mode = body_mode(&[2.0 * r * theta.cos(), -r * r], fs, (0.5, 3.0)).unwrap();
/// assert!((mode.frequency_hz - f).abs() < 1e-9 && (mode.damping - zeta).abs() < 1e-9);
/// ```
pub fn body_mode<const P: usize>(a: &[f64; P], rate_hz: f64, band_hz: (f64, f64)) -> Option<Mode> {
    let (low, high) = band_hz;
    if !(a.iter().all(|c| c.is_finite())
        && rate_hz > 0.0
        && low > 0.0
        && low < high
        && high < 0.5 * rate_hz)
    {
        return None;
    }
    let mut best: Option<Mode> = None;
    for z in roots(a)? {
        let radius = z.abs();
        // The upper half-plane's member of a conjugate pair, stable.
        if !(z.im > 1e-9 && radius > 0.0 && radius < 1.0) {
            continue;
        }
        // s = ln(z) * rate: omega_n = |s|, zeta = -Re(s) / |s|.
        let re = libm::log(radius) * rate_hz;
        let im = libm::atan2(z.im, z.re) * rate_hz;
        let omega = libm::hypot(re, im);
        let mode = Mode {
            frequency_hz: omega / (2.0 * PI),
            damping: -re / omega,
        };
        if mode.frequency_hz >= low
            && mode.frequency_hz <= high
            && best.is_none_or(|b| mode.damping < b.damping)
        {
            best = Some(mode);
        }
    }
    best
}

#[cfg(test)]
#[allow(clippy::unwrap_used, clippy::indexing_slicing)]
mod tests {
    use super::*;

    /// The AR coefficients of the continuous poles `(f, zeta)` (each a conjugate pair) and the
    /// real poles `s` sampled at `fs`: the polynomial with roots `exp(s / fs)`.
    fn ar_of(pairs: &[(f64, f64)], real: &[f64], fs: f64) -> alloc::vec::Vec<f64> {
        // Coefficients of prod (z - root), highest power first.
        let mut poly = alloc::vec![1.0];
        let mul = |poly: &mut alloc::vec::Vec<f64>, factor: &[f64]| {
            let mut out = alloc::vec![0.0; poly.len() + factor.len() - 1];
            for (i, p) in poly.iter().enumerate() {
                for (j, f) in factor.iter().enumerate() {
                    out[i + j] += p * f;
                }
            }
            *poly = out;
        };
        for &(f, zeta) in pairs {
            let w = 2.0 * PI * f;
            let r = libm::exp(-zeta * w / fs);
            let theta = w * libm::sqrt(1.0 - zeta * zeta) / fs;
            mul(&mut poly, &[1.0, -2.0 * r * libm::cos(theta), r * r]);
        }
        for &s in real {
            mul(&mut poly, &[1.0, -libm::exp(s / fs)]);
        }
        poly[1..].iter().map(|c| -c).collect()
    }

    #[test]
    fn the_body_pole_is_found_among_others() {
        // Body mode, wheel hop and a real pole (a filter), as a sixth-order model.
        let fs = 20.0;
        for (f, zeta) in [(1.0, 0.2), (1.3, 0.3), (1.6, 0.45), (0.9, 0.1)] {
            let a = ar_of(&[(f, zeta), (7.5, 0.2)], &[-25.0, -25.0], fs);
            let a: [f64; 6] = a.try_into().unwrap();
            let m = body_mode(&a, fs, (0.6, 3.0)).unwrap();
            assert!((m.frequency_hz - f).abs() < 1e-8, "{m:?}");
            assert!((m.damping - zeta).abs() < 1e-8, "{m:?}");
            let w = 2.0 * PI * f;
            assert!((m.stiffness_per_mass() - w * w).abs() < 1e-6);
            assert!((m.damping_per_mass() - 2.0 * zeta * w).abs() < 1e-6);
        }
    }

    #[test]
    fn no_mode_in_the_band_is_none() {
        let fs = 20.0;
        // Only a 5 Hz mode and real poles.
        let a: [f64; 4] = ar_of(&[(5.0, 0.2)], &[-10.0, -3.0], fs).try_into().unwrap();
        assert_eq!(body_mode(&a, fs, (0.6, 3.0)), None);
        // An unstable model.
        assert_eq!(body_mode(&[2.1, -1.2], fs, (0.6, 3.0)), None);
        assert_eq!(body_mode(&[f64::NAN, 0.0], fs, (0.6, 3.0)), None);
        assert_eq!(body_mode(&[1.0, -0.5], fs, (3.0, 0.6)), None);
    }

    proptest::proptest! {
        /// Any body mode in the band with a fast real pole beside it is recovered to within
        /// numerical precision.
        #[test]
        fn any_mode_in_the_band_is_recovered(
            f in 0.7..2.8f64,
            zeta in 0.05..0.6f64,
            real in 5.0..60.0f64,
        ) {
            let fs = 20.0;
            let a: [f64; 3] = ar_of(&[(f, zeta)], &[-real], fs).try_into().unwrap();
            let m = body_mode(&a, fs, (0.6, 3.0)).unwrap();
            proptest::prop_assert!((m.frequency_hz - f).abs() < 1e-7);
            proptest::prop_assert!((m.damping - zeta).abs() < 1e-7);
        }
    }
}
