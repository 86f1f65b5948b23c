//! Signal helpers for the stance curves: linear resampling and peak counting.

/// Linear interpolation of (xs, ys) (xs increasing) at `at`, clamped at the ends.
pub fn resample(xs: &[f64], ys: &[f64], at: &[f64]) -> Vec<f64> {
    at.iter()
        .map(|&q| {
            if q <= xs[0] {
                return ys[0];
            }
            if q >= xs[xs.len() - 1] {
                return ys[ys.len() - 1];
            }
            let i = xs.partition_point(|&v| v <= q).max(1) - 1;
            let a = (q - xs[i]) / (xs[i + 1] - xs[i]);
            ys[i] * (1.0 - a) + ys[i + 1] * a
        })
        .collect()
}

/// Number of local maxima with topographic prominence ≥ `min_prom`.
pub fn count_peaks(y: &[f64], min_prom: f64) -> usize {
    let n = y.len();
    let mut count = 0;
    let mut i = 1;
    while i + 1 < n {
        // plateau-aware local maximum
        if y[i] > y[i - 1] {
            let mut j = i;
            while j + 1 < n && y[j + 1] == y[i] {
                j += 1;
            }
            if j + 1 < n && y[j + 1] < y[i] || j + 1 == n {
                let peak = y[i];
                let mut left_min = peak;
                let mut k = i;
                while k > 0 {
                    k -= 1;
                    if y[k] > peak {
                        break;
                    }
                    left_min = left_min.min(y[k]);
                }
                let mut right_min = peak;
                let mut k = j;
                while k + 1 < n {
                    k += 1;
                    if y[k] > peak {
                        break;
                    }
                    right_min = right_min.min(y[k]);
                }
                if peak - left_min.max(right_min) >= min_prom {
                    count += 1;
                }
            }
            i = j + 1;
        } else {
            i += 1;
        }
    }
    count
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn peaks_by_prominence() {
        let two = [0.0, 1.0, 0.5, 1.1, 0.0];
        assert_eq!(count_peaks(&two, 0.02), 2);
        let shallow = [0.0, 1.0, 0.99, 1.05, 0.0];
        assert_eq!(count_peaks(&shallow, 0.02), 1);
        assert_eq!(count_peaks(&[0.0, 1.0, 0.0], 0.02), 1);
    }

    #[test]
    fn resample_is_linear() {
        let v = resample(&[0.0, 10.0], &[0.0, 1.0], &[0.0, 2.5, 10.0, 11.0]);
        assert_eq!(v, vec![0.0, 0.25, 1.0, 1.0]);
    }
}
