//! Road profiles: ISO 8608 roughness on two partly correlated wheel tracks, with potholes,
//! expansion joints and cobbles, generated along the distance travelled.
//!
//! Each track is shaped white noise in space. A spatial Ornstein-Uhlenbeck process
//! `dz/ds = -2 pi n_c z + 2 pi n0 sqrt(Gd(n0)) w(s)` has the displacement PSD
//! `Gd(n) = Gd(n0) n0^2 / (n^2 + n_c^2)`, which is the ISO 8608 law `Gd(n0) (n/n0)^-2` above
//! the cut-on `n_c` = 0.01 cycles/m. The left and right tracks share the long wavelengths:
//! `z_L = lp(A) + hp(B_L)`, `z_R = lp(A) + hp(B_R)` with independent ISO processes A, B_L,
//! B_R and a first-order low/high-pass pair at `n_coh` (power complementary, so each track
//! keeps the ISO PSD and the left-right coherence is `1 / (1 + (n / n_coh)^2)`).
//!
//! The profile lives on a grid of [`GRID_STEP_M`] in a ring buffer long enough for the rear
//! wheels to read the same road as the front wheels one wheelbase later.

use std::f64::consts::PI;

use itpms_core::RoadClass;

use crate::rng::Stream;

/// Grid spacing of the road profile, m (Nyquist 10 cycles/m).
pub const GRID_STEP_M: f64 = 0.05;
/// Ring buffer length in grid points (409.6 m of road).
const RING: usize = 8192;
/// ISO 8608 reference spatial frequency, cycles/m.
const N0: f64 = 0.1;
/// Cut-on spatial frequency of the road model, cycles/m.
const N_CUT_ON: f64 = 0.01;
/// Left-right coherence corner, cycles/m.
const N_COHERENCE: f64 = 0.25;

/// A local road feature.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Feature {
    /// A pothole (cosine dip) on one or both tracks.
    Pothole {
        /// Start, m along the route.
        start_m: f64,
        /// Length, m.
        length_m: f64,
        /// Depth, m.
        depth_m: f64,
        /// Which tracks: left, right.
        tracks: [bool; 2],
    },
    /// An expansion joint across both tracks (a short bump).
    ExpansionJoint {
        /// Start, m.
        start_m: f64,
        /// Height, m (negative for a gap).
        height_m: f64,
    },
    /// A stretch of cobbles (random stone heights at a fixed pitch).
    Cobbles {
        /// Start, m.
        start_m: f64,
        /// Length, m.
        length_m: f64,
        /// Mean stone height, m.
        height_m: f64,
    },
}

impl Feature {
    fn span(&self) -> (f64, f64) {
        match *self {
            Feature::Pothole {
                start_m, length_m, ..
            }
            | Feature::Cobbles {
                start_m, length_m, ..
            } => (start_m, start_m + length_m),
            Feature::ExpansionJoint { start_m, .. } => (start_m, start_m + 0.15),
        }
    }
}

/// One first-order spatial ISO process with unit Gd(n0) (1 m^3).
#[derive(Clone, Debug)]
struct UnitIso {
    decay: f64,
    sigma: f64,
    z: f64,
}

impl UnitIso {
    fn new(rng: &mut Stream) -> Self {
        let beta = 2.0 * PI * N_CUT_ON;
        let decay = (-beta * GRID_STEP_M).exp();
        // White-noise intensity giving the one-sided PSD Gd(n0) n0^2 / (n^2 + n_c^2), and the
        // exact discretisation: variance of the increment over one grid step.
        let q = 0.5 * (2.0 * PI * N0).powi(2);
        let sigma = (q * (1.0 - decay * decay) / (2.0 * beta)).sqrt();
        // Start in the stationary distribution.
        let z = rng.normal() * (q / (2.0 * beta)).sqrt();
        UnitIso { decay, sigma, z }
    }

    fn next(&mut self, rng: &mut Stream) -> f64 {
        self.z = self.decay * self.z + self.sigma * rng.normal();
        self.z
    }
}

/// Generates the two-track road profile point by point.
#[derive(Clone, Debug)]
pub struct TrackPair {
    rng: Stream,
    common: UnitIso,
    own: [UnitIso; 2],
    common_lp: f64,
    own_lp: [f64; 2],
    lp_alpha: f64,
}

impl TrackPair {
    /// A new pair of tracks from a random stream.
    pub fn new(mut rng: Stream) -> Self {
        let common = UnitIso::new(&mut rng);
        let own = [UnitIso::new(&mut rng), UnitIso::new(&mut rng)];
        let lp_alpha = 1.0 - (-2.0 * PI * N_COHERENCE * GRID_STEP_M).exp();
        TrackPair {
            common_lp: common.z,
            own_lp: [own[0].z, own[1].z],
            common,
            own,
            lp_alpha,
            rng,
        }
    }

    /// The next grid point (left, right) of a road with unit Gd(n0); multiply by
    /// `sqrt(Gd(n0))` of the class.
    pub fn next_unit(&mut self) -> [f64; 2] {
        let a = self.common.next(&mut self.rng);
        self.common_lp += self.lp_alpha * (a - self.common_lp);
        let mut out = [0.0; 2];
        for ((o, own), lp) in out
            .iter_mut()
            .zip(self.own.iter_mut())
            .zip(self.own_lp.iter_mut())
        {
            let b = own.next(&mut self.rng);
            *lp += self.lp_alpha * (b - *lp);
            *o = self.common_lp + (b - *lp);
        }
        out
    }

    /// A stationary profile of `points` grid points for `class` (left, right), m.
    pub fn stationary_profile(&mut self, class: RoadClass, points: usize) -> Vec<[f64; 2]> {
        let scale = class.displacement_psd_n0_m3().sqrt();
        (0..points)
            .map(|_| {
                let [l, r] = self.next_unit();
                [l * scale, r * scale]
            })
            .collect()
    }
}

/// What the route says about the surface at a distance.
pub trait Surface {
    /// The road class at distance `s_m`.
    fn class_at(&self, s_m: f64) -> RoadClass;
    /// Features that overlap `[from_m, to_m)`; the road generator calls this once per grid
    /// point, in increasing distance.
    fn features(&self) -> &[Feature];
}

/// The road under the vehicle: a ring buffer of the two-track profile.
#[derive(Clone, Debug)]
pub struct Road {
    tracks: TrackPair,
    heights: Vec<[f64; 2]>,
    /// Each point's height averaged with its two neighbours (the contact patch), filled one
    /// point behind `heights`.
    patch: Vec<[f64; 2]>,
    /// Index of the next grid point to generate.
    next: u64,
    scale: f64,
    cobble_rng: Stream,
    cobble_height: [f64; 2],
    cobble_index: i64,
}

impl Road {
    /// A road from its random streams; nothing generated yet.
    pub fn new(tracks: Stream, cobbles: Stream) -> Self {
        Road {
            tracks: TrackPair::new(tracks),
            heights: vec![[0.0; 2]; RING],
            patch: vec![[0.0; 2]; RING],
            next: 0,
            scale: f64::NAN,
            cobble_rng: cobbles,
            cobble_height: [0.0; 2],
            cobble_index: i64::MIN,
        }
    }

    /// Generates the profile up to at least `s_m` (m) using the route's surface.
    pub fn extend_to(&mut self, s_m: f64, surface: &impl Surface) {
        let target = (s_m / GRID_STEP_M).ceil().max(0.0) as u64 + 2;
        while self.next <= target {
            let s = self.next as f64 * GRID_STEP_M;
            let gd = surface.class_at(s).displacement_psd_n0_m3().sqrt();
            // Class changes blend over about 5 m.
            self.scale = if self.scale.is_nan() {
                gd
            } else {
                self.scale + (gd - self.scale) * 0.01
            };
            let [l, r] = self.tracks.next_unit();
            let mut h = [l * self.scale, r * self.scale];
            for f in surface.features() {
                let (a, b) = f.span();
                if s < a || s >= b {
                    continue;
                }
                self.add_feature(f, s, &mut h);
            }
            let slot = (self.next % RING as u64) as usize;
            if let Some(cell) = self.heights.get_mut(slot) {
                *cell = h;
            }
            // The point before this one has both its neighbours now.
            if let Some(i) = self.next.checked_sub(1) {
                let (a, b, c) = (self.point(i.saturating_sub(1)), self.point(i), h);
                let slot = (i % RING as u64) as usize;
                if let Some(cell) = self.patch.get_mut(slot) {
                    let [a0, a1] = a;
                    let [b0, b1] = b;
                    let [c0, c1] = c;
                    *cell = [(a0 + b0 + c0) / 3.0, (a1 + b1 + c1) / 3.0];
                }
            }
            self.next += 1;
        }
    }

    fn add_feature(&mut self, f: &Feature, s: f64, h: &mut [f64; 2]) {
        match *f {
            Feature::Pothole {
                start_m,
                length_m,
                depth_m,
                tracks,
            } => {
                let x = (s - start_m) / length_m;
                let dip = depth_m * 0.5 * (1.0 - (2.0 * PI * x).cos());
                for (hh, on) in h.iter_mut().zip(tracks) {
                    if on {
                        *hh -= dip;
                    }
                }
            }
            Feature::ExpansionJoint { start_m, height_m } => {
                let x = (s - start_m) / 0.15;
                let bump = height_m * 0.5 * (1.0 - (2.0 * PI * x).cos());
                for hh in h.iter_mut() {
                    *hh += bump;
                }
            }
            Feature::Cobbles {
                start_m, height_m, ..
            } => {
                const PITCH: f64 = 0.15;
                let k = ((s - start_m) / PITCH).floor() as i64;
                if k != self.cobble_index {
                    self.cobble_index = k;
                    for c in self.cobble_height.iter_mut() {
                        *c = height_m * self.cobble_rng.uniform(0.5, 1.5);
                    }
                }
                let x = (s - start_m) / PITCH - k as f64;
                let shape = 0.5 * (1.0 - (2.0 * PI * x).cos());
                for (hh, c) in h.iter_mut().zip(self.cobble_height) {
                    *hh += c * shape;
                }
            }
        }
    }

    fn point(&self, index: u64) -> [f64; 2] {
        self.heights
            .get((index % RING as u64) as usize)
            .copied()
            .unwrap_or([0.0; 2])
    }

    /// Height (m) and slope (m/m) of track `track` (0 left, 1 right) at distance `s_m`,
    /// averaged over a 0.15 m contact patch (tyre enveloping). `s_m` must lie within the
    /// last 400 m generated.
    pub fn height_and_slope(&self, s_m: f64, track: usize) -> (f64, f64) {
        let x = (s_m / GRID_STEP_M).max(1.0);
        // x >= 1: truncation is the floor.
        let j = x as u64;
        let frac = x - j as f64;
        let at = |i: u64| {
            self.patch
                .get((i % RING as u64) as usize)
                .and_then(|p| p.get(track))
                .copied()
                .unwrap_or(0.0)
        };
        let (h0, h1) = (at(j), at(j.saturating_add(1)));
        (h0 + frac * (h1 - h0), (h1 - h0) / GRID_STEP_M)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Flat(RoadClass, Vec<Feature>);
    impl Surface for Flat {
        fn class_at(&self, _: f64) -> RoadClass {
            self.0
        }
        fn features(&self) -> &[Feature] {
            &self.1
        }
    }

    #[test]
    fn rear_reads_the_road_the_front_read() {
        let mut road = Road::new(Stream::new(1, 1), Stream::new(1, 2));
        let surface = Flat(RoadClass::C, vec![]);
        road.extend_to(10.0, &surface);
        let front = road.height_and_slope(10.0, 0);
        road.extend_to(12.7, &surface);
        assert_eq!(road.height_and_slope(10.0, 0), front);
    }

    #[test]
    fn the_height_is_the_contact_patch_mean_joined_linearly() {
        let mut road = Road::new(Stream::new(3, 1), Stream::new(3, 2));
        road.extend_to(30.0, &Flat(RoadClass::D, vec![]));
        let raw = |i: u64, t: usize| road.point(i)[t];
        let patch = |i: u64, t: usize| (raw(i - 1, t) + raw(i, t) + raw(i + 1, t)) / 3.0;
        for (s, t) in [(5.0, 0), (17.37, 1), (29.99, 0)] {
            let j = (s / GRID_STEP_M) as u64;
            let frac = s / GRID_STEP_M - j as f64;
            let (h, slope) = road.height_and_slope(s, t);
            let (h0, h1) = (patch(j, t), patch(j + 1, t));
            assert!((h - (h0 + frac * (h1 - h0))).abs() < 1e-15, "{s}: {h}");
            assert!(
                (slope - (h1 - h0) / GRID_STEP_M).abs() < 1e-12,
                "{s}: {slope}"
            );
        }
    }

    #[test]
    fn pothole_is_on_its_track_only() {
        let feature = Feature::Pothole {
            start_m: 5.0,
            length_m: 0.6,
            depth_m: 0.04,
            tracks: [true, false],
        };
        let mut road = Road::new(Stream::new(2, 1), Stream::new(2, 2));
        road.extend_to(20.0, &Flat(RoadClass::A, vec![feature]));
        let (l, _) = road.height_and_slope(5.3, 0);
        let (r, _) = road.height_and_slope(5.3, 1);
        assert!(l < -0.02, "{l}");
        assert!(r.abs() < 0.01, "{r}");
    }
}
