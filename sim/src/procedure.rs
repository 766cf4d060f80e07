//! The regulation test procedures as simulated runs: UN R141 (R64 Annex 5) and FMVSS 138.
//!
//! - R141 puncture: 20 min warm soak on the R141 test drive (40-130 km/h), a 5 min stop in
//!   which one tyre loses 20 % of its warm pressure, then driving; the tell-tale must light
//!   within 10 min of driving.
//! - R141 diffusion: the same soak, all four tyres -20 % in the stop, then 60 min of driving
//!   with a 2 min ignition-off in the middle; tell-tale within 60 min.
//! - FMVSS 138: a 20 min learning drive at 50-100 km/h, a stop in which 1 to 4 tyres go to
//!   25 % below placard, then 20 min of cumulative driving at 50-100 km/h.
//! - Fault-free: an hour of the R141 drive with nothing wrong: no tell-tale allowed.

use std::fmt;

use itpms_core::{Wheel, WheelSet};

use crate::cycle::Cycle;
use crate::faults::{Fault, FaultKind};
use crate::sim::SimConfig;
use itpms_core::VehicleDescription;

/// The regulation a test belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Standard {
    /// UN R141 (R64 Annex 5).
    R141,
    /// US FMVSS 138.
    Fmvss138,
}

impl fmt::Display for Standard {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Standard::R141 => "R141",
            Standard::Fmvss138 => "FMVSS138",
        })
    }
}

/// One simulated regulation test.
#[derive(Clone, Debug)]
pub struct RegulationTest {
    /// Name for reports (`r141-puncture-fl`).
    pub name: String,
    /// Regulation.
    pub standard: Standard,
    /// Wheels deflated (empty for the fault-free test).
    pub faulted_wheels: WheelSet,
    /// Deflation, percent.
    pub deflation_pct: f64,
    /// Time at which the deflation is complete (the stop in which it happens ends later), s.
    pub deflated_at_s: f64,
    /// Driving time after the deflation within which the tell-tale must light, s.
    pub limit_driving_s: f64,
    /// The run.
    pub config: SimConfig,
}

/// Warm soak before the deflation, s.
pub const WARM_SOAK_S: f64 = 1200.0;
/// Length of the stop in which tyres are deflated, s.
pub const DEFLATION_STOP_S: f64 = 300.0;

/// The regulation's deflation: a stop of [`DEFLATION_STOP_S`] after the [`WARM_SOAK_S`], in
/// which `wheels` lose `fraction` of their air (from 60 s into the stop, over 2 min).
pub fn deflation_faults(wheels: WheelSet, fraction: f64) -> Vec<Fault> {
    vec![
        Fault {
            kind: FaultKind::Stop,
            at_s: WARM_SOAK_S,
            duration_s: DEFLATION_STOP_S,
        },
        // Braking from test speed takes under 40 s; the valve is open for 2 minutes after.
        Fault {
            kind: FaultKind::AirLoss {
                wheels,
                fraction,
                diffusion: wheels.len() == 4,
            },
            at_s: WARM_SOAK_S + 60.0,
            duration_s: 120.0,
        },
    ]
}

/// The UN R141 tests on `vehicle`: a puncture on each wheel, diffusion on all four, and a
/// fault-free hour.
pub fn r141(vehicle: &VehicleDescription, seed: u64) -> Vec<RegulationTest> {
    let mut tests = Vec::new();
    let run = |faults: Vec<Fault>, duration_s: f64, seed: u64| SimConfig {
        vehicle: vehicle.clone(),
        cycle: Cycle::Regulation,
        seed,
        duration_s,
        faults,
        road_class: None,
        tyres: None,
        clock_start_s: 0.0,
    };
    for (i, w) in Wheel::ALL.into_iter().enumerate() {
        tests.push(RegulationTest {
            name: format!("r141-puncture-{w}"),
            standard: Standard::R141,
            faulted_wheels: WheelSet::single(w),
            deflation_pct: 20.0,
            deflated_at_s: WARM_SOAK_S + 180.0,
            limit_driving_s: 600.0,
            config: run(
                deflation_faults(WheelSet::single(w), 0.2),
                WARM_SOAK_S + DEFLATION_STOP_S + 900.0,
                seed + i as u64,
            ),
        });
    }
    let mut faults = deflation_faults(WheelSet::ALL, 0.2);
    faults.push(Fault {
        kind: FaultKind::IgnitionOff,
        at_s: WARM_SOAK_S + DEFLATION_STOP_S + 1800.0,
        duration_s: 120.0,
    });
    tests.push(RegulationTest {
        name: "r141-diffusion-all".into(),
        standard: Standard::R141,
        faulted_wheels: WheelSet::ALL,
        deflation_pct: 20.0,
        deflated_at_s: WARM_SOAK_S + 180.0,
        limit_driving_s: 3600.0,
        config: run(faults, WARM_SOAK_S + DEFLATION_STOP_S + 4200.0, seed + 10),
    });
    tests.push(RegulationTest {
        name: "r141-fault-free".into(),
        standard: Standard::R141,
        faulted_wheels: WheelSet::EMPTY,
        deflation_pct: 0.0,
        deflated_at_s: f64::INFINITY,
        limit_driving_s: 0.0,
        config: run(Vec::new(), 3600.0, seed + 20),
    });
    tests
}

/// The FMVSS 138 tests on `vehicle`: 25 % under placard on each single wheel and on all four.
pub fn fmvss138(vehicle: &VehicleDescription, seed: u64) -> Vec<RegulationTest> {
    let sets: Vec<WheelSet> = Wheel::ALL
        .into_iter()
        .map(WheelSet::single)
        .chain([WheelSet::ALL])
        .collect();
    sets.into_iter()
        .enumerate()
        .map(|(i, wheels)| {
            // Warm tyres are about 3 % above placard: take away enough air to end 25 %
            // under placard.
            let fraction = 1.0 - 0.75 / 1.03;
            RegulationTest {
                name: format!("fmvss138-{wheels}"),
                standard: Standard::Fmvss138,
                faulted_wheels: wheels,
                deflation_pct: 25.0,
                deflated_at_s: WARM_SOAK_S + 180.0,
                limit_driving_s: 1200.0,
                config: SimConfig {
                    vehicle: vehicle.clone(),
                    cycle: Cycle::Fmvss138,
                    seed: seed + 100 + i as u64,
                    duration_s: WARM_SOAK_S + DEFLATION_STOP_S + 1500.0,
                    faults: deflation_faults(wheels, fraction),
                    road_class: None,
                    tyres: None,
                    clock_start_s: 0.0,
                },
            }
        })
        .collect()
}
