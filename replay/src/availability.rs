//! Why a replay sees what it sees: each detector's status on every tick (available,
//! learning, outside its zone, missing a signal, a gap in the data), the changes that last,
//! and each status's share of the replayed time.

use std::collections::BTreeMap;

use itpms_core::{Contribution, Unavailable};
use serde_json::json;

/// A detector's status on one tick.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Status {
    /// It gave evidence.
    Available,
    /// Learning its reference after a reset.
    Learning,
    /// Outside its operating zone (or its conditions, or too little excitation).
    OutsideZone,
    /// A signal it needs is not fitted, invalid or stale (the reason says which).
    MissingSignal {
        /// The signal's name.
        signal: &'static str,
        /// The reason as the detector gave it.
        reason: String,
    },
    /// The time did not advance or jumped.
    DataGap,
}

impl Status {
    /// The status of a contribution.
    pub fn of(c: &Contribution) -> Self {
        match c.unavailable {
            Some(
                u @ (Unavailable::MissingSignal(s)
                | Unavailable::InvalidSignal(s)
                | Unavailable::StaleSignal(s)),
            ) => Status::MissingSignal {
                signal: s.name(),
                reason: u.to_string(),
            },
            Some(Unavailable::Learning) => Status::Learning,
            Some(Unavailable::InsufficientExcitation | Unavailable::OutsideConditions) => {
                Status::OutsideZone
            }
            Some(Unavailable::TimeGap | Unavailable::TimeNotIncreasing) => Status::DataGap,
            None if c.membership <= 0.0 => Status::OutsideZone,
            None => Status::Available,
        }
    }

    /// Its name in JSON.
    pub fn key(&self) -> &'static str {
        match self {
            Status::Available => "available",
            Status::Learning => "learning",
            Status::OutsideZone => "outside_zone",
            Status::MissingSignal { .. } => "missing_signal",
            Status::DataGap => "data_gap",
        }
    }

    /// What it means, in words.
    pub fn reason(&self) -> String {
        match self {
            Status::Available => "available".into(),
            Status::Learning => "learning its reference".into(),
            Status::OutsideZone => "outside its operating zone".into(),
            Status::MissingSignal { reason, .. } => reason.clone(),
            Status::DataGap => "a gap in the data".into(),
        }
    }

    /// Whether a change to or from this status is worth a line of its own (an unavailable
    /// signal, learning, a data gap: not the everyday comings and goings of a zone).
    fn notable(&self) -> bool {
        !matches!(self, Status::Available | Status::OutsideZone)
    }
}

/// A status change that lasted.
#[derive(Clone, Debug, PartialEq)]
pub struct Change {
    /// When it began, s.
    pub t_s: f64,
    /// The detector's index.
    pub detector: usize,
    /// The new status.
    pub status: Status,
}

/// How long a status must last to be reported, s.
const HOLD_S: f64 = 5.0;

#[derive(Clone, Debug, Default)]
struct Track {
    /// Time in each status, s: available, learning, outside zone, missing signal, data gap.
    time_s: [f64; 5],
    /// Time missing each signal, s.
    missing_s: BTreeMap<&'static str, f64>,
    current: Option<(Status, f64)>,
    reported: Option<Status>,
}

/// Each detector's status over a replay.
#[derive(Clone, Debug)]
pub struct Availability {
    tracks: Vec<Track>,
    last_t_s: f64,
    total_s: f64,
}

fn slot(s: &Status) -> usize {
    match s {
        Status::Available => 0,
        Status::Learning => 1,
        Status::OutsideZone => 2,
        Status::MissingSignal { .. } => 3,
        Status::DataGap => 4,
    }
}

impl Availability {
    /// For `detectors` detectors.
    pub fn new(detectors: usize) -> Self {
        Availability {
            tracks: vec![Track::default(); detectors],
            last_t_s: f64::NAN,
            total_s: 0.0,
        }
    }

    /// Takes one tick's contributions; returns the notable changes that have now lasted
    /// [`HOLD_S`] (a detector's missing signal, learning, a data gap, and their end).
    pub fn update(&mut self, t_s: f64, contributions: &[Contribution]) -> Vec<Change> {
        let dt = t_s - self.last_t_s;
        let dt = if dt.is_finite() && dt > 0.0 && dt < 1.0 {
            dt
        } else {
            0.0
        };
        self.last_t_s = t_s;
        self.total_s += dt;
        let mut changes = Vec::new();
        for c in contributions {
            let Some(track) = self.tracks.get_mut(c.detector) else {
                continue;
            };
            let status = Status::of(c);
            if let Some(t) = track.time_s.get_mut(slot(&status)) {
                *t += dt;
            }
            if let Status::MissingSignal { signal, .. } = &status {
                *track.missing_s.entry(signal).or_default() += dt;
            }
            let since = match &track.current {
                Some((s, since)) if *s == status => *since,
                _ => {
                    track.current = Some((status.clone(), t_s));
                    t_s
                }
            };
            let lasted = t_s - since >= HOLD_S;
            let changed = track.reported.as_ref() != Some(&status);
            let worth = status.notable() || track.reported.as_ref().is_some_and(Status::notable);
            if lasted && changed {
                if worth {
                    changes.push(Change {
                        t_s: since,
                        detector: c.detector,
                        status: status.clone(),
                    });
                }
                track.reported = Some(status);
            }
        }
        changes
    }

    /// The detectors' current statuses, for the ones not available (the malfunction's
    /// "why").
    pub fn why(contributions: &[Contribution], names: &[String]) -> Vec<(String, String)> {
        contributions
            .iter()
            .filter_map(|c| {
                let s = Status::of(c);
                (s != Status::Available).then(|| {
                    (
                        names.get(c.detector).cloned().unwrap_or_default(),
                        s.reason(),
                    )
                })
            })
            .collect()
    }

    /// Each detector's share of the replayed time in each status, as JSON.
    pub fn shares(&self, names: &[String]) -> serde_json::Value {
        let total = self.total_s.max(f64::MIN_POSITIVE);
        let rows: Vec<_> = self
            .tracks
            .iter()
            .enumerate()
            .map(|(i, t)| {
                let share = |k: usize| t.time_s.get(k).map_or(0.0, |s| s / total);
                let missing: serde_json::Map<String, serde_json::Value> = t
                    .missing_s
                    .iter()
                    .map(|(k, v)| ((*k).to_string(), json!(v / total)))
                    .collect();
                json!({
                    "detector": names.get(i).cloned().unwrap_or_default(),
                    "available": share(0), "learning": share(1), "outside_zone": share(2),
                    "missing_signal": share(3), "data_gap": share(4), "missing": missing,
                })
            })
            .collect();
        json!(rows)
    }

    /// The replayed time, s.
    pub fn total_s(&self) -> f64 {
        self.total_s
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use itpms_core::SignalId;

    fn c(detector: usize, unavailable: Option<Unavailable>) -> Contribution {
        Contribution {
            detector,
            membership: 1.0,
            quality: 1.0,
            weight: 1.0,
            evidence: 0.0,
            unavailable,
        }
    }

    #[test]
    fn a_lasting_missing_signal_is_reported_once_and_its_end_too() {
        let mut a = Availability::new(1);
        let mut seen = Vec::new();
        let missing = Some(Unavailable::MissingSignal(SignalId::YawRate));
        for k in 0..2000 {
            let t = k as f64 * 0.01;
            let u = if (3.0..12.0).contains(&t) {
                missing
            } else {
                None
            };
            seen.extend(a.update(t, &[c(0, u)]));
        }
        assert_eq!(seen.len(), 2, "{seen:?}");
        assert!((seen[0].t_s - 3.0).abs() < 0.02);
        assert!(matches!(
            seen[0].status,
            Status::MissingSignal {
                signal: "yaw_rate",
                ..
            }
        ));
        assert_eq!(seen[1].status, Status::Available);
        let shares = a.shares(&["d".into()]);
        let share = shares[0]["missing_signal"].as_f64().unwrap_or(0.0);
        assert!((share - 9.0 / 20.0).abs() < 0.01, "{shares}");
        // A short flicker is not reported.
        let mut b = Availability::new(1);
        let mut seen = Vec::new();
        for k in 0..1000 {
            let t = k as f64 * 0.01;
            let u = if (3.0..4.0).contains(&t) {
                missing
            } else {
                None
            };
            seen.extend(b.update(t, &[c(0, u)]));
        }
        assert!(seen.is_empty(), "{seen:?}");
    }
}
