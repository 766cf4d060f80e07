//! A supervisor fed sample by sample, recording what changed and why.

use itpms_core::{Diagnosis, VehicleSample, Wheel};
use itpms_supervisor::Supervisor;
use serde_json::json;

use crate::availability::{Availability, Change};

/// A change of the diagnosis: the tell-tale, the malfunction indication, the finding (kind
/// and wheels) or the set of lost signals.
#[derive(Clone, Debug, PartialEq)]
pub struct DiagnosisChange {
    /// When, s.
    pub t_s: f64,
    /// Whether the tyre-pressure tell-tale is lit.
    pub lamp: bool,
    /// Whether the malfunction indication is lit.
    pub malfunction: bool,
    /// The finding's wheels (`fl`, `fr`, `rl`, `rr`), empty without a finding.
    pub wheels: Vec<String>,
    /// The finding's kind (`puncture`, `diffusion`, ...), if there is a finding.
    pub kind: Option<String>,
    /// The finding's confidence in [0, 1], if there is a finding.
    pub confidence: Option<f64>,
    /// The detectors whose evidence is for the finding.
    pub contributors: Vec<String>,
    /// The signals the signal-health stage reports lost.
    pub lost_signals: Vec<&'static str>,
    /// While the malfunction indication is lit: each detector that is not available, and
    /// why.
    pub why: Vec<(String, String)>,
}

impl DiagnosisChange {
    /// As the JSON line `itpms replay --json` prints.
    pub fn to_json(&self) -> serde_json::Value {
        let why: Vec<_> = self
            .why
            .iter()
            .map(|(n, r)| json!({"detector": n, "reason": r}))
            .collect();
        json!({
            "t": self.t_s, "lamp": self.lamp, "malfunction": self.malfunction,
            "wheels": self.wheels, "kind": self.kind, "confidence": self.confidence,
            "contributors": self.contributors, "lost_signals": self.lost_signals, "why": why,
        })
    }
}

/// A detector's status change that lasted (see [`Availability`]).
#[derive(Clone, Debug, PartialEq)]
pub struct StatusChange {
    /// When the status began, s.
    pub t_s: f64,
    /// The detector's name.
    pub detector: String,
    /// The status's key (`available`, `learning`, `outside_zone`, `missing_signal`,
    /// `data_gap`).
    pub status: &'static str,
    /// The status in words (the missing signal named).
    pub reason: String,
}

impl StatusChange {
    /// As the JSON line `itpms replay --json` prints.
    pub fn to_json(&self) -> serde_json::Value {
        json!({"t": self.t_s, "detector": self.detector, "status": self.status,
            "reason": self.reason})
    }
}

/// What a sample changed.
#[derive(Clone, Debug, PartialEq)]
pub enum Event {
    /// The diagnosis changed.
    Diagnosis(DiagnosisChange),
    /// A detector's status changed and the change lasted.
    Status(StatusChange),
}

/// What in a diagnosis (and the signals lost) is worth a line when it changes.
type Signature = (bool, bool, Option<(String, u8)>, u32);

fn signature(d: &Diagnosis, lost: u32) -> Signature {
    (
        d.tell_tale,
        d.malfunction,
        d.finding.map(|f| (f.kind.to_string(), f.wheels.bits())),
        lost,
    )
}

/// The wheels a diagnosis's finding names (`fl`, `fr`, `rl`, `rr`), none without a finding.
pub fn wheels_of(d: &Diagnosis) -> Vec<String> {
    d.finding
        .map(|f| f.wheels.iter().map(|w: Wheel| w.to_string()).collect())
        .unwrap_or_default()
}

/// The detectors whose evidence is for a diagnosis's finding, by name (`names` in the
/// supervisor's detector order).
pub fn contributors(d: &Diagnosis, names: &[String]) -> Vec<String> {
    d.contributions
        .iter()
        .filter(|c| c.evidence > 0.0)
        .filter_map(|c| names.get(c.detector).cloned())
        .collect()
}

/// A supervisor replaying a drive: each sample in, the changes out, the summary at the end.
pub struct Replay {
    supervisor: Supervisor,
    names: Vec<String>,
    availability: Availability,
    /// The last diagnosis's signature (at first: no lamp, no finding, nothing lost).
    last: Signature,
    /// Added to every sample's time, s (a drive resumed after a stored one).
    offset_s: f64,
    resumed_from_s: Option<f64>,
    samples: u64,
    end_s: f64,
    lamp_at: Option<f64>,
    malfunction_at: Option<f64>,
}

impl Replay {
    /// A replay through `supervisor`, starting at time 0.
    pub fn new(supervisor: Supervisor) -> Self {
        let names = supervisor.detector_names();
        let availability = Availability::new(names.len());
        Replay {
            supervisor,
            names,
            availability,
            last: (false, false, None, 0),
            offset_s: 0.0,
            resumed_from_s: None,
            samples: 0,
            end_s: 0.0,
            lamp_at: None,
            malfunction_at: None,
        }
    }

    /// Continues after a stored drive that ended at `stored_end_s`: this drive's times
    /// start a minute later (the car was parked), as the supervisor's clock expects. No
    /// effect when `stored_end_s` is not positive (no stored drive).
    pub fn resume_after(&mut self, stored_end_s: f64) {
        if stored_end_s > 0.0 && stored_end_s.is_finite() {
            self.offset_s = stored_end_s + 60.0;
            self.resumed_from_s = Some(stored_end_s);
            self.end_s = self.offset_s;
        }
    }

    /// The supervisor.
    pub fn supervisor(&self) -> &Supervisor {
        &self.supervisor
    }

    /// The supervisor, to restore or reset it.
    pub fn supervisor_mut(&mut self) -> &mut Supervisor {
        &mut self.supervisor
    }

    /// The detectors' names, in the supervisor's order.
    pub fn detector_names(&self) -> &[String] {
        &self.names
    }

    /// The time of the last sample (with the resume offset), s.
    pub fn end_s(&self) -> f64 {
        self.end_s
    }

    /// Feeds one sample; appends to `events` the detector status changes that have now
    /// lasted, then the diagnosis change, if there is one.
    pub fn push(&mut self, sample: &VehicleSample<'_>, events: &mut Vec<Event>) {
        self.samples += 1;
        let mut sample = *sample;
        sample.time_s += self.offset_s;
        self.end_s = sample.time_s;
        self.supervisor.update(&sample);
        let d = self.supervisor.diagnosis();
        for change in self.availability.update(d.time_s, &d.contributions) {
            events.push(Event::Status(status_change(&change, &self.names)));
        }
        let lost_set = self.supervisor.lost_signals();
        let sig = signature(d, lost_set.bits());
        if self.last == sig {
            return;
        }
        self.last = sig;
        if d.tell_tale && self.lamp_at.is_none() {
            self.lamp_at = Some(d.time_s);
        }
        if d.malfunction && self.malfunction_at.is_none() {
            self.malfunction_at = Some(d.time_s);
        }
        let contributors = contributors(d, &self.names);
        let why = if d.malfunction {
            Availability::why(&d.contributions, &self.names)
        } else {
            Vec::new()
        };
        events.push(Event::Diagnosis(DiagnosisChange {
            t_s: d.time_s,
            lamp: d.tell_tale,
            malfunction: d.malfunction,
            wheels: wheels_of(d),
            kind: d.finding.map(|f| f.kind.to_string()),
            confidence: d.finding.map(|f| f.confidence),
            contributors,
            lost_signals: lost_set.iter().map(|s| s.name()).collect(),
            why,
        }));
    }

    /// The samples replayed.
    pub fn samples(&self) -> u64 {
        self.samples
    }

    /// When the tell-tale was first lit in this replay, s.
    pub fn lamp_first_lit_s(&self) -> Option<f64> {
        self.lamp_at
    }

    /// Each detector's share of the replayed time in each status, as JSON (one object per
    /// detector: `available`, `learning`, `outside_zone`, `missing_signal`, `data_gap`,
    /// `missing` per signal).
    pub fn shares(&self) -> serde_json::Value {
        self.availability.shares(&self.names)
    }

    /// The replayed time, s.
    pub fn replayed_s(&self) -> f64 {
        self.availability.total_s()
    }

    /// The summary `itpms replay` prints last (inside its `summary` object): samples, the
    /// final lamp and finding, when the lamp and the malfunction indication were first
    /// lit, the replayed time, the drive it resumed from, the detectors' shares. A
    /// [`LogDrive`](crate::LogDrive)'s [`summary_fields`](crate::LogDrive::summary_fields)
    /// join it.
    pub fn summary(&self) -> serde_json::Map<String, serde_json::Value> {
        let d = self.supervisor.diagnosis();
        let v = json!({
            "samples": self.samples,
            "lamp": d.tell_tale, "lamp_first_lit_s": self.lamp_at, "wheels": wheels_of(d),
            "kind": d.finding.map(|f| f.kind.to_string()),
            "malfunction_first_lit_s": self.malfunction_at,
            "replayed_s": self.replayed_s(), "resumed_from_s": self.resumed_from_s,
            "detectors": self.shares(),
        });
        match v {
            serde_json::Value::Object(m) => m,
            _ => serde_json::Map::new(),
        }
    }
}

fn status_change(change: &Change, names: &[String]) -> StatusChange {
    StatusChange {
        t_s: change.t_s,
        detector: names.get(change.detector).cloned().unwrap_or_default(),
        status: change.status.key(),
        reason: change.status.reason(),
    }
}
