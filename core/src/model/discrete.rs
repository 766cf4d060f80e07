//! Discrete-time transfer functions of the quarter car's chassis acceleration over road
//! displacement (thesis 5.3, DOMAIN.md 4): zero-order hold, Tustin (bilinear) and matched
//! pole-zero.
//!
//! - Zero-order hold: `Ad = exp(A T)` and `Bd = integral_0^T exp(A t) dt B` from the
//!   exponential of the augmented matrix `[[A, B], [0, 0]] T`, then the transfer function
//!   `C (zI - Ad)^-1 Bd + D` by the Faddeev-LeVerrier recursion (exact for a 4 x 4 system).
//! - Tustin: `s = (2 / T) (z - 1) / (z + 1)` substituted into the continuous transfer
//!   function, both polynomials multiplied by `(z + 1)^4`.
//! - Matched pole-zero: poles and finite zeros mapped by `z = exp(s T)` (the double zero at
//!   `s = 0` goes to `z = 1`), the zero at infinity (relative degree one) to `z = -1`, and the
//!   gain matched to the continuous one at the geometric mean of the body and wheel-hop
//!   frequencies (the DC gain is zero).
//!
//! ```
//! use itpms_core::model::{Discretisation, QuarterCarParams};
//! let car = QuarterCarParams::default().check()?;
//! let tf = car.discretise(Discretisation::Matched, 8.05e-3)?;
//! // DOMAIN.md erratum to thesis eq 5.37: z^4 - 3.524505 z^3 + 4.856941 z^2 - 3.132590 z + 0.800853.
//! assert!((tf.den[1] + 3.524505).abs() < 1e-6 && (tf.den[4] - 0.800853).abs() < 1e-6);
//! # Ok::<(), itpms_core::Error>(())
//! ```

use nalgebra::{Complex, Matrix4, SMatrix};
use serde::{Deserialize, Serialize};

use crate::error::Error;
use crate::model::QuarterCar;

/// How to discretise.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Discretisation {
    /// Zero-order hold on the input.
    Zoh,
    /// Tustin's bilinear transform.
    Tustin,
    /// Matched pole-zero mapping.
    Matched,
}

/// A discrete transfer function, coefficients in descending powers of z (`z^4..z^0`), the
/// denominator monic.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct DiscreteTransferFunction {
    /// Numerator.
    pub num: [f64; 5],
    /// Monic denominator.
    pub den: [f64; 5],
}

/// The product of two polynomials (descending powers) into `out`.
fn poly_mul(a: &[f64], b: &[f64], out: &mut [f64]) {
    for o in out.iter_mut() {
        *o = 0.0;
    }
    for (i, x) in a.iter().enumerate() {
        for (j, y) in b.iter().enumerate() {
            if let Some(o) = out.get_mut(i + j) {
                *o += x * y;
            }
        }
    }
}

/// `(z - 1)^k (z + 1)^(4 - k)`, descending powers, five coefficients.
fn tustin_basis(k: usize) -> [f64; 5] {
    let mut acc = [1.0, 0.0, 0.0, 0.0, 0.0];
    for i in 0..4 {
        let factor = if i < k { [1.0, -1.0] } else { [1.0, 1.0] };
        let mut next = [0.0; 5];
        // `acc` holds a polynomial of degree i (i + 1 coefficients).
        poly_mul(acc.get(..=i).unwrap_or(&[]), &factor, &mut next);
        acc = next;
    }
    acc
}

/// The real polynomial (descending, monic) with the given complex roots (conjugates paired).
fn poly_from_roots(roots: &[Complex<f64>; 4]) -> [f64; 5] {
    let mut acc = [Complex::new(0.0, 0.0); 5];
    if let Some(c) = acc.first_mut() {
        *c = Complex::new(1.0, 0.0);
    }
    for (n, r) in roots.iter().enumerate() {
        // Multiply by (z - r): coefficients shift by one.
        for i in (1..=n + 1).rev() {
            let prev = acc.get(i - 1).copied().unwrap_or_default();
            if let Some(c) = acc.get_mut(i) {
                *c -= r * prev;
            }
        }
    }
    acc.map(|c| c.re)
}

/// `exp(z)` with libm (no_std).
fn cexp(z: Complex<f64>) -> Complex<f64> {
    let r = libm::exp(z.re);
    Complex::new(r * libm::cos(z.im), r * libm::sin(z.im))
}

/// `|z|` with libm (no_std).
fn cabs(z: Complex<f64>) -> f64 {
    libm::hypot(z.re, z.im)
}

fn eval(poly: &[f64; 5], z: Complex<f64>) -> Complex<f64> {
    poly.iter()
        .fold(Complex::new(0.0, 0.0), |acc, &c| acc * z + c)
}

impl DiscreteTransferFunction {
    /// The continuous-time denominator `[1, a1, a2, a3, a4]` whose poles map to this one's
    /// under `z = exp(s ts)` (the pole mapping of the zero-order-hold and matched
    /// discretisations, inverted: `s = ln z / ts`). `None` if a pole is not strictly inside
    /// the unit circle, or lies on the negative real axis (no continuous-time pole maps
    /// there), or the roots cannot be found.
    ///
    /// ```
    /// use itpms_core::model::{Discretisation, QuarterCarParams};
    /// let car = QuarterCarParams::default().check()?;
    /// let tf = car.discretise(Discretisation::Zoh, 0.02)?;
    /// let den = tf.continuous_denominator(0.02).unwrap();
    /// let want = car.transfer_function().den;
    /// for (a, b) in den.iter().zip(want) {
    ///     assert!((a / b - 1.0).abs() < 1e-9);
    /// }
    /// # Ok::<(), itpms_core::Error>(())
    /// ```
    pub fn continuous_denominator(&self, ts_s: f64) -> Option<[f64; 5]> {
        let s = self.continuous_poles(ts_s)?;
        let den = poly_from_roots(&s);
        den.iter().all(|x| x.is_finite()).then_some(den)
    }

    /// The poles: the roots of the denominator (`None` if they cannot be found).
    pub fn poles(&self) -> Option<[Complex<f64>; 4]> {
        crate::model::quarter_car::quartic_roots(&self.den)
    }

    /// The continuous-time poles `s = ln z / ts` of this denominator's poles `z`, ordered by
    /// decreasing modulus (wheel hop first); `None` under the conditions of
    /// [`DiscreteTransferFunction::continuous_denominator`].
    pub fn continuous_poles(&self, ts_s: f64) -> Option<[Complex<f64>; 4]> {
        if !(ts_s.is_finite() && ts_s > 0.0) {
            return None;
        }
        let roots = self.poles()?;
        let mut s = [Complex::new(0.0, 0.0); 4];
        for (s, z) in s.iter_mut().zip(roots) {
            let m = cabs(z);
            if !(m > 0.0 && m < 1.0) || (z.im == 0.0 && z.re < 0.0) {
                return None;
            }
            *s = Complex::new(libm::log(m), libm::atan2(z.im, z.re)) / ts_s;
        }
        s.sort_by(|a, b| cabs(*b).total_cmp(&cabs(*a)).then(b.im.total_cmp(&a.im)));
        Some(s)
    }
}

fn check_finite(tf: DiscreteTransferFunction) -> Result<DiscreteTransferFunction, Error> {
    if tf.num.iter().chain(&tf.den).all(|x| x.is_finite()) {
        Ok(tf)
    } else {
        Err(Error::Numerical {
            method: "discretisation",
            reason: "a coefficient is not finite (step too long for the model?)",
        })
    }
}

impl QuarterCar {
    /// The discrete transfer function of chassis acceleration over road displacement at
    /// sampling period `ts_s` (see the module documentation).
    pub fn discretise(
        &self,
        method: Discretisation,
        ts_s: f64,
    ) -> Result<DiscreteTransferFunction, Error> {
        Error::check_range("ts_s", ts_s, 1e-6, 10.0)?;
        let tf = match method {
            Discretisation::Zoh => self.zoh(ts_s),
            Discretisation::Tustin => self.tustin(ts_s),
            Discretisation::Matched => self.matched(ts_s)?,
        };
        check_finite(tf)
    }

    fn zoh(&self, ts: f64) -> DiscreteTransferFunction {
        let ss = self.state_space();
        let mut m = SMatrix::<f64, 5, 5>::zeros();
        m.fixed_view_mut::<4, 4>(0, 0).copy_from(&(ss.a * ts));
        m.fixed_view_mut::<4, 1>(0, 4).copy_from(&(ss.b * ts));
        let e = crate::estimation::expm(&m);
        let ad: Matrix4<f64> = e.fixed_view::<4, 4>(0, 0).into_owned();
        let bd = e.fixed_view::<4, 1>(0, 4).into_owned();
        // Faddeev-LeVerrier: det(zI - A) = z^4 + c1 z^3 + ... + c4 and
        // adj(zI - A) = N0 z^3 + N1 z^2 + N2 z + N3 with N0 = I, Nk = A N(k-1) + ck I.
        let mut den = [1.0, 0.0, 0.0, 0.0, 0.0];
        let c = ss.c_chassis_accel;
        let d = ss.d_chassis_accel;
        let mut num = [d, 0.0, 0.0, 0.0, 0.0];
        let mut n = Matrix4::<f64>::identity();
        for k in 1..=4 {
            let an = ad * n;
            let ck = -an.trace() / k as f64;
            if let Some(slot) = den.get_mut(k) {
                *slot = ck;
            }
            // The numerator of C adj B + D det: z^(4-k) coefficient is C N(k-1) B + D ck.
            let cnb = (c * n * bd).x;
            if let Some(slot) = num.get_mut(k) {
                *slot = cnb + d * ck;
            }
            n = an + Matrix4::identity() * ck;
        }
        DiscreteTransferFunction { num, den }
    }

    fn tustin(&self, ts: f64) -> DiscreteTransferFunction {
        let tf = self.transfer_function();
        let g = 2.0 / ts;
        // H(s) = sum_k n_k s^k / sum_k d_k s^k with s^k -> g^k (z-1)^k (z+1)^(4-k).
        let den_s = tf.den; // s^4..s^0
        let [b1, b2, b3, b4] = tf.num_chassis_accel; // s^3..s^0
        let num_s = [0.0, b1, b2, b3, b4];
        let mut num = [0.0; 5];
        let mut den = [0.0; 5];
        for (i, (&ns, &ds)) in num_s.iter().zip(&den_s).enumerate() {
            let k = 4 - i; // power of s
            let scale = libm::pow(g, k as f64);
            let basis = tustin_basis(k);
            for (j, b) in basis.iter().enumerate() {
                if let (Some(n), Some(d)) = (num.get_mut(j), den.get_mut(j)) {
                    *n += ns * scale * b;
                    *d += ds * scale * b;
                }
            }
        }
        let lead = den.first().copied().unwrap_or(1.0);
        DiscreteTransferFunction {
            num: num.map(|x| x / lead),
            den: den.map(|x| x / lead),
        }
    }

    fn matched(&self, ts: f64) -> Result<DiscreteTransferFunction, Error> {
        let tf = self.transfer_function();
        let poles = self.poles()?;
        let zp = poles.map(|p| cexp(p * ts));
        let den = poly_from_roots(&zp);
        let [b1, b2, _, _] = tf.num_chassis_accel;
        // Zeros: s = 0 (double) -> z = 1; s = -b2/b1 -> exp(-b2/b1 T); infinity -> z = -1.
        let zeros = [
            Complex::new(1.0, 0.0),
            Complex::new(1.0, 0.0),
            Complex::new(libm::exp(-b2 / b1 * ts), 0.0),
            Complex::new(-1.0, 0.0),
        ];
        let shape = poly_from_roots(&zeros);
        // Gain: match |H| at the geometric mean of the pole moduli (between body and hop).
        let w = libm::sqrt(libm::sqrt(
            poles.iter().map(|&p| cabs(p)).fold(1.0, |a, b| a * b),
        ));
        let s = Complex::new(0.0, w);
        let h_c = {
            let n = Complex::new(b1, 0.0) * s * s * s + Complex::new(b2, 0.0) * s * s;
            let d = tf
                .den
                .iter()
                .fold(Complex::new(0.0, 0.0), |acc, &c| acc * s + c);
            n / d
        };
        let z = cexp(s * ts);
        let h_d = eval(&shape, z) / eval(&den, z);
        let k = cabs(h_c) / cabs(h_d);
        Ok(DiscreteTransferFunction {
            num: shape.map(|x| x * k),
            den,
        })
    }
}
