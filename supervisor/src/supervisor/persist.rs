//! The supervisor's snapshot body, format 4, and how formats 1 to 3 are read.
//!
//! In order: the detectors (count; each one's name, version and state), the fusion rule
//! (name, state), the tell-tale and the malfunction indication, the latched and the
//! reported finding, the context state, the malfunction timers, the diffusion
//! confirmation, the last tick's time, the load-change event, the accumulated evidence and
//! the magnitudes. Format 2 added the relearning state, the tick period, the clock anomaly,
//! the sensor-fault timer and the signal-health state; format 3 the suspect deflation
//! evidence per detector; format 4 the signals seen and how long each has been missing, and
//! the bus clock's lag.

use alloc::vec;
use alloc::vec::Vec;

use itpms_core::{
    ByHypothesis, Error, FaultKind, Finding, Hypothesis, Magnitude, PerWheel, SignalSet, WheelSet,
};

use super::Supervisor;
use crate::context::CONTEXT_STATE_LEN;
use crate::decision::{DecisionState, LoadState};
use crate::fusion::PerWheelHypothesis;
use crate::health::{HEALTH_STATE_LEN, SignalHealth};
use crate::malfunction::{ClockState, MalfunctionState, PRESENCE_STATE_LEN, SignalPresence};
use crate::snapshot::{SnapshotReader, SnapshotWriter};
use crate::weighting::{Magnitudes, zero_table};

/// The most detectors a snapshot may hold (a bound on what a corrupt count allocates).
const MAX_DETECTORS: u64 = 256;

/// The detectors' part of a snapshot, matched to a supervisor's detectors by name.
struct Stored<'a> {
    /// Per detector of the supervisor, its state in the snapshot (`None`: not held).
    states: Vec<Option<&'a [u8]>>,
    /// Per detector of the supervisor, its place among the snapshot's detectors.
    index: Vec<Option<usize>>,
    /// How many detectors the snapshot holds.
    count: usize,
}

impl Stored<'_> {
    /// Whether the snapshot holds exactly the supervisor's detectors, in its order.
    fn same_set(&self) -> bool {
        self.count == self.index.len() && self.index.iter().enumerate().all(|(i, j)| *j == Some(i))
    }
}

/// Everything a snapshot holds besides the detectors' and the fusion rule's own states, read
/// and checked before anything changes.
struct Body {
    malfunction: MalfunctionState,
    decisions: DecisionState,
    reported: Option<Finding>,
    context: [f64; CONTEXT_STATE_LEN],
    clock: ClockState,
    accumulated: Vec<PerWheelHypothesis>,
    magnitudes: Vec<Magnitudes>,
    health: SignalHealth,
    presence: SignalPresence,
}

impl Body {
    /// The per-detector tables put in the supervisor's order (`index` from [`Stored`]): a
    /// detector the snapshot does not hold has accumulated nothing.
    fn matched(mut self, index: &[Option<usize>]) -> Body {
        fn pick<T: Clone>(from: &[T], index: &[Option<usize>], none: T) -> Vec<T> {
            index
                .iter()
                .map(|j| {
                    j.and_then(|j| from.get(j))
                        .cloned()
                        .unwrap_or_else(|| none.clone())
                })
                .collect()
        }
        self.accumulated = pick(&self.accumulated, index, zero_table());
        self.magnitudes = pick(
            &self.magnitudes,
            index,
            PerWheel::splat(ByHypothesis([None; Hypothesis::COUNT])),
        );
        self.decisions.load.suspect = pick(&self.decisions.load.suspect, index, WheelSet::EMPTY);
        self
    }
}

impl Supervisor {
    /// The supervisor's state with every detector's learned state and the lamp state:
    /// versioned, checksummed bytes for the host application to store (at ignition off).
    pub fn snapshot(&self) -> Vec<u8> {
        let mut w = SnapshotWriter::new();
        w.u64(self.detectors.len() as u64);
        let mut state = Vec::new();
        for d in &self.detectors {
            state.clear();
            d.snapshot(&mut state);
            w.str(d.name()).u64(u64::from(d.version())).bytes(&state);
        }
        state.clear();
        self.fusion.snapshot(&mut state);
        w.str(self.fusion.name()).bytes(&state);
        let malfunction = self.malfunction.state();
        let decisions = self.decisions.state();
        let clock = self.clock.state();
        w.bool(decisions.tell_tale).bool(malfunction.lit);
        write_finding(&mut w, decisions.finding);
        write_finding(&mut w, self.diagnosis.finding);
        for x in self.context.state() {
            w.f64(x);
        }
        w.f64(malfunction.unhealthy_s)
            .f64(malfunction.healthy_s)
            .f64(decisions.all_four_since_s)
            .f64(clock.last_time_s)
            .f64(decisions.load.event_s)
            .bool(decisions.load.event_active)
            .bool(decisions.load.confounded);
        write_tables(
            &mut w,
            self.weighting.accumulated(),
            self.weighting.magnitudes(),
        );
        // Format 2.
        w.bool(malfunction.relearning)
            .f64(malfunction.relearned_s)
            .f64(clock.tick_s)
            .f64(clock.anomaly)
            .f64(malfunction.sensor_fault_s);
        for x in self.health.state() {
            w.f64(x);
        }
        // Format 3.
        for s in &decisions.load.suspect {
            w.u64(u64::from(s.bits()));
        }
        // Format 4.
        let (seen, missing) = self.presence.state();
        w.u64(u64::from(seen.bits())).u64(missing.len() as u64);
        for x in missing {
            w.f64(x);
        }
        w.u64(u64::from(clock.tick_count))
            .f64(clock.lag_s)
            .f64(clock.lag_held_s)
            .bool(clock.was_driving);
        w.finish()
    }

    /// Restores a snapshot taken by [`snapshot`](Self::snapshot) of a supervisor with the
    /// same fusion rule. Its detectors are matched by name (each with the same state
    /// version): a detector of this supervisor that the snapshot does not hold (one added
    /// to the configuration since) starts afresh and learns, one the snapshot holds that
    /// this supervisor has not is left out; when the detectors differ so, the fused evidence
    /// in progress starts afresh too (the fusion rules keep it per detector), while the
    /// tell-tale, the finding and every other detector's learned state come through. A
    /// snapshot with none of this supervisor's detectors is refused. On any error nothing
    /// changes.
    pub fn restore(&mut self, bytes: &[u8]) -> Result<(), Error> {
        let mut r = SnapshotReader::new(bytes)?;
        let stored = self.read_detector_states(&mut r)?;
        let fusion_name = r.str()?;
        let fusion_state = r.bytes()?;
        if fusion_name != self.fusion.name() {
            return Err(snapshot_error(
                "supervisor",
                "the snapshot is of another fusion rule",
            ));
        }
        let body = self.read_body(&mut r, stored.count)?.matched(&stored.index);
        r.finish()?;
        self.restore_detectors(&stored, fusion_state)?;
        self.malfunction.set_state(body.malfunction);
        self.diagnosis.tell_tale = body.decisions.tell_tale;
        self.diagnosis.malfunction = body.malfunction.lit;
        self.diagnosis.finding = body.reported;
        self.decisions.set_state(body.decisions);
        self.context.set_state(body.context);
        self.clock.set_state(body.clock);
        self.weighting.set_state(body.accumulated, body.magnitudes);
        self.health = body.health;
        self.presence = body.presence;
        Ok(())
    }

    /// Each detector's state in the snapshot, matched by name and checked for its version.
    fn read_detector_states<'a>(&self, r: &mut SnapshotReader<'a>) -> Result<Stored<'a>, Error> {
        let n = r.u64()?;
        if n > MAX_DETECTORS {
            return Err(snapshot_error(
                "supervisor",
                "the snapshot holds more detectors than a supervisor has",
            ));
        }
        let mut held = Vec::with_capacity(n as usize);
        for _ in 0..n {
            held.push((r.str()?, r.u64()?, r.bytes()?));
        }
        let mut stored = Stored {
            states: Vec::with_capacity(self.detectors.len()),
            index: Vec::with_capacity(self.detectors.len()),
            count: held.len(),
        };
        for d in &self.detectors {
            let found = held.iter().position(|(name, _, _)| *name == d.name());
            let state = match found.and_then(|j| held.get(j)) {
                Some(&(_, version, state)) => {
                    if version != u64::from(d.version()) {
                        return Err(snapshot_error(
                            d.name(),
                            &alloc::format!(
                                "the snapshot holds state version {version} of this detector; \
                                 this build has version {}",
                                d.version()
                            ),
                        ));
                    }
                    Some(state)
                }
                None => None,
            };
            stored.states.push(state);
            stored.index.push(found);
        }
        if !self.detectors.is_empty() && stored.index.iter().all(Option::is_none) {
            return Err(snapshot_error(
                "supervisor",
                "the snapshot holds none of this supervisor's detectors",
            ));
        }
        Ok(stored)
    }

    /// Everything after the fusion rule's state, in format order, older formats migrated,
    /// for the snapshot's `n` detectors.
    fn read_body(&self, r: &mut SnapshotReader<'_>, n: usize) -> Result<Body, Error> {
        let tell_tale = r.bool()?;
        let lit = r.bool()?;
        let finding = read_finding(r)?;
        let reported = read_finding(r)?;
        let mut context = [0.0; CONTEXT_STATE_LEN];
        for x in &mut context {
            *x = r.f64()?;
        }
        let (unhealthy_s, healthy_s, all_four_since_s) = (r.f64()?, r.f64()?, r.f64()?);
        let mut clock = ClockState::before_format(r.f64()?);
        let load = LoadState {
            event_s: r.f64()?,
            event_active: r.bool()?,
            confounded: r.bool()?,
            suspect: vec![WheelSet::EMPTY; n],
        };
        let (accumulated, magnitudes) = read_tables(r, n)?;
        // Format 1 had no relearning state: a format-1 snapshot was taken in normal running.
        let mut malfunction = MalfunctionState {
            lit,
            unhealthy_s,
            healthy_s,
            sensor_fault_s: 0.0,
            relearning: false,
            relearned_s: 0.0,
        };
        let mut health = SignalHealth::new(self.params.health);
        if r.version() >= 2 {
            malfunction.relearning = r.bool()?;
            malfunction.relearned_s = r.f64()?;
            clock.tick_s = r.f64()?;
            clock.anomaly = r.f64()?;
            malfunction.sensor_fault_s = r.f64()?;
            let mut state = [0.0; HEALTH_STATE_LEN];
            for x in &mut state {
                *x = r.f64()?;
            }
            health.set_state(state);
        }
        let mut decisions = DecisionState {
            tell_tale,
            finding,
            all_four_since_s,
            load,
        };
        // Formats 1 and 2 had no suspect evidence: what was accumulated in a load-change
        // period still open is suspect anyway, and evidence from before it is taken as it
        // was then.
        if r.version() >= 3 {
            read_suspect(r, &mut decisions.load.suspect)?;
        }
        // Formats 1 to 3 had no signal presence (the signals are seen afresh) and no clock
        // lag (none).
        let mut presence = SignalPresence::new();
        if r.version() >= 4 {
            read_presence(r, &mut presence)?;
            clock.tick_count = u32::try_from(r.u64()?).unwrap_or(u32::MAX);
            clock.lag_s = r.f64()?;
            clock.lag_held_s = r.f64()?;
            clock.was_driving = r.bool()?;
        }
        Ok(Body {
            malfunction,
            decisions,
            reported,
            context,
            clock,
            accumulated,
            magnitudes,
            health,
            presence,
        })
    }

    /// Restores every detector and the fusion rule, or, on any error, none: the detectors
    /// check their own states, so each one's present state is kept to roll back to. A
    /// detector the snapshot does not hold starts afresh, and so does the fusion rule unless
    /// the snapshot holds exactly these detectors in this order.
    fn restore_detectors(&mut self, stored: &Stored<'_>, fusion_state: &[u8]) -> Result<(), Error> {
        let mut backups = Vec::with_capacity(self.detectors.len());
        for d in &self.detectors {
            let mut b = Vec::new();
            d.snapshot(&mut b);
            backups.push(b);
        }
        let mut fusion_backup = Vec::new();
        self.fusion.snapshot(&mut fusion_backup);
        let mut result = Ok(());
        for (d, s) in self.detectors.iter_mut().zip(&stored.states) {
            match s {
                Some(s) => result = d.restore(s),
                None => d.reset(),
            }
            if result.is_err() {
                break;
            }
        }
        if result.is_ok() {
            if stored.same_set() {
                result = self.fusion.restore(fusion_state);
            } else {
                self.fusion.reset();
            }
        }
        if result.is_err() {
            for (d, b) in self.detectors.iter_mut().zip(&backups) {
                let _ = d.restore(b);
            }
            let _ = self.fusion.restore(&fusion_backup);
        }
        result
    }
}

/// Every detector's accumulated evidence, then every detector's magnitudes.
fn write_tables(w: &mut SnapshotWriter, accumulated: &[PerWheelHypothesis], m: &[Magnitudes]) {
    for a in accumulated {
        for (_, h) in a.iter() {
            for x in h.0 {
                w.f64(x);
            }
        }
    }
    for m in m {
        for (_, h) in m.iter() {
            for x in h.0 {
                match x {
                    Some(x) => w.bool(true).f64(x.relative_change).f64(x.sd),
                    None => w.bool(false),
                };
            }
        }
    }
}

/// Reads what [`write_tables`] wrote for `n` detectors.
fn read_tables(
    r: &mut SnapshotReader<'_>,
    n: usize,
) -> Result<(Vec<PerWheelHypothesis>, Vec<Magnitudes>), Error> {
    let mut accumulated = vec![zero_table(); n];
    for a in &mut accumulated {
        for (_, h) in a.iter_mut() {
            for x in &mut h.0 {
                *x = r.f64()?;
            }
        }
    }
    let mut magnitudes = vec![PerWheel::splat(ByHypothesis([None; Hypothesis::COUNT])); n];
    for m in &mut magnitudes {
        for (_, h) in m.iter_mut() {
            for x in &mut h.0 {
                *x = if r.bool()? {
                    Some(Magnitude {
                        relative_change: r.f64()?,
                        sd: r.f64()?,
                    })
                } else {
                    None
                };
            }
        }
    }
    Ok((accumulated, magnitudes))
}

/// Reads one wheel set per detector (format 3).
fn read_suspect(r: &mut SnapshotReader<'_>, suspect: &mut [WheelSet]) -> Result<(), Error> {
    for s in suspect {
        let bits = r.u64()?;
        *s = u8::try_from(bits)
            .ok()
            .filter(|b| *b <= WheelSet::ALL.bits())
            .map(WheelSet::from_bits)
            .ok_or_else(|| snapshot_error("supervisor", "a wheel set is out of range"))?;
    }
    Ok(())
}

/// Reads the signals seen and their missing times (format 4).
fn read_presence(r: &mut SnapshotReader<'_>, presence: &mut SignalPresence) -> Result<(), Error> {
    let seen = u32::try_from(r.u64()?)
        .ok()
        .and_then(SignalSet::from_bits)
        .ok_or_else(|| snapshot_error("supervisor", "a signal set is out of range"))?;
    // Signals are only ever added at the end of the list: a snapshot of a version that
    // watched fewer restores them, the newer ones not yet seen.
    let n = r.u64()?;
    if n > PRESENCE_STATE_LEN as u64 {
        return Err(snapshot_error(
            "supervisor",
            "the snapshot watches more signals than this version knows",
        ));
    }
    let mut missing = [0.0; PRESENCE_STATE_LEN];
    for x in missing.iter_mut().take(n as usize) {
        *x = r.f64()?;
    }
    presence.set_state(seen, missing);
    Ok(())
}

fn write_finding(w: &mut SnapshotWriter, finding: Option<Finding>) {
    match finding {
        Some(f) => {
            w.bool(true)
                .u64(kind_code(f.kind))
                .u64(u64::from(f.wheels.bits()))
                .f64(f.magnitude)
                .f64(f.confidence)
                .f64(f.since_s);
        }
        None => {
            w.bool(false);
        }
    }
}

fn read_finding(r: &mut SnapshotReader<'_>) -> Result<Option<Finding>, Error> {
    if !r.bool()? {
        return Ok(None);
    }
    let kind = kind_from_code(r.u64()?)?;
    let bits = u8::try_from(r.u64()?).map_err(|_| snapshot_error("supervisor", "bad wheel set"))?;
    Ok(Some(Finding {
        kind,
        wheels: WheelSet::from_bits(bits),
        magnitude: r.f64()?,
        // Not stored: the next tick states it again from the detectors' magnitudes.
        magnitude_low: f64::NAN,
        magnitude_high: f64::NAN,
        confidence: r.f64()?,
        since_s: r.f64()?,
    }))
}

fn snapshot_error(owner: &str, reason: &str) -> Error {
    Error::Snapshot {
        detector: owner.into(),
        reason: reason.into(),
    }
}

fn kind_code(kind: FaultKind) -> u64 {
    match kind {
        FaultKind::Puncture => 0,
        FaultKind::Diffusion => 1,
        FaultKind::Spring => 2,
        FaultKind::Damper => 3,
        FaultKind::LoadChange => 4,
        FaultKind::Malfunction => 5,
    }
}

fn kind_from_code(code: u64) -> Result<FaultKind, Error> {
    Ok(match code {
        0 => FaultKind::Puncture,
        1 => FaultKind::Diffusion,
        2 => FaultKind::Spring,
        3 => FaultKind::Damper,
        4 => FaultKind::LoadChange,
        5 => FaultKind::Malfunction,
        _ => return Err(snapshot_error("supervisor", "unknown finding kind")),
    })
}
