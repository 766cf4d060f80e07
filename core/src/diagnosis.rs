//! [`Diagnosis`]: the one fused answer the supervisor gives.

use alloc::vec::Vec;
use core::fmt;

use serde::{Deserialize, Serialize};

use crate::evidence::Unavailable;
use crate::wheel::WheelSet;

/// The kind of a finding.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum FaultKind {
    /// Fast pressure loss in one or more tyres.
    Puncture,
    /// Slow pressure loss, typically all four tyres.
    Diffusion,
    /// Weaker suspension spring.
    Spring,
    /// Weaker damper.
    Damper,
    /// Added or removed load: not a fault, reported so that nobody mistakes it for one.
    LoadChange,
    /// The system cannot work (too little valid evidence, sensor fault).
    Malfunction,
}

impl FaultKind {
    /// The snake-case name used in files and reports.
    pub const fn name(self) -> &'static str {
        match self {
            FaultKind::Puncture => "puncture",
            FaultKind::Diffusion => "diffusion",
            FaultKind::Spring => "spring",
            FaultKind::Damper => "damper",
            FaultKind::LoadChange => "load_change",
            FaultKind::Malfunction => "malfunction",
        }
    }

    /// Whether the kind lights the tyre-pressure tell-tale.
    pub const fn is_tyre_fault(self) -> bool {
        matches!(self, FaultKind::Puncture | FaultKind::Diffusion)
    }
}

impl fmt::Display for FaultKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A decided finding: which wheel(s), what kind, how large, how sure, since when.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Finding {
    /// What was found.
    pub kind: FaultKind,
    /// The wheels it concerns.
    pub wheels: WheelSet,
    /// Estimated relative change of the physical quantity (-0.2 = 20 % pressure loss), NaN
    /// when no detector gave a magnitude.
    pub magnitude: f64,
    /// The lower end of the magnitude's 90 % interval (NaN when no magnitude).
    pub magnitude_low: f64,
    /// The upper end of the magnitude's 90 % interval (NaN when no magnitude).
    pub magnitude_high: f64,
    /// Confidence in [0, 1].
    pub confidence: f64,
    /// Time the finding was first decided, s.
    pub since_s: f64,
}

/// How one detector contributed to a diagnosis: the "why".
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contribution {
    /// Index of the detector in the supervisor's list.
    pub detector: usize,
    /// Operating-zone membership this tick, in [0, 1].
    pub membership: f64,
    /// The detector's own quality this tick, in [0, 1].
    pub quality: f64,
    /// The weight fusion gave it (membership x quality), in [0, 1].
    pub weight: f64,
    /// Its accumulated evidence for the current finding (0 when none).
    pub evidence: f64,
    /// Why it was unavailable this tick, if it was.
    pub unavailable: Option<Unavailable>,
}

/// The supervisor's output for one tick.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Diagnosis {
    /// Time of the tick, s.
    pub time_s: f64,
    /// Whether the tyre-pressure tell-tale is lit (latched until a reset).
    pub tell_tale: bool,
    /// Whether the malfunction indication is lit.
    pub malfunction: bool,
    /// The current finding, if any.
    pub finding: Option<Finding>,
    /// Per-detector contributions, in the supervisor's detector order.
    pub contributions: Vec<Contribution>,
}

impl Diagnosis {
    /// A diagnosis with nothing found, room for `detectors` contributions and no lamp lit.
    pub fn empty(detectors: usize) -> Self {
        Diagnosis {
            time_s: f64::NAN,
            tell_tale: false,
            malfunction: false,
            finding: None,
            contributions: Vec::with_capacity(detectors),
        }
    }
}
