//! Learning curves: aggregates the `metrics.csv` of several runs (seeds) per variant
//! into mean ± std over seeds on the common step grid, writes the numbers as CSV and
//! draws them as a self-contained SVG (no plotting dependency, no fonts to fetch).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::{bail, Context, Result};

/// One curve: a variant's mean and std over seeds at each step.
#[derive(Debug, Clone)]
pub struct Curve {
    /// Variant label.
    pub label: String,
    /// Environment steps.
    pub steps: Vec<f64>,
    /// Mean over seeds.
    pub mean: Vec<f64>,
    /// Standard deviation over seeds.
    pub std: Vec<f64>,
    /// Seeds aggregated.
    pub seeds: usize,
}

fn read_metric(path: &Path, metric: &str) -> Result<Vec<(f64, Option<f64>)>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .context("empty metrics file")?
        .split(',')
        .collect();
    let col = header
        .iter()
        .position(|h| *h == metric)
        .with_context(|| format!("{} has no column {metric}", path.display()))?;
    Ok(lines
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            (
                f[0].parse().unwrap_or(0.0),
                f.get(col).and_then(|v| v.parse().ok()),
            )
        })
        .collect())
}

/// Aggregates `runs` (variant label → run directories) on `metric`, carrying the last
/// value forward over rows where the metric is empty and smoothing with a trailing
/// moving average of `window` rows.
pub fn aggregate(
    runs: &BTreeMap<String, Vec<PathBuf>>,
    metric: &str,
    window: usize,
) -> Result<Vec<Curve>> {
    let mut curves = Vec::new();
    for (label, dirs) in runs {
        let mut series = Vec::new();
        for d in dirs {
            let rows = read_metric(&d.join("metrics.csv"), metric)?;
            let mut last = None;
            let filled: Vec<(f64, f64)> = rows
                .iter()
                .filter_map(|(s, v)| {
                    if v.is_some() {
                        last = *v;
                    }
                    last.map(|x| (*s, x))
                })
                .collect();
            let smooth: Vec<(f64, f64)> = (0..filled.len())
                .map(|i| {
                    let lo = i.saturating_sub(window.saturating_sub(1));
                    let w = &filled[lo..=i];
                    (
                        filled[i].0,
                        w.iter().map(|p| p.1).sum::<f64>() / w.len() as f64,
                    )
                })
                .collect();
            series.push(smooth);
        }
        let n = series.iter().map(|s| s.len()).min().unwrap_or(0);
        if n == 0 {
            bail!("variant {label}: no values of {metric}");
        }
        let mut c = Curve {
            label: label.clone(),
            steps: Vec::new(),
            mean: Vec::new(),
            std: Vec::new(),
            seeds: series.len(),
        };
        // Thin to at most 200 points.
        let stride = n.div_ceil(200).max(1);
        for i in (0..n).step_by(stride) {
            let vals: Vec<f64> = series.iter().map(|s| s[i].1).collect();
            let m = vals.iter().sum::<f64>() / vals.len() as f64;
            let v = vals.iter().map(|x| (x - m).powi(2)).sum::<f64>() / vals.len() as f64;
            c.steps.push(series[0][i].0);
            c.mean.push(m);
            c.std.push(v.sqrt());
        }
        curves.push(c);
    }
    Ok(curves)
}

/// The curves as CSV: `step,<label> mean,<label> std,...` (rows of the first curve's grid).
pub fn to_csv(curves: &[Curve]) -> String {
    let mut s = String::from("global_step");
    for c in curves {
        let _ = write!(s, ",{} mean,{} std", c.label, c.label);
    }
    s.push('\n');
    let n = curves.iter().map(|c| c.steps.len()).min().unwrap_or(0);
    for i in 0..n {
        let _ = write!(s, "{}", curves[0].steps[i]);
        for c in curves {
            let _ = write!(s, ",{:.5},{:.5}", c.mean[i], c.std[i]);
        }
        s.push('\n');
    }
    s
}

const COLOURS: [&str; 10] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#7f7f7f",
    "#bcbd22", "#17becf",
];

/// A line chart of mean ± std bands.
///
/// Long on purpose: one SVG document written top to bottom (frame, axes, bands,
/// lines, legend), each part a few `writeln!`s.
pub fn to_svg(curves: &[Curve], title: &str, y_label: &str) -> String {
    let (w, h, ml, mr, mt, mb) = (760.0, 440.0, 70.0, 190.0, 40.0, 50.0);
    let x_max = curves
        .iter()
        .flat_map(|c| c.steps.iter().copied())
        .fold(1.0, f64::max);
    let y_lo = curves
        .iter()
        .flat_map(|c| c.mean.iter().zip(&c.std).map(|(m, s)| m - s))
        .fold(f64::INFINITY, f64::min)
        .min(0.0);
    let y_hi = curves
        .iter()
        .flat_map(|c| c.mean.iter().zip(&c.std).map(|(m, s)| m + s))
        .fold(f64::NEG_INFINITY, f64::max)
        .max(y_lo + 1e-6);
    let px = |x: f64| ml + (w - ml - mr) * x / x_max;
    let py = |y: f64| mt + (h - mt - mb) * (1.0 - (y - y_lo) / (y_hi - y_lo));
    let mut s = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"DejaVu Sans, sans-serif\" font-size=\"12\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<text x=\"{}\" y=\"22\" font-size=\"15\" text-anchor=\"middle\">{title}</text>\n",
        (ml + w - mr) / 2.0
    );
    // Axes and ticks.
    for k in 0..=5 {
        let y = y_lo + (y_hi - y_lo) * k as f64 / 5.0;
        let _ = writeln!(
            s,
            "<line x1=\"{ml}\" x2=\"{}\" y1=\"{py:.1}\" y2=\"{py:.1}\" stroke=\"#ddd\"/><text x=\"{}\" y=\"{:.1}\" text-anchor=\"end\">{y:.2}</text>",
            w - mr,
            ml - 6.0,
            py(y) + 4.0,
            py = py(y)
        );
        let x = x_max * k as f64 / 5.0;
        let _ = writeln!(
            s,
            "<text x=\"{:.1}\" y=\"{}\" text-anchor=\"middle\">{:.1}M</text>",
            px(x),
            h - mb + 18.0,
            x / 1e6
        );
    }
    let _ = writeln!(
        s,
        "<rect x=\"{ml}\" y=\"{mt}\" width=\"{}\" height=\"{}\" fill=\"none\" stroke=\"#333\"/>\n<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">environment steps</text>\n<text transform=\"translate(18 {}) rotate(-90)\" text-anchor=\"middle\">{y_label}</text>",
        w - ml - mr,
        h - mt - mb,
        (ml + w - mr) / 2.0,
        h - 10.0,
        (mt + h - mb) / 2.0
    );
    for (k, c) in curves.iter().enumerate() {
        let col = COLOURS[k % COLOURS.len()];
        let mut band = String::new();
        for i in 0..c.steps.len() {
            let _ = write!(
                band,
                "{:.1},{:.1} ",
                px(c.steps[i]),
                py(c.mean[i] + c.std[i])
            );
        }
        for i in (0..c.steps.len()).rev() {
            let _ = write!(
                band,
                "{:.1},{:.1} ",
                px(c.steps[i]),
                py(c.mean[i] - c.std[i])
            );
        }
        let line: String = (0..c.steps.len())
            .map(|i| format!("{:.1},{:.1}", px(c.steps[i]), py(c.mean[i])))
            .collect::<Vec<_>>()
            .join(" ");
        let _ = writeln!(
            s,
            "<polygon points=\"{band}\" fill=\"{col}\" fill-opacity=\"0.18\" stroke=\"none\"/>\n<polyline points=\"{line}\" fill=\"none\" stroke=\"{col}\" stroke-width=\"1.8\"/>"
        );
        let ly = mt + 16.0 + 18.0 * k as f64;
        let _ = writeln!(
            s,
            "<line x1=\"{}\" x2=\"{}\" y1=\"{ly}\" y2=\"{ly}\" stroke=\"{col}\" stroke-width=\"3\"/><text x=\"{}\" y=\"{}\">{} (n={})</text>",
            w - mr + 10.0,
            w - mr + 30.0,
            w - mr + 36.0,
            ly + 4.0,
            c.label,
            c.seeds
        );
    }
    s.push_str("</svg>\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn aggregates_mean_and_std_over_seeds() {
        let dir = tempfile::tempdir().unwrap();
        let mut runs = BTreeMap::new();
        let mut dirs = Vec::new();
        for (k, vals) in [[0.0, 1.0], [2.0, 3.0]].iter().enumerate() {
            let d = dir.path().join(format!("s{k}"));
            std::fs::create_dir_all(&d).unwrap();
            std::fs::write(
                d.join("metrics.csv"),
                format!("global_step,m\n100,{}\n200,\n300,{}\n", vals[0], vals[1]),
            )
            .unwrap();
            dirs.push(d);
        }
        runs.insert("a".to_string(), dirs);
        let c = aggregate(&runs, "m", 1).unwrap();
        assert_eq!(c[0].steps, vec![100.0, 200.0, 300.0]);
        assert_eq!(
            c[0].mean,
            vec![1.0, 1.0, 2.0],
            "empty rows carry the last value"
        );
        assert_eq!(c[0].std, vec![1.0, 1.0, 1.0]);
        let svg = to_svg(&c, "t", "m");
        assert!(svg.starts_with("<svg") && svg.contains("<polyline"));
        assert!(to_csv(&c).starts_with("global_step,a mean,a std\n100,"));
    }
}
