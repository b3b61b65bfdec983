//! The dominant frequency of a sampled signal: where the force ripple sits.

use std::vec::Vec;

/// In-place radix-2 FFT of `re + j·im` (length a power of two).
fn fft(re: &mut [f64], im: &mut [f64]) {
    let n = re.len();
    let mut j = 0;
    for i in 1..n {
        let mut bit = n >> 1;
        while j & bit != 0 {
            j ^= bit;
            bit >>= 1;
        }
        j |= bit;
        if i < j {
            re.swap(i, j);
            im.swap(i, j);
        }
    }
    // twiddles e^{−j2πk/n}, k < n/2, computed once: stage `len` uses every (n/len)-th
    let twiddles: Vec<(f64, f64)> =
        (0..n / 2).map(|k| (-core::f64::consts::TAU * k as f64 / n as f64).sin_cos()).collect();
    let mut len = 2;
    while len <= n {
        let stride = n / len;
        for start in (0..n).step_by(len) {
            for k in 0..len / 2 {
                let (s, c) = twiddles[k * stride];
                let (a, b) = (start + k, start + k + len / 2);
                let (xr, xi) = (re[b] * c - im[b] * s, re[b] * s + im[b] * c);
                (re[b], im[b]) = (re[a] - xr, im[a] - xi);
                re[a] += xr;
                im[a] += xi;
            }
        }
        len <<= 1;
    }
}

/// The frequency of the largest peak of the spectrum of `samples`, taken every `period_s`,
/// Hz: mean removed, Hann window, zero-padded to twice the next power of two, the peak
/// placed between bins by a parabola through the log magnitudes; nothing below `2/(len·T)`
/// (2 Hz over one second) is reported, where the window's main lobe holds the removed mean.
/// `None` for fewer than eight samples, a non-finite one, or a signal that does not vary.
///
/// ```
/// use haptic_analysis::spectrum::dominant_frequency_hz;
/// let buzz: Vec<f64> = (0..1000).map(|k| 0.5 + 0.1 * (0.93 * k as f64).sin()).collect();
/// let f = dominant_frequency_hz(&buzz, 1e-3).unwrap();
/// assert!((f - 0.93 / std::f64::consts::TAU * 1e3).abs() < 0.5, "{f}");
/// assert_eq!(dominant_frequency_hz(&[0.5; 1000], 1e-3), None);
/// ```
#[must_use]
pub fn dominant_frequency_hz(samples: &[f64], period_s: f64) -> Option<f64> {
    let len = samples.len();
    if len < 8 {
        return None;
    }
    if samples.iter().any(|x| !x.is_finite()) {
        return None;
    }
    let mean = samples.iter().sum::<f64>() / len as f64;
    let spread = samples.iter().map(|x| (x - mean).abs()).fold(0.0, f64::max);
    if spread <= 1e-12 * (1.0 + mean.abs()) {
        return None;
    }
    let n = 2 * len.next_power_of_two();
    let mut re = Vec::with_capacity(n);
    re.extend(samples.iter().enumerate().map(|(k, x)| {
        let hann = 0.5 - 0.5 * (core::f64::consts::TAU * k as f64 / (len - 1) as f64).cos();
        (x - mean) * hann
    }));
    re.resize(n, 0.0);
    let mut im = std::vec![0.0; n];
    fft(&mut re, &mut im);
    let magnitude: Vec<f64> = (0..=n / 2).map(|k| (re[k] * re[k] + im[k] * im[k]).sqrt()).collect();
    // skip the bins the Hann window's main lobe (two bins of the unpadded length on either
    // side) smears the removed mean into: nothing below 2/(len·T) is reported
    let first = (2 * n).div_ceil(len);
    let peak = (first..magnitude.len()).max_by(|&a, &b| magnitude[a].total_cmp(&magnitude[b]))?;
    let offset = if peak + 1 < magnitude.len() && peak > first {
        let (a, b, c) = (magnitude[peak - 1].ln(), magnitude[peak].ln(), magnitude[peak + 1].ln());
        let curvature = a - 2.0 * b + c;
        if curvature < 0.0 {
            0.5 * (a - c) / curvature
        } else {
            0.0
        }
    } else {
        0.0
    };
    Some((peak as f64 + offset) / (n as f64 * period_s))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_a_tone_among_others_and_the_nyquist_buzz() {
        let two: Vec<f64> = (0..2000)
            .map(|k| {
                let t = k as f64 * 5e-4;
                0.3 * (core::f64::consts::TAU * 37.0 * t).sin()
                    + 0.1 * (core::f64::consts::TAU * 200.0 * t).cos()
            })
            .collect();
        let f = dominant_frequency_hz(&two, 5e-4).unwrap();
        assert!((f - 37.0).abs() < 0.2, "{f}");
        let buzz: Vec<f64> = (0..1000).map(|k| if k % 2 == 0 { 0.4 } else { 0.6 }).collect();
        let f = dominant_frequency_hz(&buzz, 1e-3).unwrap();
        assert!((f - 500.0).abs() < 0.5, "{f}");
    }
}
