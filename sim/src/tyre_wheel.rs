//! One wheel's rotation: the rim-belt torsional mode, the tyre's run-out, the toothed
//! encoder ring with its edge errors, and the ABS ECU's speed computations from the edges.

use std::f64::consts::PI;

use nalgebra::{Matrix2, Matrix3, Vector2};

use crate::rng::Stream;
use itpms_core::TorsionDescription;

/// Number of recent edge times kept per wheel.
const EDGE_RING: usize = 128;

/// Exact discretisation of the torsional oscillator `J th'' + c th' + k th = T`.
#[derive(Clone, Copy, Debug)]
struct Torsion {
    phi: Matrix2<f64>,
    gamma: Vector2<f64>,
    frequency_hz: f64,
}

impl Torsion {
    fn new(p: &TorsionDescription, frequency_hz: f64, dt_s: f64) -> Self {
        let w = 2.0 * PI * frequency_hz;
        #[rustfmt::skip]
        let m = Matrix3::new(
            0.0, dt_s, 0.0,
            -w * w * dt_s, -2.0 * p.damping_ratio * w * dt_s, dt_s / p.inertia_kg_m2,
            0.0, 0.0, 0.0,
        );
        let e = m.exp();
        Torsion {
            phi: e.fixed_view::<2, 2>(0, 0).into_owned(),
            gamma: e.fixed_view::<2, 1>(0, 2).into_owned(),
            frequency_hz,
        }
    }
}

/// The rotating wheel of one corner.
#[derive(Clone, Debug)]
pub struct WheelRotation {
    params: TorsionDescription,
    torsion: Torsion,
    torsion_state: Vector2<f64>,
    /// Rim angle within the current revolution, rad.
    angle_rad: f64,
    /// Index of the next edge to pass.
    next_edge: usize,
    /// Edge positions within a revolution, rad.
    edge_angles: Vec<f64>,
    pitch_rad: f64,
    runout_phase: f64,
    /// Ring of recent edge times, s.
    edges: [f64; EDGE_RING],
    edge_count: u64,
    dt_s: f64,
}

impl WheelRotation {
    /// A wheel with `teeth` teeth whose edges sit off their nominal place by a normal error
    /// of `edge_error_sd` pitches (clamped to +-0.3).
    pub fn new(
        params: TorsionDescription,
        teeth: u16,
        edge_error_sd: f64,
        dt_s: f64,
        rng: &mut Stream,
    ) -> Self {
        let n = usize::from(teeth.max(1));
        let pitch = 2.0 * PI / n as f64;
        let edge_angles = (0..n)
            .map(|k| (k as f64 + 0.5 + (edge_error_sd * rng.normal()).clamp(-0.3, 0.3)) * pitch)
            .collect();
        WheelRotation {
            torsion: Torsion::new(&params, params.frequency_hz, dt_s),
            params,
            torsion_state: Vector2::zeros(),
            angle_rad: rng.uniform(0.0, 2.0 * PI),
            next_edge: 0,
            edge_angles,
            pitch_rad: pitch,
            runout_phase: rng.uniform(0.0, 2.0 * PI),
            edges: [f64::NEG_INFINITY; EDGE_RING],
            edge_count: 0,
            dt_s,
        }
        .with_next_edge()
    }

    fn with_next_edge(mut self) -> Self {
        self.next_edge = self
            .edge_angles
            .iter()
            .position(|&a| a > self.angle_rad)
            .unwrap_or(self.edge_angles.len());
        self
    }

    /// The torsional resonance currently modelled, Hz.
    pub fn torsional_frequency_hz(&self) -> f64 {
        self.torsion.frequency_hz
    }

    /// Sets the torsional resonance (re-discretises only when it moved by more than 0.02 %).
    pub fn set_torsional_frequency(&mut self, frequency_hz: f64) {
        if (frequency_hz / self.torsion.frequency_hz - 1.0).abs() > 2e-4 {
            self.torsion = Torsion::new(&self.params, frequency_hz, self.dt_s);
        }
    }

    /// Run-out factor of the rolling radius at the current angle: `1 + eps cos(angle)`.
    pub fn runout_factor(&self, runout_fraction: f64) -> f64 {
        // libm's cos: the same to the last bit or so, and a few times faster than the
        // platform's (this runs four times every simulated millisecond).
        1.0 + runout_fraction * libm::cos(self.angle_rad + self.runout_phase)
    }

    /// Advances one step: the rim turns at the kinematic speed `omega_kin` plus the torsional
    /// deviation excited by `torque_nm`; edges passed are appended to `edges_out` (times).
    /// Returns the rim speed, rad/s.
    pub fn step(
        &mut self,
        t_s: f64,
        omega_kin: f64,
        torque_nm: f64,
        edges_out: &mut Vec<f64>,
    ) -> f64 {
        self.torsion_state = self.torsion.phi * self.torsion_state + self.torsion.gamma * torque_nm;
        let omega = (omega_kin + self.torsion_state.y).max(0.0);
        let mut a0 = self.angle_rad;
        let mut a1 = a0 + omega * self.dt_s;
        loop {
            match self.edge_angles.get(self.next_edge) {
                Some(&e) if e <= a1 => {
                    let frac = if a1 > a0 {
                        ((e - a0) / (a1 - a0)).clamp(0.0, 1.0)
                    } else {
                        1.0
                    };
                    let t_edge = t_s - self.dt_s + frac * self.dt_s;
                    let slot = (self.edge_count % EDGE_RING as u64) as usize;
                    if let Some(cell) = self.edges.get_mut(slot) {
                        *cell = t_edge;
                    }
                    self.edge_count += 1;
                    if edges_out.len() < edges_out.capacity() {
                        edges_out.push(t_edge);
                    }
                    self.next_edge += 1;
                }
                Some(_) => break,
                None if a1 >= 2.0 * PI => {
                    // Every edge of this revolution passed: continue in the next one.
                    a0 -= 2.0 * PI;
                    a1 -= 2.0 * PI;
                    self.next_edge = 0;
                }
                None => break,
            }
        }
        self.angle_rad = a1;
        omega
    }

    fn edge(&self, back: u64) -> f64 {
        if back >= self.edge_count || back >= EDGE_RING as u64 {
            return f64::NEG_INFINITY;
        }
        let i = (self.edge_count - 1 - back) % EDGE_RING as u64;
        self.edges
            .get(i as usize)
            .copied()
            .unwrap_or(f64::NEG_INFINITY)
    }

    /// The ABS ECU's wheel speed at `now_s` from the edges of the last `window_s` (at least
    /// one edge interval), with the nominal pitch; 0 when no edge came for 0.25 s.
    pub fn abs_speed(&self, now_s: f64, window_s: f64) -> f64 {
        let last = self.edge(0);
        let age = now_s - last;
        if age.is_nan() || age >= 0.25 {
            return 0.0;
        }
        let mut back = 1;
        while back < EDGE_RING as u64 - 1 && self.edge(back) > last - window_s {
            back += 1;
        }
        let first = self.edge(back);
        if !first.is_finite() || last <= first {
            return 0.0;
        }
        let speed = back as f64 * self.pitch_rad / (last - first);
        // Slowing down: no edge for longer than the last interval bounds the speed.
        let since = now_s - last;
        if since > (last - first) / back as f64 {
            speed.min(self.pitch_rad / since)
        } else {
            speed
        }
    }

    /// The per-tooth speed of the latest edge pair (the high-rate signal), rad/s.
    pub fn tooth_speed(&self, now_s: f64) -> f64 {
        let (a, b) = (self.edge(0), self.edge(1));
        let age = now_s - a;
        if age.is_nan() || age >= 0.25 || a.partial_cmp(&b) != Some(std::cmp::Ordering::Greater) {
            return 0.0;
        }
        self.pitch_rad / (a - b)
    }

    /// Forgets the torsional motion (after a stop with the ignition off).
    pub fn settle(&mut self) {
        self.torsion_state = Vector2::zeros();
        self.edges = [f64::NEG_INFINITY; EDGE_RING];
        self.edge_count = 0;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn perfect_encoder_measures_constant_speed_exactly() {
        let mut rng = Stream::new(1, 1);
        let mut w = WheelRotation::new(TorsionDescription::default(), 48, 0.0, 1e-3, &mut rng);
        let mut edges = Vec::with_capacity(64);
        let mut t = 0.0;
        for _ in 0..2000 {
            t += 1e-3;
            w.step(t, 80.0, 0.0, &mut edges);
            edges.clear();
        }
        assert!(
            (w.abs_speed(t, 0.01) - 80.0).abs() < 1e-6,
            "{}",
            w.abs_speed(t, 0.01)
        );
        assert!((w.tooth_speed(t) - 80.0).abs() < 1e-6);
        // 80 rad/s for 2 s with 48 teeth: about 1222 edges.
        assert!(
            w.edge_count > 1200 && w.edge_count < 1245,
            "{}",
            w.edge_count
        );
    }

    #[test]
    fn torsional_mode_rings_at_its_frequency() {
        let p = TorsionDescription::default();
        let t = Torsion::new(&p, 45.0, 1e-4);
        let mut x = Vector2::new(0.0, 1.0);
        let mut crossings = Vec::new();
        let mut prev = x.y;
        for k in 0..2000 {
            x = t.phi * x;
            if prev < 0.0 && x.y >= 0.0 {
                crossings.push(k as f64 * 1e-4);
            }
            prev = x.y;
        }
        let period = (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
        let damped = 45.0 * (1.0 - p.damping_ratio * p.damping_ratio).sqrt();
        assert!((1.0 / period - damped).abs() < 0.1, "{}", 1.0 / period);
    }
}
