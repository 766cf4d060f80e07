//! # itpms-detectors
//!
//! The built-in detectors of itpms and the way to configure a supervisor from a file:
//!
//! - [`Registry`]: tag -> how to build the detector from its parameters. [`Registry::builtin`]
//!   holds every detector crate of itpms; [`Registry::register`] adds a user's own (a type
//!   implementing [`DetectorParams`]); a tag registered twice is an error.
//! - [`Config`]: a TOML or JSON file with the `[vehicle]` (the one description of the car,
//!   the simulator's vehicle-file schema), the supervisor's parameters and a list of
//!   detectors, each a table with its `type` tag and its own tuning (defaults for what is
//!   left out); what a detector expects of a fault on this car is derived from the vehicle.
//!   Unknown or repeated tags, unknown keys and bad values are errors naming the detector and
//!   the field.
//! - [`DEFAULT_CONFIG`]: the default set (radius deviation, load sensitivity, wheel spectrum;
//!   and the force balance's spring and damper faults, which its zone confines to cars with
//!   ride-height sensors and body accelerometers). The model-based detectors (`ct-rls`,
//!   `dt-rls`, `cls`) are registered for cars with a road-input signal; `chassis-spectrum`,
//!   `uio` and `kalman-input` for cars with per-corner chassis accelerometers; `body-mode` (the same faults, less surely) for cars with
//!   body accelerometers and no ride height.
//!
//! With the `typetag` feature, `DetectorConfig` also (de)serialises detector parameters as
//! `Box<dyn DetectorConfig>` by the same tags; its registration runs before `main` and can be
//! dropped by a foreign linker, so the explicit registry stays the way the crate itself uses.
//!
//! ```
//! use itpms_detectors::{Config, Registry};
//!
//! let config = Config::from_toml(
//!     r#"
//!     [vehicle]
//!     curb_mass_kg = 1200.0
//!     front_weight_share = 0.62
//!     [vehicle.tyre]
//!     size = "195/65 R15"
//!     [supervisor.fusion]
//!     rule = "bayesian"
//!     [[detector]]
//!     type = "radius-deviation"
//!     tolerance_share = 0.3
//!     "#,
//! )?;
//! let supervisor = config.build(&Registry::builtin())?;
//! assert_eq!(supervisor.detector_names(), ["radius-deviation"]);
//! assert_eq!(supervisor.fusion().name(), "bayesian");
//!
//! let err = Config::from_toml("[[detector]]\ntype = \"radius-deviation\"\ntolerence = 1")?
//!     .build(&Registry::builtin())
//!     .unwrap_err();
//! assert!(err.to_string().contains("tolerence"));
//! # Ok::<(), itpms_detectors::ConfigError>(())
//! ```

use itpms_body_mode::BodyModeParams;
use itpms_chassis_spectrum::ChassisSpectrumParams;
use itpms_cls::ClsParams;
use itpms_core::{Detector, VehicleDescription};
use itpms_ct_rls::CtParams;
use itpms_dt_rls::DtParams;
use itpms_force_balance::ForceBalanceParams;
use itpms_kalman_input::KalmanInputParams;
use itpms_load_sensitivity::LoadParams;
use itpms_supervisor::{Supervisor, SupervisorParams};
use itpms_uio::UioParams;
use itpms_wheel_spectrum::SpectrumParams;
use itpms_wheel_speed::{BetaParams, RadiusParams};
use serde::Deserialize;
use serde::de::DeserializeOwned;

/// The default configuration file.
pub const DEFAULT_CONFIG: &str = include_str!("../default.toml");

/// What can go wrong building detectors and a supervisor from configuration.
#[derive(Debug, thiserror::Error)]
pub enum ConfigError {
    /// The text is not valid TOML or JSON, or its top level has unknown keys.
    #[error("configuration: {0}")]
    Syntax(String),
    /// A detector entry has no `type` tag.
    #[error("detector {index}: no `type` tag")]
    MissingTag {
        /// Position in the detector list (from 1).
        index: usize,
    },
    /// A detector's tag is not registered.
    #[error("detector {index}: unknown type `{tag}` (registered: {known})")]
    UnknownTag {
        /// Position in the detector list (from 1).
        index: usize,
        /// The tag.
        tag: String,
        /// The registered tags.
        known: String,
    },
    /// The same detector type is configured twice.
    #[error("detector {index}: type `{tag}` is configured twice")]
    DuplicateDetector {
        /// Position of the second one (from 1).
        index: usize,
        /// The tag.
        tag: String,
    },
    /// A tag is registered twice.
    #[error("registry: type `{0}` is registered twice")]
    DuplicateTag(String),
    /// A detector's parameters do not fit its type.
    #[error("detector {index} (`{tag}`): {path}: {message}")]
    Field {
        /// Position in the detector list (from 1).
        index: usize,
        /// The tag.
        tag: String,
        /// The field, as a dotted path.
        path: String,
        /// What is wrong with it.
        message: String,
    },
    /// A detector's parameters are out of range (the message names the field).
    #[error("detector {index} (`{tag}`): {source}")]
    Invalid {
        /// Position in the detector list (from 1).
        index: usize,
        /// The tag.
        tag: String,
        /// The detector's own check.
        source: itpms_core::Error,
    },
    /// The supervisor's parameters are out of range (the message names the field).
    #[error("supervisor: {0}")]
    Supervisor(itpms_core::Error),
    /// The vehicle description is out of range (the message names the field).
    #[error("vehicle: {0}")]
    Vehicle(itpms_core::Error),
}

/// A detector's parameter type that the registry can build from configuration.
pub trait DetectorParams: DeserializeOwned {
    /// The stable tag of the detector in configuration files (its `Detector::name`).
    const TAG: &'static str;
    /// Checks the parameters and builds the detector for `vehicle` (what the detector
    /// expects of a fault on this car is derived from its description).
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error>;
}

impl DetectorParams for RadiusParams {
    const TAG: &'static str = "radius-deviation";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for BetaParams {
    const TAG: &'static str = "beta-comparator";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for LoadParams {
    const TAG: &'static str = "load-sensitivity";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for SpectrumParams {
    const TAG: &'static str = "wheel-spectrum";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for CtParams {
    const TAG: &'static str = "ct-rls";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for DtParams {
    const TAG: &'static str = "dt-rls";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for ClsParams {
    const TAG: &'static str = "cls";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for UioParams {
    const TAG: &'static str = "uio";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for KalmanInputParams {
    const TAG: &'static str = "kalman-input";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for ForceBalanceParams {
    const TAG: &'static str = "force-balance";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for BodyModeParams {
    const TAG: &'static str = "body-mode";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

impl DetectorParams for ChassisSpectrumParams {
    const TAG: &'static str = "chassis-spectrum";
    fn build_detector(
        self,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, itpms_core::Error> {
        Ok(Box::new(self.build_for(vehicle)?))
    }
}

/// How a registry builds one detector from its parameters (a JSON value with the tag
/// removed); errors are `(path, message)` for fields, or the detector's own check.
type BuildFn = fn(serde_json::Value, &VehicleDescription) -> Result<Box<dyn Detector>, BuildError>;

enum BuildError {
    Field(String, String),
    Invalid(itpms_core::Error),
}

fn build_from<P: DetectorParams>(
    value: serde_json::Value,
    vehicle: &VehicleDescription,
) -> Result<Box<dyn Detector>, BuildError> {
    let params: P = serde_path_to_error::deserialize(value).map_err(|e| {
        let path = e.path().to_string();
        BuildError::Field(path, e.into_inner().to_string())
    })?;
    params.build_detector(vehicle).map_err(BuildError::Invalid)
}

/// Detector tags and how to build them.
#[derive(Clone, Default)]
pub struct Registry {
    entries: Vec<(&'static str, BuildFn)>,
}

impl std::fmt::Debug for Registry {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_list().entries(self.tags()).finish()
    }
}

impl Registry {
    /// An empty registry.
    pub fn new() -> Self {
        Registry::default()
    }

    /// Every built-in detector.
    pub fn builtin() -> Self {
        let mut r = Registry::new();
        // The built-in tags are distinct, so these cannot fail.
        let _ = r.register::<RadiusParams>();
        let _ = r.register::<BetaParams>();
        let _ = r.register::<LoadParams>();
        let _ = r.register::<SpectrumParams>();
        let _ = r.register::<CtParams>();
        let _ = r.register::<DtParams>();
        let _ = r.register::<ClsParams>();
        let _ = r.register::<ChassisSpectrumParams>();
        let _ = r.register::<UioParams>();
        let _ = r.register::<KalmanInputParams>();
        let _ = r.register::<ForceBalanceParams>();
        let _ = r.register::<BodyModeParams>();
        r
    }

    /// Registers detector parameters `P` under `P::TAG`; a tag already registered is an
    /// error.
    pub fn register<P: DetectorParams>(&mut self) -> Result<&mut Self, ConfigError> {
        if self.entries.iter().any(|(t, _)| *t == P::TAG) {
            return Err(ConfigError::DuplicateTag(P::TAG.into()));
        }
        self.entries.push((P::TAG, build_from::<P>));
        Ok(self)
    }

    /// The registered tags, in registration order.
    pub fn tags(&self) -> Vec<&'static str> {
        self.entries.iter().map(|(t, _)| *t).collect()
    }

    /// Builds detector number `index` (from 1, for messages) from its table, for `vehicle`.
    fn build(
        &self,
        index: usize,
        mut table: serde_json::Value,
        vehicle: &VehicleDescription,
    ) -> Result<Box<dyn Detector>, ConfigError> {
        let tag = match table.as_object_mut().and_then(|m| m.remove("type")) {
            Some(serde_json::Value::String(s)) => s,
            _ => return Err(ConfigError::MissingTag { index }),
        };
        let Some((_, build)) = self.entries.iter().find(|(t, _)| *t == tag) else {
            return Err(ConfigError::UnknownTag {
                index,
                tag,
                known: self.tags().join(", "),
            });
        };
        build(table, vehicle).map_err(|e| match e {
            BuildError::Field(path, message) => ConfigError::Field {
                index,
                tag: tag.clone(),
                path: if path == "." { "(table)".into() } else { path },
                message,
            },
            BuildError::Invalid(source) => ConfigError::Invalid {
                index,
                tag: tag.clone(),
                source,
            },
        })
    }
}

/// A configuration file: the vehicle, the supervisor's parameters and the detectors.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// The vehicle (the schema of the simulator's vehicle file): what the supervisor and
    /// every detector know of the car; the default vehicle when left out.
    #[serde(default)]
    pub vehicle: VehicleDescription,
    /// The supervisor's parameters.
    #[serde(default)]
    pub supervisor: SupervisorParams,
    /// The detectors, each a table with its `type` and its parameters, in order.
    #[serde(default)]
    pub detector: Vec<serde_json::Value>,
}

impl Config {
    /// The default configuration ([`DEFAULT_CONFIG`]).
    pub fn default_set() -> Result<Self, ConfigError> {
        Config::from_toml(DEFAULT_CONFIG)
    }

    /// Parses TOML.
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        toml::from_str(text).map_err(|e| ConfigError::Syntax(e.to_string().trim_end().into()))
    }

    /// Parses JSON.
    pub fn from_json(text: &str) -> Result<Self, ConfigError> {
        serde_json::from_str(text).map_err(|e| ConfigError::Syntax(e.to_string()))
    }

    /// Reads a file: JSON if its name ends in `.json`, else TOML.
    pub fn from_file(path: &std::path::Path) -> Result<Self, ConfigError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| ConfigError::Syntax(format!("{}: {e}", path.display())))?;
        let parsed = if path.extension().is_some_and(|e| e == "json") {
            Config::from_json(&text)
        } else {
            Config::from_toml(&text)
        };
        parsed.map_err(|e| match e {
            ConfigError::Syntax(m) => ConfigError::Syntax(format!("{}: {m}", path.display())),
            other => other,
        })
    }

    /// Builds the detectors with `registry`, in order.
    pub fn detectors(&self, registry: &Registry) -> Result<Vec<Box<dyn Detector>>, ConfigError> {
        let mut out: Vec<Box<dyn Detector>> = Vec::with_capacity(self.detector.len());
        for (i, table) in self.detector.iter().enumerate() {
            let d = registry.build(i + 1, table.clone(), &self.vehicle)?;
            if out.iter().any(|e| e.name() == d.name()) {
                return Err(ConfigError::DuplicateDetector {
                    index: i + 1,
                    tag: d.name().into(),
                });
            }
            out.push(d);
        }
        Ok(out)
    }

    /// Builds the supervisor with its detectors, for the configured vehicle.
    pub fn build(&self, registry: &Registry) -> Result<Supervisor, ConfigError> {
        self.vehicle.check().map_err(ConfigError::Vehicle)?;
        let detectors = self.detectors(registry)?;
        Supervisor::for_vehicle(self.supervisor, &self.vehicle, detectors)
            .map_err(ConfigError::Supervisor)
    }

    /// This configuration for `vehicle` instead of its own `[vehicle]` section; an error if
    /// it has one (the car is described once).
    pub fn with_vehicle(mut self, vehicle: VehicleDescription) -> Result<Self, ConfigError> {
        if self.vehicle != VehicleDescription::default() && self.vehicle != vehicle {
            return Err(ConfigError::Syntax(
                "the vehicle is described twice: in the configuration's [vehicle] section and \
                 in the vehicle file; give it once"
                    .into(),
            ));
        }
        self.vehicle = vehicle;
        Ok(self)
    }
}

/// Detector parameters as typetag trait objects (feature `typetag`): the same tags as the
/// registry, for applications that keep detector configuration as `Box<dyn DetectorConfig>`.
#[cfg(feature = "typetag")]
#[typetag::serde(tag = "type")]
pub trait DetectorConfig: std::fmt::Debug {
    /// Checks the parameters and builds the detector for `vehicle`.
    fn build(&self, vehicle: &VehicleDescription) -> Result<Box<dyn Detector>, itpms_core::Error>;
}

#[cfg(feature = "typetag")]
macro_rules! typetag_impl {
    ($t:ty, $tag:literal) => {
        #[typetag::serde(name = $tag)]
        impl DetectorConfig for $t {
            fn build(
                &self,
                vehicle: &VehicleDescription,
            ) -> Result<Box<dyn Detector>, itpms_core::Error> {
                (*self).build_detector(vehicle)
            }
        }
    };
}

#[cfg(feature = "typetag")]
typetag_impl!(RadiusParams, "radius-deviation");
#[cfg(feature = "typetag")]
typetag_impl!(BetaParams, "beta-comparator");
#[cfg(feature = "typetag")]
typetag_impl!(LoadParams, "load-sensitivity");
#[cfg(feature = "typetag")]
typetag_impl!(SpectrumParams, "wheel-spectrum");
#[cfg(feature = "typetag")]
typetag_impl!(CtParams, "ct-rls");
#[cfg(feature = "typetag")]
typetag_impl!(DtParams, "dt-rls");
#[cfg(feature = "typetag")]
typetag_impl!(ClsParams, "cls");
#[cfg(feature = "typetag")]
typetag_impl!(ChassisSpectrumParams, "chassis-spectrum");
#[cfg(feature = "typetag")]
typetag_impl!(ForceBalanceParams, "force-balance");
#[cfg(feature = "typetag")]
typetag_impl!(BodyModeParams, "body-mode");
#[cfg(feature = "typetag")]
typetag_impl!(UioParams, "uio");
#[cfg(feature = "typetag")]
typetag_impl!(KalmanInputParams, "kalman-input");
