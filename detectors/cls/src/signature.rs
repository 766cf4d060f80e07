//! Which part of the corner a pattern of parameter changes points to (thesis Table 5.9).

use itpms_core::Error;
use itpms_core::model::{COEFFICIENTS, Coefficients, QuarterCarParams};
use serde::{Deserialize, Serialize};

/// A suspension or tyre fault of one corner.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultClass {
    /// Tyre stiffness lost (under-inflation): moves a2, a3, a4, b1, b2.
    Tyre,
    /// Spring stiffness lost: moves a4, b2 (and a2 a little).
    Spring,
    /// Damping lost: moves a1, a3, b1.
    Damper,
}

impl FaultClass {
    /// The three classes.
    pub const ALL: [FaultClass; 3] = [FaultClass::Tyre, FaultClass::Spring, FaultClass::Damper];

    /// The corner with this part at `fraction` of its nominal value.
    pub fn apply(self, nominal: &QuarterCarParams, fraction: f64) -> QuarterCarParams {
        let mut p = *nominal;
        match self {
            FaultClass::Tyre => p.kt_n_per_m *= fraction,
            FaultClass::Spring => p.ks_n_per_m *= fraction,
            FaultClass::Damper => p.bs_ns_per_m *= fraction,
        }
        p
    }
}

/// The relative change of each coefficient when a part of `nominal` halves (Table 5.9's
/// ratio rows, as `|1 - faulty / nominal|`).
pub fn signature(
    nominal: &QuarterCarParams,
    fault: FaultClass,
) -> Result<[f64; COEFFICIENTS], Error> {
    let a = Coefficients::of(nominal)?;
    let b = Coefficients::of(&fault.apply(nominal, 0.5))?;
    let mut s = [0.0; COEFFICIENTS];
    for ((s, x), y) in s.iter_mut().zip(a.0).zip(b.0) {
        *s = (1.0 - y / x).abs();
    }
    Ok(s)
}

/// The fault class whose signature best matches `counts` (cosine similarity of the count
/// vector with each signature), with the similarity; `None` below `min_counts` resets.
///
/// ```
/// use itpms_cls::{FaultClass, classify};
/// use itpms_core::model::QuarterCarParams;
/// let nominal = QuarterCarParams::default();
/// // Resets in a1, a3 and b1: the damper.
/// let (class, score) = classify(&[40, 0, 38, 2, 41, 0], &nominal, 10).unwrap();
/// assert_eq!(class, FaultClass::Damper);
/// assert!(score > 0.9);
/// assert!(classify(&[1, 0, 0, 0, 0, 0], &nominal, 10).is_none());
/// ```
pub fn classify(
    counts: &[u32; COEFFICIENTS],
    nominal: &QuarterCarParams,
    min_counts: u32,
) -> Option<(FaultClass, f64)> {
    let total: u32 = counts.iter().sum();
    if total < min_counts.max(1) {
        return None;
    }
    let norm = |v: &[f64]| libm::sqrt(v.iter().map(|x| x * x).sum::<f64>());
    let c: [f64; COEFFICIENTS] = counts.map(f64::from);
    let cn = norm(&c);
    let mut best: Option<(FaultClass, f64)> = None;
    for class in FaultClass::ALL {
        let Ok(s) = signature(nominal, class) else {
            continue;
        };
        let score = c.iter().zip(&s).map(|(a, b)| a * b).sum::<f64>() / (cn * norm(&s));
        if score.is_finite() && best.is_none_or(|(_, b)| score > b) {
            best = Some((class, score));
        }
    }
    best
}
