//! The quarter-car model of one corner (thesis ch. 4, 5.3; DOMAIN.md 4).
//!
//! State `x = [xs, xs', xus, xus']`, input `u = xr` (road displacement):
//!
//! ```text
//! xs''  = -(Bs (xs' - xus') + ks (xs - xus)) / ms
//! xus'' =  (Bs (xs' - xus') + ks (xs - xus) - kt (xus - xr)) / mus
//! ```
//!
//! Outputs: chassis acceleration `xs''` and suspension deflection `xs - xus`. The printed A
//! matrix of the thesis has an error in row 2 column 2 (it should read `-Bs/ms`); this module
//! follows the equations of motion.

use nalgebra::{Complex, Matrix4, RowVector4, Schur, Vector4};
use serde::{Deserialize, Serialize};

use crate::error::Error;

/// Quarter-car parameters as given, not yet checked (linfa-style: `check()` makes a
/// [`QuarterCar`]).
///
/// `Default` is thesis Table 4.1: ms 350 kg, mus 45 kg, ks 15 000 N/m, Bs 1100 Ns/m,
/// kt 200 000 N/m.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct QuarterCarParams {
    /// Sprung mass, kg.
    pub ms_kg: f64,
    /// Unsprung mass, kg.
    pub mus_kg: f64,
    /// Suspension spring stiffness, N/m.
    pub ks_n_per_m: f64,
    /// Damper coefficient, N s/m.
    pub bs_ns_per_m: f64,
    /// Tyre vertical stiffness, N/m.
    pub kt_n_per_m: f64,
}

impl Default for QuarterCarParams {
    fn default() -> Self {
        QuarterCarParams {
            ms_kg: 350.0,
            mus_kg: 45.0,
            ks_n_per_m: 15_000.0,
            bs_ns_per_m: 1_100.0,
            kt_n_per_m: 200_000.0,
        }
    }
}

impl QuarterCarParams {
    /// Static load on the tyre, (ms + mus) g, N.
    pub fn static_tyre_load_n(&self) -> f64 {
        (self.ms_kg + self.mus_kg) * crate::model::STANDARD_GRAVITY_MPS2
    }

    /// Validates the parameters: each must be finite and positive, and the model's
    /// coefficients must be finite.
    pub fn check(self) -> Result<QuarterCar, Error> {
        Error::check_positive("ms_kg", self.ms_kg)?;
        Error::check_positive("mus_kg", self.mus_kg)?;
        Error::check_positive("ks_n_per_m", self.ks_n_per_m)?;
        Error::check_positive("bs_ns_per_m", self.bs_ns_per_m)?;
        Error::check_positive("kt_n_per_m", self.kt_n_per_m)?;
        let car = QuarterCar { params: self };
        let tf = car.transfer_function();
        let all = tf
            .den
            .iter()
            .chain(&tf.num_chassis_accel)
            .chain(&tf.num_suspension_deflection);
        if all.clone().any(|c| !c.is_finite()) || tf.den.iter().skip(1).any(|&c| c <= 0.0) {
            return Err(Error::InvalidModel {
                model: "quarter car",
                reason: "a model coefficient overflows or vanishes (values too extreme)",
            });
        }
        Ok(car)
    }
}

/// A validated quarter-car corner.
///
/// ```
/// use itpms_core::model::QuarterCarParams;
/// let car = QuarterCarParams::default().check()?;
/// let tf = car.transfer_function();
/// assert!((tf.den[1] - 27.587302).abs() < 1e-6); // a1 = Bs/ms + Bs/mus
/// let poles = car.poles()?;
/// assert!((poles[0].im - 67.511).abs() < 1e-3); // wheel hop, about 10.7 Hz
/// # Ok::<(), itpms_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuarterCar {
    params: QuarterCarParams,
}

/// Continuous-time state-space form `x' = A x + B u`, `y = C x + D u`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StateSpace {
    /// System matrix.
    pub a: Matrix4<f64>,
    /// Input vector (road displacement).
    pub b: Vector4<f64>,
    /// Output row for chassis acceleration, m/s^2.
    pub c_chassis_accel: RowVector4<f64>,
    /// Feed-through for chassis acceleration (zero).
    pub d_chassis_accel: f64,
    /// Output row for suspension deflection `xs - xus`, m.
    pub c_suspension_deflection: RowVector4<f64>,
    /// Feed-through for suspension deflection (zero).
    pub d_suspension_deflection: f64,
}

/// Transfer functions from road displacement, coefficients in descending powers of s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TransferFunction {
    /// Monic denominator `[1, a1, a2, a3, a4]` (s^4..s^0).
    pub den: [f64; 5],
    /// Chassis-acceleration numerator `[b1, b2, 0, 0]` (s^3..s^0).
    pub num_chassis_accel: [f64; 4],
    /// Suspension-deflection numerator `[0, -kt/mus, 0, 0]` (s^3..s^0).
    pub num_suspension_deflection: [f64; 4],
}

impl QuarterCar {
    /// The parameters.
    pub fn params(&self) -> &QuarterCarParams {
        &self.params
    }

    /// The state-space form.
    pub fn state_space(&self) -> StateSpace {
        let QuarterCarParams {
            ms_kg: ms,
            mus_kg: mus,
            ks_n_per_m: ks,
            bs_ns_per_m: bs,
            kt_n_per_m: kt,
        } = self.params;
        #[rustfmt::skip]
        let a = Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            -ks / ms, -bs / ms, ks / ms, bs / ms,
            0.0, 0.0, 0.0, 1.0,
            ks / mus, bs / mus, -(ks + kt) / mus, -bs / mus,
        );
        StateSpace {
            a,
            b: Vector4::new(0.0, 0.0, 0.0, kt / mus),
            c_chassis_accel: RowVector4::new(-ks / ms, -bs / ms, ks / ms, bs / ms),
            d_chassis_accel: 0.0,
            c_suspension_deflection: RowVector4::new(1.0, 0.0, -1.0, 0.0),
            d_suspension_deflection: 0.0,
        }
    }

    /// The transfer-function coefficients in closed form (DOMAIN.md 4):
    /// a1 = Bs/ms + Bs/mus, a2 = ks/ms + ks/mus + kt/mus, a3 = b1 = Bs kt/(ms mus),
    /// a4 = b2 = ks kt/(ms mus).
    pub fn transfer_function(&self) -> TransferFunction {
        let QuarterCarParams {
            ms_kg: ms,
            mus_kg: mus,
            ks_n_per_m: ks,
            bs_ns_per_m: bs,
            kt_n_per_m: kt,
        } = self.params;
        let a1 = bs / ms + bs / mus;
        let a2 = ks / ms + ks / mus + kt / mus;
        let a3 = bs * kt / (ms * mus);
        let a4 = ks * kt / (ms * mus);
        TransferFunction {
            den: [1.0, a1, a2, a3, a4],
            num_chassis_accel: [a3, a4, 0.0, 0.0],
            num_suspension_deflection: [0.0, -kt / mus, 0.0, 0.0],
        }
    }

    /// Frequency response from road displacement to the dynamic tyre force
    /// `kt (xus - xr)` at `frequency_hz`, N/m (closed form of the equations of motion:
    /// `Xus/Xr = kt / (mus s^2 + kt + (Bs s + ks) ms s^2 / (ms s^2 + Bs s + ks))`).
    pub fn tyre_force_response(&self, frequency_hz: f64) -> Complex<f64> {
        let QuarterCarParams {
            ms_kg: ms,
            mus_kg: mus,
            ks_n_per_m: ks,
            bs_ns_per_m: bs,
            kt_n_per_m: kt,
        } = self.params;
        let s = Complex::new(0.0, core::f64::consts::TAU * frequency_hz);
        let s2 = s * s;
        let suspension = Complex::new(ks, 0.0) + s * bs;
        let body = s2 * ms + suspension;
        let wheel = s2 * mus + kt + suspension * (s2 * ms) / body;
        let xus = Complex::new(kt, 0.0) / wheel;
        (xus - 1.0) * kt
    }

    /// The four poles: eigenvalues of A (real Schur form), each refined by Newton steps on
    /// the denominator polynomial. Ordered by decreasing modulus (wheel hop first), the
    /// member of a conjugate pair with positive imaginary part first.
    pub fn poles(&self) -> Result<[Complex<f64>; 4], Error> {
        let schur =
            Schur::try_new(self.state_space().a, f64::EPSILON, 10_000).ok_or(Error::Numerical {
                method: "real Schur decomposition",
                reason: "did not converge",
            })?;
        let eig = schur.complex_eigenvalues();
        let den = self.transfer_function().den;
        let mut poles = [Complex::new(0.0, 0.0); 4];
        for (p, e) in poles.iter_mut().zip(eig.iter()) {
            *p = polish_root(&den, *e);
        }
        poles.sort_by(|x, y| {
            modulus(*y)
                .total_cmp(&modulus(*x))
                .then(y.im.total_cmp(&x.im))
        });
        if poles
            .iter()
            .any(|p| !(p.re.is_finite() && p.im.is_finite()))
        {
            return Err(Error::Numerical {
                method: "pole computation",
                reason: "a pole is not finite",
            });
        }
        Ok(poles)
    }
}

/// The four roots of a monic quartic (descending powers): eigenvalues of its companion
/// matrix (real Schur form), each polished by Newton steps; `None` if the decomposition
/// fails or a root is not finite.
pub(crate) fn quartic_roots(poly: &[f64; 5]) -> Option<[Complex<f64>; 4]> {
    let [_, c1, c2, c3, c4] = *poly;
    #[rustfmt::skip]
    let companion = Matrix4::new(
        -c1, -c2, -c3, -c4,
        1.0, 0.0, 0.0, 0.0,
        0.0, 1.0, 0.0, 0.0,
        0.0, 0.0, 1.0, 0.0,
    );
    let schur = Schur::try_new(companion, f64::EPSILON, 10_000)?;
    let eig = schur.complex_eigenvalues();
    let mut roots = [Complex::new(0.0, 0.0); 4];
    for (r, e) in roots.iter_mut().zip(eig.iter()) {
        *r = polish_root(poly, *e);
    }
    roots
        .iter()
        .all(|r| r.re.is_finite() && r.im.is_finite())
        .then_some(roots)
}

/// |z| without overflow, in `no_std`.
fn modulus(z: Complex<f64>) -> f64 {
    libm::hypot(z.re, z.im)
}

/// Evaluates a polynomial (descending powers) and its derivative at `z` (Horner).
fn eval_with_derivative(coeffs: &[f64], z: Complex<f64>) -> (Complex<f64>, Complex<f64>) {
    let mut p = Complex::new(0.0, 0.0);
    let mut dp = Complex::new(0.0, 0.0);
    for &c in coeffs {
        dp = dp * z + p;
        p = p * z + c;
    }
    (p, dp)
}

/// Newton refinement of a root estimate; a step is kept only while it reduces |p(z)|.
fn polish_root(coeffs: &[f64], mut z: Complex<f64>) -> Complex<f64> {
    let (mut p, mut dp) = eval_with_derivative(coeffs, z);
    for _ in 0..8 {
        if modulus(p) == 0.0 || modulus(dp) == 0.0 {
            break;
        }
        let next = z - p / dp;
        let (pn, dpn) = eval_with_derivative(coeffs, next);
        if modulus(pn).partial_cmp(&modulus(p)) != Some(core::cmp::Ordering::Less) {
            break;
        }
        z = next;
        p = pn;
        dp = dpn;
    }
    // A root with a negligible imaginary part is real.
    if libm::fabs(z.im) <= 1e-14 * modulus(z) {
        z.im = 0.0;
    }
    z
}

/// The relative tyre-stiffness change that moves the wheel hop by the ratio `hop_ratio`
/// (new over old frequency), with the wheel hop `~ sqrt(ks + kt)` and `spring_to_tyre` =
/// `ks / kt`: `hop_ratio^2 (1 + q) - q - 1`.
///
/// ```
/// use itpms_core::model::tyre_stiffness_change;
/// // kt -30 % with ks / kt = 0.075: the wheel hop falls to sqrt(0.775 / 1.075).
/// let r = (0.775f64 / 1.075).sqrt();
/// assert!((tyre_stiffness_change(r, 0.075) + 0.30).abs() < 1e-12);
/// ```
pub fn tyre_stiffness_change(hop_ratio: f64, spring_to_tyre: f64) -> f64 {
    hop_ratio * hop_ratio * (1.0 + spring_to_tyre) - spring_to_tyre - 1.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tyre_force_response_matches_the_state_space() {
        use nalgebra::Matrix4;
        let car = QuarterCarParams::default().check().unwrap();
        let ss = car.state_space();
        let kt = car.params().kt_n_per_m;
        for f in [0.01, 0.5, 1.2, 5.0, 11.0, 30.0, 200.0] {
            let w = core::f64::consts::TAU * f;
            let a: Matrix4<Complex<f64>> = ss.a.map(|x| Complex::new(x, 0.0));
            let m = Matrix4::<Complex<f64>>::identity() * Complex::new(0.0, w) - a;
            let x = m.try_inverse().unwrap() * ss.b.map(|x| Complex::new(x, 0.0));
            // Tyre force kt (xus - xr): xus is the third state.
            let want = (x[2] - 1.0) * kt;
            let got = car.tyre_force_response(f);
            assert!((got - want).norm() < 1e-9 * kt, "{f} Hz: {got} vs {want}");
        }
        // Static: the wheel follows the road; far above the wheel hop it stands still.
        assert!(car.tyre_force_response(1e-6).norm() < 1e-6 * kt);
        assert!((car.tyre_force_response(1e5) + kt).norm() < 1e-3 * kt);
    }

    /// DOMAIN.md 4 reference table: (ks, Bs, kt) scale, a1, a2, a3, a4, poles.
    struct Case {
        params: QuarterCarParams,
        coeffs: [f64; 4],
        poles: [(f64, f64); 4],
    }

    fn cases() -> [Case; 4] {
        let nominal = QuarterCarParams::default();
        [
            Case {
                params: nominal,
                coeffs: [27.587302, 4820.6349, 13968.254, 190476.19],
                poles: [
                    (-12.418, 67.511),
                    (-12.418, -67.511),
                    (-1.3757, 6.2074),
                    (-1.3757, -6.2074),
                ],
            },
            Case {
                params: QuarterCarParams {
                    kt_n_per_m: 100_000.0,
                    ..nominal
                },
                coeffs: [27.587302, 2598.4127, 6984.127, 95238.095],
                poles: [
                    (-12.588, 48.386),
                    (-12.588, -48.386),
                    (-1.2052, 6.0538),
                    (-1.2052, -6.0538),
                ],
            },
            Case {
                params: QuarterCarParams {
                    ks_n_per_m: 7_500.0,
                    ..nominal
                },
                coeffs: [27.587302, 4632.5397, 13968.254, 95238.095],
                poles: [
                    (-12.312, 66.234),
                    (-12.312, -66.234),
                    (-1.4819, 4.3345),
                    (-1.4819, -4.3345),
                ],
            },
            Case {
                params: QuarterCarParams {
                    bs_ns_per_m: 550.0,
                    ..nominal
                },
                coeffs: [13.793651, 4820.6349, 6984.127, 190476.19],
                poles: [
                    (-6.2159, 68.739),
                    (-6.2159, -68.739),
                    (-0.68088, 6.2866),
                    (-0.68088, -6.2866),
                ],
            },
        ]
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    /// Closed-form coefficients computed independently with exact rational arithmetic on
    /// the Table 4.1 values (e.g. a1 = 1100/350 + 1100/45 = 1738/63).
    #[test]
    fn coefficients_match_exact_fractions_to_1e_12() {
        let tf = QuarterCarParams::default()
            .check()
            .unwrap()
            .transfer_function();
        let exact = [
            1738.0 / 63.0,
            303_700.0 / 63.0,
            880_000.0 / 63.0,
            12_000_000.0 / 63.0,
        ];
        for (got, want) in tf.den[1..].iter().zip(exact) {
            assert!(rel(*got, want) < 1e-12, "{got} vs {want}");
        }
        assert_eq!(tf.num_chassis_accel[0], tf.den[3]);
        assert_eq!(tf.num_chassis_accel[1], tf.den[4]);
        assert!(rel(tf.num_suspension_deflection[1], -200_000.0 / 45.0) < 1e-15);
    }

    /// The DOMAIN.md table, printed to 5-8 significant digits: every value must agree to
    /// the precision it is printed with, and within 1e-6 relative where it has 8 digits.
    #[test]
    fn coefficients_and_poles_match_domain_table() {
        for case in cases() {
            let car = case.params.check().unwrap();
            let tf = car.transfer_function();
            for (got, want) in tf.den[1..].iter().zip(case.coeffs) {
                // The table rounds to 8 significant digits: half a unit in the last place.
                let digits = 8.0 - 1.0 - want.abs().log10().floor();
                let tol = 0.5 * 10f64.powf(-digits);
                assert!((got - want).abs() <= tol * 1.0001, "{got} vs {want}");
                assert!(rel(*got, want) < 1e-6, "{got} vs {want}");
            }
            let poles = car.poles().unwrap();
            for (p, (re, im)) in poles.iter().zip(case.poles) {
                assert!(
                    rel(p.re, re) < 1e-4 && rel(p.im, im) < 1e-4,
                    "{p} vs {re}{im:+}j"
                );
            }
        }
    }

    #[test]
    fn poles_are_roots_of_the_denominator_and_conjugate_pairs() {
        for case in cases() {
            let car = case.params.check().unwrap();
            let den = car.transfer_function().den;
            let poles = car.poles().unwrap();
            for p in poles {
                let (v, _) = eval_with_derivative(&den, p);
                // Residual relative to the size of the terms.
                let scale: f64 = den
                    .iter()
                    .enumerate()
                    .map(|(i, c)| c.abs() * modulus(p).powi(4 - i as i32))
                    .sum();
                assert!(modulus(v) / scale < 1e-13, "{p}: {}", modulus(v) / scale);
            }
            assert_eq!(poles[0].conj(), poles[1]);
            assert_eq!(poles[2].conj(), poles[3]);
            // Vieta: the sum of the poles is -a1.
            let sum: f64 = poles.iter().map(|p| p.re).sum();
            assert!(rel(-sum, den[1]) < 1e-12);
        }
    }

    /// The state-space form and the closed-form transfer function describe the same system:
    /// C (sI - A)^-1 B equals num/den at test frequencies.
    #[test]
    fn state_space_matches_transfer_function() {
        let car = QuarterCarParams::default().check().unwrap();
        let ss = car.state_space();
        let tf = car.transfer_function();
        for w in [0.5, 6.0, 40.0, 67.0, 300.0] {
            let s = Complex::new(0.0, w);
            let m = nalgebra::Matrix4::<Complex<f64>>::identity() * s
                - ss.a.map(|x| Complex::new(x, 0.0));
            let inv = m.try_inverse().unwrap();
            let b = ss.b.map(|x| Complex::new(x, 0.0));
            let x = inv * b;
            let ya = (ss.c_chassis_accel.map(|x| Complex::new(x, 0.0)) * x)[0];
            let yd = (ss.c_suspension_deflection.map(|x| Complex::new(x, 0.0)) * x)[0];
            let (den, _) = eval_with_derivative(&tf.den, s);
            let (na, _) = eval_with_derivative(&tf.num_chassis_accel, s);
            let (nd, _) = eval_with_derivative(&tf.num_suspension_deflection, s);
            assert!(
                (modulus(ya - na / den) / modulus(ya)) < 1e-10,
                "accel at {w}"
            );
            assert!(
                (modulus(yd - nd / den) / modulus(yd)) < 1e-10,
                "deflection at {w}"
            );
        }
    }

    #[test]
    fn bad_parameters_are_rejected_with_their_name() {
        for (name, p) in [
            (
                "ms_kg",
                QuarterCarParams {
                    ms_kg: 0.0,
                    ..Default::default()
                },
            ),
            (
                "mus_kg",
                QuarterCarParams {
                    mus_kg: -1.0,
                    ..Default::default()
                },
            ),
            (
                "ks_n_per_m",
                QuarterCarParams {
                    ks_n_per_m: f64::NAN,
                    ..Default::default()
                },
            ),
            (
                "bs_ns_per_m",
                QuarterCarParams {
                    bs_ns_per_m: f64::INFINITY,
                    ..Default::default()
                },
            ),
            (
                "kt_n_per_m",
                QuarterCarParams {
                    kt_n_per_m: f64::NEG_INFINITY,
                    ..Default::default()
                },
            ),
        ] {
            match p.check() {
                Err(Error::InvalidParameter { name: n, .. }) => assert_eq!(n, name),
                other => panic!("{name}: {other:?}"),
            }
        }
        let extreme = QuarterCarParams {
            ms_kg: 1e-300,
            mus_kg: 1e-300,
            ..Default::default()
        };
        assert!(extreme.check().is_err());
    }
}
