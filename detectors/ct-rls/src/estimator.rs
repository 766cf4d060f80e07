//! The continuous-time estimator: the state-variable filter's regression fed to a recursive
//! estimator.

use itpms_core::estimation::ParameterEstimator;
use itpms_core::model::{COEFFICIENTS, Coefficients, ContinuousRegressor, Instruments};
use serde::{Deserialize, Serialize};

/// How the estimator weighs the regression.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// Recursive least squares on the filtered derivatives (thesis 5.2.2): biased when the
    /// measured acceleration is noisy, since the noise is in the regressors too.
    LeastSquares,
    /// Recursive instrumental variables with an auxiliary model (Young's refined method):
    /// the instruments are the filtered derivatives of the current estimate's noise-free
    /// response to the road, refreshed every `refresh_updates` updates.
    InstrumentalVariable {
        /// Updates between refreshes of the auxiliary model.
        refresh_updates: u32,
    },
}

/// Continuous-time estimation of the quarter car's coefficients (Young's method, thesis
/// 5.2.2): the prefilter runs on every sample ([`CtEstimator::filter`]) and the estimator
/// takes a regression equation whenever asked ([`CtEstimator::update`]), so the estimation
/// rate is free of the sensor rate.
///
/// ```
/// use itpms_core::estimation::Rls;
/// use itpms_core::model::{Coefficients, QuarterCarParams};
/// use itpms_ct_rls::CtEstimator;
/// use itpms_sim::rig::{NoiseColour, Rig, RigConfig};
///
/// let mut cfg = RigConfig::thesis_tyre_trial(50.0, 3000, 1);
/// cfg.end = cfg.start; // no fault
/// cfg.noise_colour = NoiseColour::White;
/// let nominal = Coefficients::of(&cfg.start)?;
/// let mut est = CtEstimator::new(30.0, |theta0| Rls::new(theta0, 1e3, 0.999), &nominal)?;
/// let h = cfg.fine_step_s();
/// for p in Rig::new(cfg)? {
///     est.filter(p.road_m, p.accel_mps2, h);
///     if p.measurement && p.time_s > 5.0 {
///         est.update();
///     }
/// }
/// let c = est.coefficients();
/// assert!((c.0[3] / nominal.0[3] - 1.0).abs() < 0.02);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CtEstimator<E> {
    regressor: ContinuousRegressor,
    estimator: E,
    instruments: Option<Instruments>,
    refresh_updates: u32,
    since_refresh: u32,
}

impl<E: ParameterEstimator<COEFFICIENTS>> CtEstimator<E> {
    /// An estimator with prefilter pole `lambda` (rad/s) whose recursive estimator `build`
    /// makes from the scaled starting parameters (`start`, usually the nominal corner).
    pub fn new<F>(lambda: f64, build: F, start: &Coefficients) -> Result<Self, itpms_core::Error>
    where
        F: FnOnce(nalgebra::SVector<f64, COEFFICIENTS>) -> Result<E, itpms_core::Error>,
    {
        let regressor = ContinuousRegressor::new(lambda)?;
        let estimator = build(regressor.scaled(start))?;
        Ok(CtEstimator {
            regressor,
            estimator,
            instruments: None,
            refresh_updates: 0,
            since_refresh: 0,
        })
    }

    /// The same estimator with instrumental variables (see [`Method`]), the auxiliary model
    /// starting from `start`; an error if `start` is not a physical corner.
    pub fn with_method(
        mut self,
        method: Method,
        start: &Coefficients,
    ) -> Result<Self, itpms_core::Error> {
        match method {
            Method::LeastSquares => self.instruments = None,
            Method::InstrumentalVariable { refresh_updates } => {
                self.instruments = Some(Instruments::new(start, self.regressor.lambda())?.ok_or(
                    itpms_core::Error::InvalidParameter {
                        name: "start",
                        value: f64::NAN,
                        reason: "the starting coefficients are not those of a corner",
                    },
                )?);
                self.refresh_updates = refresh_updates.max(1);
            }
        }
        Ok(self)
    }

    /// Advances the prefilter to the samples `u` (road input, m) and `y` (chassis
    /// acceleration, m/s^2), `dt_s` after the previous ones.
    pub fn filter(&mut self, u: f64, y: f64, dt_s: f64) {
        if !(u.is_finite() && y.is_finite()) {
            return;
        }
        self.regressor.step(u, y, dt_s);
        if let Some(inst) = &mut self.instruments {
            inst.step(u, dt_s);
        }
    }

    /// Takes one regression equation at the current instant; returns the scaled prediction
    /// error (NaN if the estimator ignored it).
    pub fn update(&mut self) -> f64 {
        let phi = self.regressor.regressor();
        let target = self.regressor.target();
        let Some(inst) = &mut self.instruments else {
            return self.estimator.update(&phi, target);
        };
        let zeta = inst.vector(&self.regressor);
        let err = self.estimator.update_instrumental(&phi, &zeta, target);
        self.since_refresh += 1;
        if self.since_refresh >= self.refresh_updates {
            self.since_refresh = 0;
            let c = self.regressor.unscale(self.estimator.theta());
            inst.set_model(&c);
        }
        err
    }

    /// The current estimate.
    pub fn coefficients(&self) -> Coefficients {
        self.regressor.unscale(self.estimator.theta())
    }

    /// The prefilter and its scaling.
    pub fn regressor(&self) -> &ContinuousRegressor {
        &self.regressor
    }

    /// The recursive estimator (scaled parameters).
    pub fn estimator(&self) -> &E {
        &self.estimator
    }

    /// The recursive estimator, to reset or set (scaled parameters).
    pub fn estimator_mut(&mut self) -> &mut E {
        &mut self.estimator
    }

    /// Restarts the prefilter (after a gap in the data); the estimate is kept.
    pub fn restart_filter(&mut self) {
        self.regressor.reset();
        if let Some(inst) = &mut self.instruments {
            inst.reset();
        }
    }
}
