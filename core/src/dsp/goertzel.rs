//! A Goertzel filter bank: the power spectrum of a signal on fixed frequency bins, block by
//! block, with a Hann window, in constant memory and without an FFT.

use alloc::vec;
use alloc::vec::Vec;
use core::f64::consts::PI;

/// Power at evenly spaced frequencies over blocks of `block_len` samples.
#[derive(Clone, Debug, PartialEq)]
pub struct GoertzelBank {
    coeff: Vec<f64>,
    /// The two latest filter states per bin; `state[latest]` holds the newer (`s[n-1]`), the
    /// other the older (`s[n-2]`), which each sample overwrites with the new state.
    state: [Vec<f64>; 2],
    latest: usize,
    /// Accumulated power per bin over the blocks of the current window.
    power: Vec<f64>,
    /// Blocks accumulated per bin (bins near a masked line skip a block).
    counts: Vec<u32>,
    /// Fundamental of the lines to leave out, Hz (0: none), and their half width, Hz.
    mask: (f64, f64),
    blocks: u32,
    block_len: u32,
    n: u32,
    /// Windowed samples waiting for the next, so that the bins' recursion runs over four
    /// samples per pass (a quarter of the state loads and stores; the same arithmetic).
    pending: [f64; 3],
    /// How many of `pending` are waiting.
    pending_len: usize,
    window_step: (f64, f64),
    window_rot: (f64, f64),
    f0_hz: f64,
    df_hz: f64,
}

impl GoertzelBank {
    /// `bins` frequencies from `f0_hz` in steps of `df_hz`, at sampling rate `fs`, blocks of
    /// `block_len` samples.
    pub fn new(f0_hz: f64, df_hz: f64, bins: usize, fs: f64, block_len: u32) -> Self {
        let coeff = (0..bins)
            .map(|k| 2.0 * libm::cos(2.0 * PI * (f0_hz + k as f64 * df_hz) / fs))
            .collect();
        let step = 2.0 * PI / f64::from(block_len.max(1));
        GoertzelBank {
            coeff,
            state: [vec![0.0; bins], vec![0.0; bins]],
            latest: 0,
            power: vec![0.0; bins],
            counts: vec![0; bins],
            mask: (0.0, 0.0),
            blocks: 0,
            block_len: block_len.max(1),
            n: 0,
            pending: [0.0; 3],
            pending_len: 0,
            window_step: (libm::cos(step), libm::sin(step)),
            window_rot: (1.0, 0.0),
            f0_hz,
            df_hz,
        }
    }

    /// Retunes the bank to sampling rate `fs` and blocks of `block_len` samples, in place
    /// (nothing is allocated), and drops what was accumulated.
    pub fn retune(&mut self, fs: f64, block_len: u32) {
        for (k, c) in self.coeff.iter_mut().enumerate() {
            *c = 2.0 * libm::cos(2.0 * PI * (self.f0_hz + k as f64 * self.df_hz) / fs);
        }
        self.block_len = block_len.max(1);
        let step = 2.0 * PI / f64::from(self.block_len);
        self.window_step = (libm::cos(step), libm::sin(step));
        self.abandon_block();
        for (p, c) in self.power.iter_mut().zip(self.counts.iter_mut()) {
            *p = 0.0;
            *c = 0;
        }
        self.blocks = 0;
    }

    /// Leaves the harmonics of `fundamental_hz` (within `half_width_hz`) out of the blocks
    /// that end from now on: the lines of a periodic disturbance such as the encoder's tooth
    /// errors, which repeat every wheel revolution. `fundamental_hz <= 0` masks nothing.
    pub fn set_mask(&mut self, fundamental_hz: f64, half_width_hz: f64) {
        self.mask = if fundamental_hz.is_finite() && half_width_hz.is_finite() {
            (fundamental_hz, half_width_hz)
        } else {
            (0.0, 0.0)
        };
    }

    fn masked(&self, k: usize) -> bool {
        let (f1, hw) = self.mask;
        if f1 <= 0.0 {
            return false;
        }
        let f = self.f0_hz + k as f64 * self.df_hz;
        let nearest = libm::round(f / f1) * f1;
        nearest > 0.0 && libm::fabs(f - nearest) < hw
    }

    /// Feeds one sample; at the end of a block its power spectrum is added to the window.
    pub fn push(&mut self, x: f64) {
        // Hann window by a rotating phasor: w = 0.5 - 0.5 cos(2 pi n / N).
        let w = 0.5 - 0.5 * self.window_rot.0;
        let (c, s) = self.window_rot;
        let (dc, ds) = self.window_step;
        self.window_rot = (c * dc - s * ds, c * ds + s * dc);
        let xw = x * w;
        self.n += 1;
        if self.n < self.block_len && self.pending_len < self.pending.len() {
            if let Some(slot) = self.pending.get_mut(self.pending_len) {
                *slot = xw;
            }
            self.pending_len += 1;
            return;
        }
        let waiting = self.pending_len;
        self.pending_len = 0;
        let [p0, p1, p2] = self.pending;
        match waiting {
            3 => self.steps4([p0, p1, p2, xw]),
            2 => {
                self.steps2(p0, p1);
                self.step1(xw);
            }
            1 => self.steps2(p0, xw),
            _ => self.step1(xw),
        }
        if self.n >= self.block_len {
            let [a, b] = &self.state;
            let (s1, s2) = if self.latest == 0 { (a, b) } else { (b, a) };
            for (k, ((s1, s2), &g)) in s1.iter().zip(s2).zip(&self.coeff).enumerate() {
                let masked = self.masked(k);
                if let (Some(p), Some(c)) = (self.power.get_mut(k), self.counts.get_mut(k))
                    && !masked
                {
                    *p += s1 * s1 + s2 * s2 - g * s1 * s2;
                    *c += 1;
                }
            }
            self.abandon_block();
            self.blocks += 1;
        }
    }

    /// The newer and older filter states of every bin, and the coefficients.
    fn states(&mut self) -> (&mut [f64], &mut [f64], &[f64]) {
        let [a, b] = &mut self.state;
        let (s1, s2) = if self.latest == 0 { (a, b) } else { (b, a) };
        (s1, s2, &self.coeff)
    }

    /// One step of `s[n] = x[n] + c s[n-1] - s[n-2]`, written over `s[n-2]`.
    fn step1(&mut self, x: f64) {
        let (s1, s2, coeff) = self.states();
        for ((s2, s1), &k) in s2.iter_mut().zip(s1.iter()).zip(coeff) {
            *s2 = x + k * *s1 - *s2;
        }
        self.latest ^= 1;
    }

    /// Two steps of the same recursion in one pass (the newer slot stays the newer).
    fn steps2(&mut self, x0: f64, x1: f64) {
        let (s1, s2, coeff) = self.states();
        for ((s2, s1), &k) in s2.iter_mut().zip(s1.iter_mut()).zip(coeff) {
            let a = x0 + k * *s1 - *s2;
            let b = x1 + k * a - *s1;
            *s2 = a;
            *s1 = b;
        }
    }

    /// Four steps of the same recursion in one pass.
    fn steps4(&mut self, x: [f64; 4]) {
        let (s1, s2, coeff) = self.states();
        for ((s2, s1), &k) in s2.iter_mut().zip(s1.iter_mut()).zip(coeff) {
            let a = x[0] + k * *s1 - *s2;
            let b = x[1] + k * a - *s1;
            let c = x[2] + k * b - a;
            let d = x[3] + k * c - b;
            *s2 = c;
            *s1 = d;
        }
    }

    /// Blocks accumulated in the current window.
    pub fn blocks(&self) -> u32 {
        self.blocks
    }

    /// The current window's accumulated power and block count per bin (for snapshots).
    pub fn window(&self) -> (&[f64], &[u32]) {
        (&self.power, &self.counts)
    }

    /// Sets the current window from [`window`](Self::window) and its block count; `false`
    /// (and nothing changed) if the sizes differ or a value is not a finite power.
    pub fn set_window(&mut self, power: &[f64], counts: &[u32], blocks: u32) -> bool {
        if power.len() != self.power.len()
            || counts.len() != self.counts.len()
            || power.iter().any(|p| !(p.is_finite() && *p >= 0.0))
        {
            return false;
        }
        self.power.copy_from_slice(power);
        self.counts.copy_from_slice(counts);
        self.blocks = blocks;
        true
    }

    /// The current window's mean power per bin (the blocks' Hann-windowed `|X_k|^2`; white
    /// noise of variance `s^2` per sample gives `s^2 * 3 N / 8` in every bin, `N` the block
    /// length) into `out`, and the number of blocks; then starts a new window. A bin that no
    /// block saw (masked) gets NaN. Nothing is written if `out` has not one slot per bin.
    pub fn take_mean_power(&mut self, out: &mut [f64]) -> u32 {
        let blocks = self.blocks;
        if out.len() == self.power.len() {
            for ((o, p), c) in out.iter_mut().zip(&self.power).zip(&self.counts) {
                *o = if *c > 0 { p / f64::from(*c) } else { f64::NAN };
            }
        }
        self.clear_window();
        blocks
    }

    /// Drops the current window's accumulated blocks (the block in progress continues).
    pub fn clear_window(&mut self) {
        self.blocks = 0;
        for c in &mut self.counts {
            *c = 0;
        }
        for p in &mut self.power {
            *p = 0.0;
        }
    }

    /// The block length, samples.
    pub fn block_len(&self) -> u32 {
        self.block_len
    }

    /// The frequency of bin `k`, Hz.
    pub fn bin_hz(&self, k: usize) -> f64 {
        self.f0_hz + k as f64 * self.df_hz
    }

    /// Drops the block in progress (after a gap or outside conditions).
    pub fn abandon_block(&mut self) {
        // No sample since the last block ended or was dropped: the states are already zero.
        if self.n == 0 {
            return;
        }
        for s in self.state.iter_mut().flatten() {
            *s = 0.0;
        }
        self.n = 0;
        self.pending_len = 0;
        self.window_rot = (1.0, 0.0);
    }

    /// The peak of the window's spectrum, refined by a parabola through the three highest
    /// bins, and its prominence (peak over the mean of the band); then starts a new window.
    /// `None` if no block was accumulated or the peak sits on the band edge or next to a
    /// masked bin. For a line (a sine); a broad resonance is better found by
    /// [`finish_window_broad`](Self::finish_window_broad).
    pub fn finish_window(&mut self) -> Option<(f64, f64)> {
        let result = self.peak().and_then(|peak| {
            let (a, b, c) = (
                peak.smooth(peak.best.wrapping_sub(1))?,
                peak.smooth(peak.best)?,
                peak.smooth(peak.best + 1)?,
            );
            let denom = a - 2.0 * b + c;
            let delta = if denom < 0.0 {
                0.5 * (a - c) / denom
            } else {
                0.0
            };
            Some((
                self.f0_hz + (peak.best as f64 + delta.clamp(-0.5, 0.5)) * self.df_hz,
                peak.prominence,
            ))
        });
        self.clear_window();
        result
    }

    /// The peak of a broad resonance in the window's spectrum and its prominence (peak over
    /// the mean of the band); then starts a new window. The highest bin of the smoothed
    /// spectrum is refined by the vertex of the least-squares parabola through the log
    /// powers of the bins within `half_width_bins` of it that have a value: a resonance
    /// several bins wide is located by many bins instead of the three that a line needs,
    /// and the scatter of one window's estimate falls accordingly. `None` if no block was
    /// accumulated, the peak sits on the band edge, fewer than five bins of the span have
    /// a value, or the log powers there are not concave.
    pub fn finish_window_broad(&mut self, half_width_bins: usize) -> Option<(f64, f64)> {
        let result = self.peak().and_then(|peak| {
            let lo = peak.best.saturating_sub(half_width_bins);
            let hi = peak.best.saturating_add(half_width_bins);
            let points = (lo..=hi).filter_map(|i| {
                let v = peak.value(i)?;
                (v > 0.0).then(|| (i as f64 - peak.best as f64, libm::log(v)))
            });
            let vertex = parabola_vertex(points, 5)?;
            let span = half_width_bins as f64;
            Some((
                self.f0_hz + (peak.best as f64 + vertex.clamp(-span, span)) * self.df_hz,
                peak.prominence,
            ))
        });
        self.clear_window();
        result
    }

    /// The window's mean spectrum and its highest smoothed bin (not on the band's edge).
    fn peak(&self) -> Option<Peak<'_>> {
        if self.blocks == 0 {
            return None;
        }
        let mut peak = Peak {
            power: &self.power,
            counts: &self.counts,
            best: 0,
            prominence: 0.0,
        };
        let n = self.power.len();
        let (mut best_v, mut total, mut seen) = (f64::NEG_INFINITY, 0.0, 0usize);
        for i in 0..n {
            if let Some(v) = peak.value(i) {
                total += v;
                seen += 1;
            }
            if i == 0 || i + 1 >= n {
                continue;
            }
            if let Some(v) = peak.smooth(i)
                && v > best_v
            {
                peak.best = i;
                best_v = v;
            }
        }
        let mean = total / seen.max(1) as f64;
        if peak.best == 0 || mean.is_nan() || mean <= 0.0 {
            return None;
        }
        peak.prominence = peak.smooth(peak.best)? / mean;
        Some(peak)
    }
}

/// A window's mean spectrum and the bin holding its smoothed maximum.
struct Peak<'a> {
    power: &'a [f64],
    counts: &'a [u32],
    best: usize,
    prominence: f64,
}

impl Peak<'_> {
    /// Mean power of bin `i` over the blocks that saw it.
    fn value(&self, i: usize) -> Option<f64> {
        match (self.power.get(i), self.counts.get(i)) {
            (Some(&p), Some(&c)) if c > 0 => Some(p / f64::from(c)),
            _ => None,
        }
    }

    /// Three-bin smoothing over the bins that have a value.
    fn smooth(&self, i: usize) -> Option<f64> {
        let centre = self.value(i)?;
        let (mut sum, mut weight) = (0.5 * centre, 0.5);
        for j in [i.wrapping_sub(1), i + 1] {
            if let Some(v) = self.value(j) {
                sum += 0.25 * v;
                weight += 0.25;
            }
        }
        Some(sum / weight)
    }
}

/// The abscissa of the vertex of the least-squares parabola `y = a + b x + c x^2` through
/// `points`; `None` with fewer than `min_points` points, a singular fit or one that is not
/// concave (`c >= 0`).
fn parabola_vertex(points: impl Iterator<Item = (f64, f64)>, min_points: usize) -> Option<f64> {
    // Sums of x^k (k = 0..4) and of x^k y (k = 0..2).
    let (mut sx, mut sy) = ([0.0f64; 5], [0.0f64; 3]);
    let mut count = 0usize;
    for (x, y) in points {
        let mut xk = 1.0;
        for (k, s) in sx.iter_mut().enumerate() {
            *s += xk;
            if let Some(t) = sy.get_mut(k) {
                *t += xk * y;
            }
            xk *= x;
        }
        count += 1;
    }
    if count < min_points.max(3) {
        return None;
    }
    let [s0, s1, s2, s3, s4] = sx;
    let [t0, t1, t2] = sy;
    // The normal equations by Cramer's rule; only b and c are needed.
    let det3 = |m: [[f64; 3]; 3]| {
        m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
            - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
    };
    let d = det3([[s0, s1, s2], [s1, s2, s3], [s2, s3, s4]]);
    let b = det3([[s0, t0, s2], [s1, t1, s3], [s2, t2, s4]]) / d;
    let c = det3([[s0, s1, t0], [s1, s2, t1], [s2, s3, t2]]) / d;
    let vertex = -b / (2.0 * c);
    (d != 0.0 && c < 0.0 && vertex.is_finite()).then_some(vertex)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The textbook recursion, one sample per pass, for comparison.
    fn plain_power(f0: f64, df: f64, bins: usize, fs: f64, n: usize, xs: &[f64]) -> Vec<f64> {
        let coeff: Vec<f64> = (0..bins)
            .map(|k| 2.0 * libm::cos(2.0 * PI * (f0 + k as f64 * df) / fs))
            .collect();
        let mut power = vec![0.0; bins];
        let step = 2.0 * PI / n as f64;
        let (dc, ds) = (libm::cos(step), libm::sin(step));
        for block in xs.chunks_exact(n) {
            let mut s1 = vec![0.0; bins];
            let mut s2 = vec![0.0; bins];
            let mut rot = (1.0, 0.0);
            for &x in block {
                let w = 0.5 - 0.5 * rot.0;
                let (c, s) = rot;
                rot = (c * dc - s * ds, c * ds + s * dc);
                let xw = x * w;
                for k in 0..bins {
                    let new = xw + coeff[k] * s1[k] - s2[k];
                    s2[k] = s1[k];
                    s1[k] = new;
                }
            }
            for k in 0..bins {
                power[k] += s1[k] * s1[k] + s2[k] * s2[k] - coeff[k] * s1[k] * s2[k];
            }
        }
        power
    }

    #[test]
    fn four_samples_per_pass_give_the_plain_recursion_bit_for_bit() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let xs: Vec<f64> = (0..3 * 259)
            .map(|_| {
                state ^= state << 13;
                state ^= state >> 7;
                state ^= state << 17;
                (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
            })
            .collect();
        // Block lengths leaving 0 to 3 samples over groups of four.
        for n in [256usize, 257, 258, 259] {
            let mut bank = GoertzelBank::new(20.0, 0.5, 81, 250.0, n as u32);
            for &x in &xs[..3 * n] {
                bank.push(x);
            }
            let (power, counts) = bank.window();
            assert!(counts.iter().all(|&c| c == 3));
            let plain = plain_power(20.0, 0.5, 81, 250.0, n, &xs[..3 * n]);
            for (a, b) in power.iter().zip(&plain) {
                assert_eq!(a.to_bits(), b.to_bits(), "{n}: {a} vs {b}");
            }
        }
        // A block abandoned with samples waiting leaves nothing behind.
        let mut a = GoertzelBank::new(20.0, 0.5, 81, 250.0, 256);
        let mut b = a.clone();
        for &x in &xs[..3] {
            a.push(x);
        }
        a.abandon_block();
        for &x in &xs[..256] {
            a.push(x);
            b.push(x);
        }
        assert_eq!(a.window(), b.window());
    }

    #[test]
    fn finds_a_sine_between_bins() {
        let fs = 1000.0;
        let mut bank = GoertzelBank::new(28.0, 0.5, 81, fs, 2000);
        for i in 0..20_000 {
            let t = i as f64 / fs;
            bank.push(libm::sin(2.0 * PI * 44.3 * t) + 0.3 * libm::sin(2.0 * PI * 61.0 * t));
        }
        let (f, prominence) = bank.finish_window().unwrap();
        assert!((f - 44.3).abs() < 0.1, "{f}");
        assert!(prominence > 5.0);
    }

    #[test]
    fn retuning_equals_building_anew() {
        let mut fresh = GoertzelBank::new(28.0, 0.5, 81, 500.0, 1000);
        let mut retuned = GoertzelBank::new(28.0, 0.5, 81, 1000.0, 2000);
        retuned.push(1.0);
        retuned.retune(500.0, 1000);
        for i in 0..10_000 {
            let x = libm::sin(2.0 * PI * 47.3 * i as f64 / 500.0);
            fresh.push(x);
            retuned.push(x);
        }
        assert_eq!(fresh.finish_window(), retuned.finish_window());
    }

    #[test]
    fn white_noise_has_the_stated_scale() {
        // A deterministic pseudo-random sequence of unit variance (uniform on +-sqrt 3).
        let mut state = 0x2545_f491_4f6c_dd1du64;
        let mut bank = GoertzelBank::new(20.0, 1.0, 40, 500.0, 500);
        for _ in 0..500 * 400 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            bank.push((2.0 * u - 1.0) * 3f64.sqrt());
        }
        let mut p = [0.0; 40];
        assert_eq!(bank.take_mean_power(&mut p), 400);
        let mean = p.iter().sum::<f64>() / 40.0;
        let expected = 3.0 * 500.0 / 8.0;
        assert!((mean / expected - 1.0).abs() < 0.03, "{mean} vs {expected}");
        assert_eq!(bank.blocks(), 0);
    }

    #[test]
    fn masked_lines_do_not_win() {
        let fs = 1000.0;
        let mut bank = GoertzelBank::new(28.0, 0.5, 81, fs, 2000);
        // A strong line at 3 x 15 Hz and a weaker resonance-like tone at 52.2 Hz.
        bank.set_mask(15.0, 1.0);
        for i in 0..20_000 {
            let t = i as f64 / fs;
            bank.push(3.0 * libm::sin(2.0 * PI * 45.0 * t) + libm::sin(2.0 * PI * 52.2 * t));
        }
        let (f, _) = bank.finish_window().unwrap();
        assert!((f - 52.2).abs() < 0.15, "{f}");
    }

    #[test]
    fn the_parabola_through_a_gaussians_log_finds_its_centre_with_bins_missing() {
        let centre = 1.37;
        let points = (-8..=8).filter(|&i| i != 2 && i != -5).map(|i| {
            let x = f64::from(i);
            (
                x,
                libm::log(3.0 * libm::exp(-0.5 * (x - centre) * (x - centre) / 9.0)),
            )
        });
        let vertex = parabola_vertex(points, 5).unwrap();
        assert!((vertex - centre).abs() < 1e-9, "{vertex}");
        // Too few points, a line, a valley.
        let few = [(0.0, 1.0), (1.0, 2.0), (2.0, 1.5), (3.0, 0.0)];
        assert_eq!(parabola_vertex(few.into_iter(), 5), None);
        let line = (0..7).map(|i| (f64::from(i), 2.0 * f64::from(i)));
        assert_eq!(parabola_vertex(line, 5), None);
        let valley = (0..7).map(|i| (f64::from(i), f64::from((i - 3) * (i - 3))));
        assert_eq!(parabola_vertex(valley, 5), None);
    }

    /// White noise through a two-pole resonator at `fs` = 250 Hz, one window of `blocks`
    /// blocks of 2 s per call, from the generator state `rng`.
    fn resonance_window(bank: &mut GoertzelBank, rng: &mut u64, blocks: usize) {
        let (fs, f_pole, r) = (250.0, 44.3, 0.97);
        let theta = 2.0 * PI * f_pole / fs;
        let (a1, a2) = (2.0 * r * libm::cos(theta), -r * r);
        let (mut y1, mut y2) = (0.0, 0.0);
        for _ in 0..blocks * 500 + 200 {
            let mut x = 0.0;
            for _ in 0..4 {
                *rng ^= *rng << 13;
                *rng ^= *rng >> 7;
                *rng ^= *rng << 17;
                x += (*rng >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
            }
            let y = x + a1 * y1 + a2 * y2;
            (y2, y1) = (y1, y);
            bank.push(y);
        }
    }

    #[test]
    fn finds_a_broad_resonance_with_less_scatter_than_three_bins() {
        // The resonator's power peaks where cos(w) = (1 + r^2) cos(theta) / (2 r).
        let (fs, r) = (250.0, 0.97);
        let theta = 2.0 * PI * 44.3 / fs;
        let peak_hz = libm::acos((1.0 + r * r) * libm::cos(theta) / (2.0 * r)) * fs / (2.0 * PI);
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let (mut broad_err, mut three_err) = (Vec::new(), Vec::new());
        for _ in 0..40 {
            let mut bank = GoertzelBank::new(28.0, 0.5, 81, fs, 500);
            let mut same = bank.clone();
            let state = rng;
            resonance_window(&mut bank, &mut rng, 15);
            let mut again = state;
            resonance_window(&mut same, &mut again, 15);
            broad_err.push(bank.finish_window_broad(8).unwrap().0 - peak_hz);
            three_err.push(same.finish_window().unwrap().0 - peak_hz);
        }
        let rms = |e: &[f64]| libm::sqrt(e.iter().map(|x| x * x).sum::<f64>() / e.len() as f64);
        let mean = |e: &[f64]| e.iter().sum::<f64>() / e.len() as f64;
        // Unbiased within a tenth of the resonance's half-power width (about 2.4 Hz here)
        // and scattering less than the three highest bins do (0.16 against 0.26 Hz).
        assert!(mean(&broad_err).abs() < 0.25, "{}", mean(&broad_err));
        assert!(
            rms(&broad_err) < 0.8 * rms(&three_err),
            "{} vs {}",
            rms(&broad_err),
            rms(&three_err)
        );
    }
}
