//! A bank of parameter Kalman filters, each tuned for one fault (thesis 5.4.5's proposal).

use itpms_core::Error;
use itpms_core::estimation::ParameterKalman;
use itpms_core::model::{COEFFICIENTS, QuarterCarParams};
use nalgebra::SVector;

use crate::cautious::{Cautious, CautiousParams};
use crate::signature::{FaultClass, signature};

/// Numbers in a [`KalmanBank`] snapshot.
pub const BANK_PARTS: usize = 4 * (COEFFICIENTS + COEFFICIENTS * COEFFICIENTS) + 4;

/// Cautious parameter Kalman filters, one for "no fault" (no drift) and one per fault class
/// that lets only the parameters its fault moves drift (random-walk variance
/// `drift * signature^2` per update, scaled by the squared safe value), and the power of
/// each one's prediction errors. The filter whose fault is present follows the data; those
/// that cannot explain it predict worse. Since the spring's parameters are a subset of the
/// tyre's, a richer model always fits at least as well: the verdict is the most
/// parsimonious filter (none, spring, damper, tyre) whose error power is within
/// `1 + margin` of the best.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KalmanBank {
    filters: [Cautious<ParameterKalman<COEFFICIENTS>>; 4],
    error_power: [f64; 4],
    memory: f64,
    margin: f64,
}

impl KalmanBank {
    /// A bank around the safe set `safe` (scaled units) of the corner `nominal`; `drift` is
    /// the relative random-walk variance per update of a parameter its fault moves fully,
    /// `rv` the equation-error variance, `memory` the number of updates the error powers
    /// average over, `margin` the parsimony margin.
    pub fn new(
        nominal: &QuarterCarParams,
        safe: SVector<f64, COEFFICIENTS>,
        drift: f64,
        rv: f64,
        memory: f64,
        margin: f64,
        cautious: CautiousParams,
    ) -> Result<Self, Error> {
        Error::check_positive("drift", drift)?;
        Error::check_range("memory", memory, 1.0, 1e9)?;
        Error::check_range("margin", margin, 0.0, 100.0)?;
        let make =
            |class: Option<FaultClass>| -> Result<Cautious<ParameterKalman<COEFFICIENTS>>, Error> {
                let sig = match class {
                    Some(c) => signature(nominal, c)?,
                    None => [0.0; COEFFICIENTS],
                };
                let mut rw = SVector::<f64, COEFFICIENTS>::zeros();
                for ((r, s), t) in rw.iter_mut().zip(sig).zip(safe.iter()) {
                    *r = drift * s * s * t * t;
                }
                let p0 = cautious.reset_variance;
                Cautious::new(
                    ParameterKalman::with_drift(safe, p0, rw, rv)?,
                    safe,
                    cautious,
                )
            };
        Ok(KalmanBank {
            filters: [
                make(None)?,
                make(Some(FaultClass::Spring))?,
                make(Some(FaultClass::Damper))?,
                make(Some(FaultClass::Tyre))?,
            ],
            error_power: [0.0; 4],
            memory,
            margin,
        })
    }

    /// One update of every filter with regressor `phi` and target `y`.
    pub fn update(&mut self, phi: &SVector<f64, COEFFICIENTS>, y: f64) {
        let a = 1.0 / self.memory;
        for (f, power) in self.filters.iter_mut().zip(self.error_power.iter_mut()) {
            let e = f.update(phi, y);
            if e.is_finite() {
                *power += a * (e * e - *power);
            }
        }
    }

    fn slot(class: Option<FaultClass>) -> usize {
        match class {
            None => 0,
            Some(FaultClass::Spring) => 1,
            Some(FaultClass::Damper) => 2,
            Some(FaultClass::Tyre) => 3,
        }
    }

    /// The filter tuned for `class` (`None`: the no-fault filter).
    pub fn filter(
        &self,
        class: Option<FaultClass>,
    ) -> Option<&Cautious<ParameterKalman<COEFFICIENTS>>> {
        self.filters.get(Self::slot(class))
    }

    /// The recent prediction-error power of the filter tuned for `class`.
    pub fn error_power(&self, class: Option<FaultClass>) -> f64 {
        self.error_power
            .get(Self::slot(class))
            .copied()
            .unwrap_or(f64::NAN)
    }

    /// The state (each filter's estimate and covariance, the error powers), for snapshots.
    pub fn to_parts(&self) -> [f64; BANK_PARTS] {
        let mut out = [0.0; BANK_PARTS];
        let values = self
            .filters
            .iter()
            .flat_map(|f| {
                let e = f.estimator();
                e.theta()
                    .iter()
                    .chain(e.covariance().iter())
                    .copied()
                    .collect::<alloc::vec::Vec<f64>>()
            })
            .chain(self.error_power);
        for (o, v) in out.iter_mut().zip(values) {
            *o = v;
        }
        out
    }

    /// Restores what [`KalmanBank::to_parts`] wrote into a bank built with the same settings.
    pub fn restore_parts(&mut self, parts: &[f64; BANK_PARTS]) -> Result<(), Error> {
        let mut next = *self;
        let mut it = parts.iter().copied();
        for f in next.filters.iter_mut() {
            let theta = SVector::<f64, COEFFICIENTS>::from_iterator(it.by_ref().take(COEFFICIENTS));
            let p = nalgebra::SMatrix::<f64, COEFFICIENTS, COEFFICIENTS>::from_iterator(
                it.by_ref().take(COEFFICIENTS * COEFFICIENTS),
            );
            f.estimator_mut().set(theta, p)?;
        }
        for (e, v) in next.error_power.iter_mut().zip(it) {
            if !(v.is_finite() && v >= 0.0) {
                return Err(Error::InvalidParameter {
                    name: "bank_error_power",
                    value: v,
                    reason: "must be a finite power",
                });
            }
            *e = v;
        }
        *self = next;
        Ok(())
    }

    /// The verdict (`None`: no fault) and the ratio of the no-fault filter's error power to
    /// the best one's (how strongly the data ask for a fault).
    pub fn verdict(&self) -> (Option<FaultClass>, f64) {
        let best = self
            .error_power
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let order = [
            None,
            Some(FaultClass::Spring),
            Some(FaultClass::Damper),
            Some(FaultClass::Tyre),
        ];
        let chosen = order
            .into_iter()
            .find(|&c| self.error_power(c) <= (1.0 + self.margin) * best)
            .flatten();
        (chosen, self.error_power(None) / best)
    }
}
