//! Running mean and variance: the observation Z-score (eq. 17) and the value-target
//! normalisation (eq. 19).

use serde::{Deserialize, Serialize};

/// Running mean and variance (Chan et al.'s parallel update), for the observation
/// Z-score (eq. 17) and the value-target normalisation (eq. 19).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct RunningStats {
    /// Per-feature mean.
    pub mean: Vec<f64>,
    /// Per-feature variance.
    pub var: Vec<f64>,
    /// Samples seen (starts at a tiny value so the first update dominates).
    pub count: f64,
}

impl RunningStats {
    /// Statistics of `dim` features.
    pub fn new(dim: usize) -> RunningStats {
        RunningStats {
            mean: vec![0.0; dim],
            var: vec![1.0; dim],
            count: 1e-4,
        }
    }

    /// Adds the rows of `xs` (`n × dim`).
    pub fn update(&mut self, xs: &[f32]) {
        let d = self.mean.len();
        let n = xs.len() / d;
        if n == 0 {
            return;
        }
        for k in 0..d {
            let col = (0..n).map(|i| xs[i * d + k] as f64);
            let bm = col.clone().sum::<f64>() / n as f64;
            let bv = col.map(|x| (x - bm).powi(2)).sum::<f64>() / n as f64;
            let delta = bm - self.mean[k];
            let tot = self.count + n as f64;
            self.mean[k] += delta * n as f64 / tot;
            let m2 = self.var[k] * self.count
                + bv * n as f64
                + delta * delta * self.count * n as f64 / tot;
            self.var[k] = m2 / tot;
        }
        self.count += n as f64;
    }

    /// Standard deviations with a floor, as f32.
    pub fn std_f32(&self) -> Vec<f32> {
        self.var
            .iter()
            .map(|v| (v + 1e-8).sqrt().max(1e-4) as f32)
            .collect()
    }

    /// Means as f32.
    pub fn mean_f32(&self) -> Vec<f32> {
        self.mean.iter().map(|&m| m as f32).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn running_stats_match_batch_statistics() {
        let mut s = RunningStats::new(1);
        let xs: Vec<f32> = (0..100).map(|i| i as f32).collect();
        s.update(&xs[..30]);
        s.update(&xs[30..]);
        assert!((s.mean[0] - 49.5).abs() < 1e-3);
        assert!((s.var[0] - 833.25).abs() < 0.5);
    }
}
