//! Drive cycles: routes generated along the distance (curves, speed limits, stops, road
//! classes, friction, grade, potholes, joints, cobbles) and the driver who follows them.

use std::collections::VecDeque;
use std::fmt;
use std::str::FromStr;

use itpms_core::RoadClass;

use crate::SimError;
use crate::rng::Stream;
use crate::road::{Feature, Surface};

/// Standard gravity, m/s^2.
const G: f64 = itpms_core::model::STANDARD_GRAVITY_MPS2;

/// A named drive cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Cycle {
    /// City driving up to 50 km/h with stops and junction turns; roads B-D, cobbles.
    Urban,
    /// Country roads at 60-100 km/h with curves and villages; roads A-C.
    Rural,
    /// Motorway at 100-130 km/h, expansion joints; roads A-B.
    Motorway,
    /// Mountain roads: tight curves, hairpins, grades up to 8 %; roads B-C.
    Mountain,
    /// Winter: snow and ice (friction 0.15-0.45), 30-80 km/h; roads C-D.
    Winter,
    /// Rough roads: class D (some E), 30-60 km/h, frequent potholes.
    Rough,
    /// Urban, rural and motorway blocks mixed.
    Mixed,
    /// Rural and motorway driving at 40-130 km/h without stops (UN R141 test drive).
    Regulation,
    /// Driving held within 50-100 km/h (FMVSS 138 test drive).
    Fmvss138,
}

impl Cycle {
    /// Every cycle.
    pub const ALL: [Cycle; 9] = [
        Cycle::Urban,
        Cycle::Rural,
        Cycle::Motorway,
        Cycle::Mountain,
        Cycle::Winter,
        Cycle::Rough,
        Cycle::Mixed,
        Cycle::Regulation,
        Cycle::Fmvss138,
    ];

    /// The cycle's name on the command line.
    pub const fn name(self) -> &'static str {
        match self {
            Cycle::Urban => "urban",
            Cycle::Rural => "rural",
            Cycle::Motorway => "motorway",
            Cycle::Mountain => "mountain",
            Cycle::Winter => "winter",
            Cycle::Rough => "rough",
            Cycle::Mixed => "mixed",
            Cycle::Regulation => "regulation",
            Cycle::Fmvss138 => "fmvss138",
        }
    }

    /// Speed band the cycle's driving is held in, m/s (min applies only while moving).
    fn speed_band_mps(self) -> (f64, f64) {
        match self {
            Cycle::Regulation => (40.0 / 3.6, 130.0 / 3.6),
            Cycle::Fmvss138 => (50.0 / 3.6, 100.0 / 3.6),
            _ => (0.0, 140.0 / 3.6),
        }
    }
}

impl fmt::Display for Cycle {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for Cycle {
    type Err = SimError;
    fn from_str(s: &str) -> Result<Self, SimError> {
        Cycle::ALL
            .into_iter()
            .find(|c| c.name().eq_ignore_ascii_case(s.trim()))
            .ok_or_else(|| {
                let names: Vec<_> = Cycle::ALL.iter().map(|c| c.name()).collect();
                SimError::Spec(format!(
                    "unknown cycle `{s}` (expected one of {})",
                    names.join(", ")
                ))
            })
    }
}

/// A stretch of road with constant properties.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// Start, m along the route.
    pub start_m: f64,
    /// Length, m.
    pub length_m: f64,
    /// Signed curvature, 1/m (positive: left turn).
    pub curvature_1pm: f64,
    /// Speed limit the driver aims for, m/s.
    pub speed_limit_mps: f64,
    /// Road class.
    pub class: RoadClass,
    /// Tyre-road friction coefficient.
    pub friction: f64,
    /// Grade (rise over run, positive uphill).
    pub grade: f64,
    /// Stop at the end of the segment for this long, s.
    pub stop_s: Option<f64>,
}

impl Segment {
    fn end_m(&self) -> f64 {
        self.start_m + self.length_m
    }
}

/// A route: segments and features generated ahead of the vehicle, dropped behind it.
#[derive(Clone, Debug)]
pub struct Route {
    cycle: Cycle,
    rng: Stream,
    segments: VecDeque<Segment>,
    features: Vec<Feature>,
    end_m: f64,
    block: Cycle,
    block_end_m: f64,
    /// One road class for every segment, if set.
    class: Option<RoadClass>,
}

/// Draws one of the weighted options.
fn pick<T: Copy>(rng: &mut Stream, first: (f64, T), rest: &[(f64, T)]) -> T {
    let total: f64 = first.0 + rest.iter().map(|(w, _)| w).sum::<f64>();
    let mut x = rng.uniform(0.0, total) - first.0;
    if x < 0.0 {
        return first.1;
    }
    for &(w, v) in rest {
        if x < w {
            return v;
        }
        x -= w;
    }
    rest.last().map_or(first.1, |&(_, v)| v)
}

/// A segment to be placed at the end of the route (its start is set there).
fn stretch(
    length_m: f64,
    curvature_1pm: f64,
    limit_kph: f64,
    class: RoadClass,
    friction: f64,
    grade: f64,
    stop_s: Option<f64>,
) -> Segment {
    Segment {
        start_m: 0.0,
        length_m,
        curvature_1pm,
        speed_limit_mps: limit_kph / 3.6,
        class,
        friction,
        grade,
        stop_s,
    }
}

impl Route {
    /// A route of `cycle` from a random stream.
    pub fn new(cycle: Cycle, rng: Stream) -> Self {
        let mut route = Route {
            cycle,
            rng,
            segments: VecDeque::new(),
            features: Vec::new(),
            end_m: 0.0,
            block: cycle,
            block_end_m: 0.0,
            class: None,
        };
        route.ensure(1000.0);
        route
    }

    /// A route of `cycle` on roads of one class throughout (a test track, a rig drive).
    pub fn with_class(cycle: Cycle, rng: Stream, class: RoadClass) -> Self {
        let mut route = Route {
            class: Some(class),
            ..Route::new(cycle, rng)
        };
        for seg in route.segments.iter_mut() {
            seg.class = class;
        }
        route
    }

    /// The cycle.
    pub fn cycle(&self) -> Cycle {
        self.cycle
    }

    /// Generates the route at least up to `s_m` + 1 km.
    pub fn ensure(&mut self, s_m: f64) {
        while self.end_m < s_m + 1000.0 {
            self.generate_next();
        }
    }

    /// Drops what lies more than 50 m behind `s_m`.
    pub fn prune(&mut self, s_m: f64) {
        while self.segments.len() > 2
            && self.segments.get(1).is_some_and(|s| s.end_m() < s_m - 50.0)
        {
            self.segments.pop_front();
        }
        self.features.retain(|f| match *f {
            Feature::Pothole {
                start_m, length_m, ..
            }
            | Feature::Cobbles {
                start_m, length_m, ..
            } => start_m + length_m > s_m - 50.0,
            Feature::ExpansionJoint { start_m, .. } => start_m > s_m - 50.0,
        });
    }

    /// The segment at `s_m`.
    pub fn segment_at(&self, s_m: f64) -> Segment {
        self.segments
            .iter()
            .find(|seg| s_m < seg.end_m())
            .or(self.segments.back())
            .copied()
            .unwrap_or(Segment {
                start_m: 0.0,
                length_m: f64::INFINITY,
                curvature_1pm: 0.0,
                speed_limit_mps: 20.0,
                class: RoadClass::B,
                friction: 1.0,
                grade: 0.0,
                stop_s: None,
            })
    }

    /// The segments from `s_m` on.
    pub fn segments_from(&self, s_m: f64) -> impl Iterator<Item = &Segment> {
        self.segments.iter().filter(move |seg| seg.end_m() > s_m)
    }

    /// Path curvature at `s_m`, with 15 m linear transitions either side of segment joints.
    pub fn curvature_at(&self, s_m: f64) -> f64 {
        const HALF: f64 = 15.0;
        let here = self.segment_at(s_m);
        let to_end = here.end_m() - s_m;
        let from_start = s_m - here.start_m;
        if to_end < HALF {
            let next = self.segment_at(here.end_m() + 0.01);
            let w = 0.5 * (1.0 - to_end / HALF);
            here.curvature_1pm * (1.0 - w) + next.curvature_1pm * w
        } else if from_start < HALF && here.start_m > 0.0 {
            let prev = self.segment_at(here.start_m - 0.01);
            let w = 0.5 * (1.0 - from_start / HALF);
            here.curvature_1pm * (1.0 - w) + prev.curvature_1pm * w
        } else {
            here.curvature_1pm
        }
    }

    fn push(&mut self, spec: Segment) {
        let (lo, hi) = self.cycle.speed_band_mps();
        let seg = Segment {
            start_m: self.end_m,
            speed_limit_mps: spec.speed_limit_mps.clamp(lo.max(1.0), hi),
            stop_s: if lo > 0.0 { None } else { spec.stop_s },
            class: self.class.unwrap_or(spec.class),
            ..spec
        };
        let (length_m, class) = (seg.length_m, seg.class);
        self.end_m += length_m;
        // Potholes on poor roads; a few on average ones.
        let rate_per_m = match class {
            RoadClass::A | RoadClass::B => 0.0,
            RoadClass::C => 1.0 / 2000.0,
            _ => 1.0 / 300.0,
        };
        let mut s = seg.start_m;
        if rate_per_m > 0.0 {
            loop {
                s += self.rng.exponential(1.0 / rate_per_m);
                if s >= seg.end_m() {
                    break;
                }
                let left = self.rng.chance(0.5);
                let both = self.rng.chance(0.2);
                self.features.push(Feature::Pothole {
                    start_m: s,
                    length_m: self.rng.uniform(0.3, 1.0),
                    depth_m: self.rng.uniform(0.015, 0.05),
                    tracks: [left || both, !left || both],
                });
            }
        }
        self.segments.push_back(seg);
    }

    fn generate_next(&mut self) {
        if self.end_m >= self.block_end_m {
            self.block = match self.cycle {
                Cycle::Mixed => pick(
                    &mut self.rng,
                    (0.35, Cycle::Urban),
                    &[(0.35, Cycle::Rural), (0.3, Cycle::Motorway)],
                ),
                Cycle::Regulation | Cycle::Fmvss138 => pick(
                    &mut self.rng,
                    (0.5, Cycle::Rural),
                    &[(0.5, Cycle::Motorway)],
                ),
                c => c,
            };
            let km = match self.block {
                Cycle::Urban => self.rng.uniform(2.0, 5.0),
                Cycle::Rural => self.rng.uniform(5.0, 15.0),
                Cycle::Motorway => self.rng.uniform(10.0, 30.0),
                _ => 1e9,
            };
            self.block_end_m = self.end_m + km * 1000.0;
        }
        let r = &mut self.rng;
        let sign = if r.chance(0.5) { 1.0 } else { -1.0 };
        match self.block {
            Cycle::Urban => {
                let class = pick(
                    r,
                    (0.6, RoadClass::B),
                    &[(0.35, RoadClass::C), (0.05, RoadClass::D)],
                );
                let limit = if r.chance(0.2) { 30.0 } else { 50.0 };
                let len = r.uniform(80.0, 400.0);
                if r.chance(0.06) {
                    let start = self.end_m + r.uniform(0.0, 0.3) * len;
                    let length_m = r.uniform(50.0, 200.0).min(len);
                    let height_m = r.uniform(0.003, 0.008);
                    self.features.push(Feature::Cobbles {
                        start_m: start,
                        length_m,
                        height_m,
                    });
                }
                let stop = if r.chance(0.5) {
                    Some(r.uniform(5.0, 40.0))
                } else {
                    None
                };
                let turn = r.chance(0.4);
                self.push(stretch(len, 0.0, limit, class, 1.0, 0.0, stop));
                if turn {
                    let radius = self.rng.uniform(12.0, 25.0);
                    let angle = self.rng.uniform(0.8, 1.6);
                    self.push(stretch(
                        radius * angle,
                        sign / radius,
                        25.0,
                        class,
                        1.0,
                        0.0,
                        None,
                    ));
                }
            }
            Cycle::Rural => {
                let class = pick(
                    r,
                    (0.1, RoadClass::A),
                    &[(0.5, RoadClass::B), (0.4, RoadClass::C)],
                );
                if r.chance(0.05) {
                    let len = r.uniform(400.0, 800.0);
                    self.push(stretch(len, 0.0, 50.0, class, 1.0, 0.0, None));
                    return;
                }
                let len = r.uniform(200.0, 1500.0);
                let curvature = if r.chance(0.4) {
                    0.0
                } else {
                    sign / r.uniform(150.0, 800.0)
                };
                let limit = r.uniform(80.0, 100.0);
                let grade = r.uniform(-0.03, 0.03);
                self.push(stretch(len, curvature, limit, class, 1.0, grade, None));
            }
            Cycle::Motorway => {
                let class = pick(r, (0.45, RoadClass::A), &[(0.55, RoadClass::B)]);
                let len = r.uniform(1000.0, 5000.0);
                let curvature = if r.chance(0.5) {
                    0.0
                } else {
                    sign / r.uniform(1000.0, 4000.0)
                };
                let limit = r.uniform(110.0, 130.0);
                let grade = r.uniform(-0.03, 0.03);
                let joints = (len / r.uniform(1000.0, 3000.0)) as usize;
                for _ in 0..joints {
                    let at = self.end_m + self.rng.uniform(0.0, len);
                    let height_m = self.rng.uniform(-0.01, 0.015);
                    self.features.push(Feature::ExpansionJoint {
                        start_m: at,
                        height_m,
                    });
                }
                self.push(stretch(len, curvature, limit, class, 1.0, grade, None));
            }
            Cycle::Mountain => {
                let class = pick(r, (0.5, RoadClass::B), &[(0.5, RoadClass::C)]);
                let hairpin = r.chance(0.1);
                let (len, curvature, limit) = if hairpin {
                    let radius = r.uniform(15.0, 25.0);
                    (radius * r.uniform(2.5, 3.1), sign / radius, 25.0)
                } else if r.chance(0.25) {
                    (r.uniform(50.0, 300.0), 0.0, r.uniform(60.0, 80.0))
                } else {
                    (
                        r.uniform(50.0, 250.0),
                        sign / r.uniform(25.0, 150.0),
                        r.uniform(50.0, 80.0),
                    )
                };
                let grade = r.uniform(-0.08, 0.08);
                self.push(stretch(len, curvature, limit, class, 1.0, grade, None));
            }
            Cycle::Winter => {
                let class = pick(r, (0.6, RoadClass::C), &[(0.4, RoadClass::D)]);
                let friction =
                    pick(r, (0.5, 0.35), &[(0.3, 0.25), (0.2, 0.15)]) + r.uniform(-0.05, 0.1);
                let len = r.uniform(150.0, 1000.0);
                let curvature = if r.chance(0.5) {
                    0.0
                } else {
                    sign / r.uniform(60.0, 500.0)
                };
                let limit = r.uniform(30.0, 80.0);
                let stop = if r.chance(0.15) {
                    Some(r.uniform(5.0, 30.0))
                } else {
                    None
                };
                let grade = r.uniform(-0.04, 0.04);
                self.push(stretch(len, curvature, limit, class, friction, grade, stop));
            }
            Cycle::Rough => {
                let class = pick(r, (0.85, RoadClass::D), &[(0.15, RoadClass::E)]);
                let len = r.uniform(100.0, 600.0);
                let curvature = if r.chance(0.5) {
                    0.0
                } else {
                    sign / r.uniform(40.0, 300.0)
                };
                let limit = r.uniform(30.0, 60.0);
                let grade = r.uniform(-0.04, 0.04);
                self.push(stretch(len, curvature, limit, class, 0.9, grade, None));
            }
            Cycle::Mixed | Cycle::Regulation | Cycle::Fmvss138 => {
                // Blocks are always concrete cycles.
                self.push(stretch(500.0, 0.0, 80.0, RoadClass::B, 1.0, 0.0, None));
            }
        }
    }
}

impl Surface for Route {
    fn class_at(&self, s_m: f64) -> RoadClass {
        self.segment_at(s_m).class
    }
    fn features(&self) -> &[Feature] {
        &self.features
    }
}

/// The driver: follows the route's limits with comfortable accelerations, looks ahead to
/// curves and stops, and weaves a little in the lane.
#[derive(Clone, Debug)]
pub struct Driver {
    rng: Stream,
    /// Preferred accelerations, m/s^2.
    accel_max: f64,
    brake_comfort: f64,
    lateral_comfort: f64,
    speed_factor: f64,
    target_mps: f64,
    weave: f64,
    since_target_s: f64,
}

impl Driver {
    /// A driver from a random stream; a calmer one on winter roads.
    pub fn new(mut rng: Stream, cycle: Cycle) -> Self {
        let calm = matches!(cycle, Cycle::Winter);
        Driver {
            accel_max: if calm {
                rng.uniform(0.5, 1.0)
            } else {
                rng.uniform(1.0, 2.2)
            },
            brake_comfort: if calm { 1.0 } else { rng.uniform(1.5, 2.5) },
            lateral_comfort: if matches!(cycle, Cycle::Mountain) {
                rng.uniform(3.5, 5.0)
            } else {
                rng.uniform(2.5, 3.5)
            },
            speed_factor: rng.uniform(0.92, 1.02),
            target_mps: 0.0,
            weave: 0.0,
            since_target_s: f64::INFINITY,
            rng,
        }
    }

    fn allowed_at(&self, seg: &Segment) -> f64 {
        let lateral = self.lateral_comfort.min(0.6 * seg.friction * G);
        let curve = if seg.curvature_1pm.abs() > 1e-6 {
            (lateral / seg.curvature_1pm.abs()).sqrt()
        } else {
            f64::INFINITY
        };
        (seg.speed_limit_mps * self.speed_factor).min(curve)
    }

    /// The speed the driver aims for at distance `s_m`, given the distance to a forced stop.
    fn target(
        &mut self,
        route: &Route,
        s_m: f64,
        stop_in_m: Option<f64>,
        stops_done_until_m: f64,
    ) -> f64 {
        let brake = self.brake_comfort;
        let mut target = f64::INFINITY;
        for seg in route.segments_from(s_m).take(12) {
            let start = seg.start_m.max(s_m);
            if start - s_m > 500.0 {
                break;
            }
            let v = self.allowed_at(seg);
            target = target.min((v * v + 2.0 * brake * (start - s_m)).sqrt());
            if seg.stop_s.is_some() && seg.end_m() > stops_done_until_m {
                let d = (seg.end_m() - s_m).max(0.0);
                target = target.min((2.0 * brake * d).sqrt());
            }
        }
        if let Some(d) = stop_in_m {
            target = target.min((2.0 * brake * d.max(0.0)).sqrt());
        }
        target
    }

    /// One step of longitudinal control: the acceleration to apply, m/s^2.
    ///
    /// `stop_in_m` is the distance to a stop the driver was asked for; stops at segment ends
    /// up to `stops_done_until_m` have been made already.
    pub fn accel(
        &mut self,
        route: &Route,
        s_m: f64,
        v_mps: f64,
        stop_in_m: Option<f64>,
        dt_s: f64,
        stops_done_until_m: f64,
    ) -> f64 {
        self.since_target_s += dt_s;
        if self.since_target_s >= 0.1 {
            self.since_target_s = 0.0;
            self.target_mps = self.target(route, s_m, stop_in_m, stops_done_until_m);
            // Speed preference drifts slowly.
            self.speed_factor = (self.speed_factor + 0.003 * self.rng.normal()).clamp(0.88, 1.05);
        }
        let (lo, _) = route.cycle.speed_band_mps();
        let mut target = self.target_mps;
        if lo > 0.0 && stop_in_m.is_none() {
            target = target.max(lo + 1.0);
        }
        (0.6 * (target - v_mps)).clamp(-self.brake_comfort * 1.5, self.accel_max)
    }

    /// Lane weave: a small extra path curvature, 1/m.
    pub fn weave(&mut self, v_mps: f64, dt_s: f64) -> f64 {
        let tau = 2.0;
        let sd = (0.12 / v_mps.max(5.0).powi(2)).min(3e-4);
        let a = (-dt_s / tau).exp();
        self.weave = a * self.weave + sd * (1.0 - a * a).sqrt() * self.rng.normal();
        self.weave
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_parse() {
        for c in Cycle::ALL {
            assert_eq!(c.name().parse::<Cycle>().unwrap(), c);
        }
        assert!(
            "moon"
                .parse::<Cycle>()
                .unwrap_err()
                .to_string()
                .contains("urban")
        );
    }

    #[test]
    fn routes_are_continuous_and_deterministic() {
        for c in Cycle::ALL {
            let mut a = Route::new(c, Stream::new(7, 3));
            let mut b = Route::new(c, Stream::new(7, 3));
            a.ensure(20_000.0);
            b.ensure(20_000.0);
            let mut s = 0.0;
            while s < 20_000.0 {
                assert_eq!(a.segment_at(s), b.segment_at(s));
                assert!(a.curvature_at(s).abs() < 0.1);
                s += 37.0;
            }
        }
    }
}
