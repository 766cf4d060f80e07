//! Welch power spectral density (Hann window, 50 % overlap) on realfft.

use realfft::RealFftPlanner;

/// One-sided Welch PSD of `x` sampled at `fs` (units^2 per unit of `fs`), segments of
/// `segment` points. Returns `(frequencies, psd)`; empty when `x` is shorter than a segment.
pub fn welch(x: &[f64], fs: f64, segment: usize) -> (Vec<f64>, Vec<f64>) {
    let n = segment.max(8);
    if x.len() < n {
        return (Vec::new(), Vec::new());
    }
    let mut planner = RealFftPlanner::<f64>::new();
    let fft = planner.plan_fft_forward(n);
    let window: Vec<f64> = (0..n)
        .map(|i| 0.5 - 0.5 * (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos())
        .collect();
    let u: f64 = window.iter().map(|w| w * w).sum();
    let mut input = fft.make_input_vec();
    let mut output = fft.make_output_vec();
    let mut psd = vec![0.0; n / 2 + 1];
    let mut count = 0usize;
    let mut start = 0;
    while start + n <= x.len() {
        let seg = x.get(start..start + n).unwrap_or(&[]);
        let mean = seg.iter().sum::<f64>() / n as f64;
        for ((i, s), w) in input.iter_mut().zip(seg).zip(&window) {
            *i = (s - mean) * w;
        }
        if fft.process(&mut input, &mut output).is_ok() {
            for (p, c) in psd.iter_mut().zip(&output) {
                *p += c.norm_sqr();
            }
            count += 1;
        }
        start += n / 2;
    }
    let scale = 1.0 / (fs * u * count.max(1) as f64);
    let last = psd.len() - 1;
    for (k, p) in psd.iter_mut().enumerate() {
        *p *= if k == 0 || k == last {
            scale
        } else {
            2.0 * scale
        };
    }
    let freqs = (0..=n / 2).map(|k| k as f64 * fs / n as f64).collect();
    (freqs, psd)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn white_noise_has_flat_psd_of_its_variance() {
        let mut rng = crate::rng::Stream::new(3, 3);
        let fs = 100.0;
        let x: Vec<f64> = (0..200_000).map(|_| rng.normal()).collect();
        let (f, p) = welch(&x, fs, 1024);
        assert_eq!(f.len(), 513);
        // Unit variance spread over 0..fs/2: one-sided level 2/fs.
        let mid: f64 = p[50..450].iter().sum::<f64>() / 400.0;
        assert!((mid / (2.0 / fs) - 1.0).abs() < 0.03, "{mid}");
    }

    #[test]
    fn sine_power_is_recovered() {
        let fs = 1000.0;
        let x: Vec<f64> = (0..100_000)
            .map(|i| 2.0 * (2.0 * std::f64::consts::PI * 125.0 * i as f64 / fs).sin())
            .collect();
        let (f, p) = welch(&x, fs, 2048);
        let df = f[1] - f[0];
        let power: f64 = p.iter().sum::<f64>() * df;
        assert!((power - 2.0).abs() < 0.02, "{power}");
    }
}
