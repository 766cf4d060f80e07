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
    /// masked bin.
    pub fn finish_window(&mut self) -> Option<(f64, f64)> {
        let blocks = self.blocks;
        self.blocks = 0;
        let result = if blocks == 0 {
            None
        } else {
            // Mean power per bin over the blocks that saw it; three-bin smoothing over the
            // bins that have a value.
            let value = |i: usize| -> Option<f64> {
                match (self.power.get(i), self.counts.get(i)) {
                    (Some(&p), Some(&c)) if c > 0 => Some(p / f64::from(c)),
                    _ => None,
                }
            };
            let smooth = |i: usize| -> Option<f64> {
                let centre = value(i)?;
                let (mut sum, mut weight) = (0.5 * centre, 0.5);
                for j in [i.wrapping_sub(1), i + 1] {
                    if let Some(v) = value(j) {
                        sum += 0.25 * v;
                        weight += 0.25;
                    }
                }
                Some(sum / weight)
            };
            let n = self.power.len();
            let (mut best, mut best_v) = (0usize, f64::NEG_INFINITY);
            let (mut total, mut seen) = (0.0, 0usize);
            for i in 0..n {
                if let Some(v) = value(i) {
                    total += v;
                    seen += 1;
                }
                if i == 0 || i + 1 >= n {
                    continue;
                }
                if let Some(v) = smooth(i)
                    && v > best_v
                {
                    best = i;
                    best_v = v;
                }
            }
            let mean = total / seen.max(1) as f64;
            match (smooth(best.wrapping_sub(1)), smooth(best), smooth(best + 1)) {
                (Some(a), Some(b), Some(c)) if best > 0 && mean > 0.0 => {
                    let denom = a - 2.0 * b + c;
                    let delta = if denom < 0.0 {
                        0.5 * (a - c) / denom
                    } else {
                        0.0
                    };
                    let f = self.f0_hz + (best as f64 + delta.clamp(-0.5, 0.5)) * self.df_hz;
                    Some((f, b / mean))
                }
                _ => None,
            }
        };
        self.clear_window();
        result
    }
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
}
