//! `plot`: learning curves (mean ± std over seeds) from run directories, as CSV and SVG.

use std::path::PathBuf;

use anyhow::{Context, Result};

/// Arguments of `plot`.
#[derive(Debug, clap::Args)]
pub struct PlotArgs {
    /// A curve: `label=run_dir[,run_dir...]` (one directory per seed); repeatable.
    #[arg(long = "curve", required = true)]
    pub curves: Vec<String>,
    /// Metric column of metrics.csv.
    #[arg(long, default_value = "charts/episodic_return")]
    pub metric: String,
    /// Trailing moving-average window, rows.
    #[arg(long, default_value_t = 20)]
    pub smooth: usize,
    /// Chart title.
    #[arg(long, default_value = "")]
    pub title: String,
    /// Output stem: writes `<out>.csv` and `<out>.svg`.
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `plot`.
pub fn run(args: PlotArgs) -> Result<()> {
    use crate::train::curves::{aggregate, to_csv, to_svg};
    let mut runs = std::collections::BTreeMap::new();
    let mut order = Vec::new();
    for c in &args.curves {
        let (label, dirs) = c
            .split_once('=')
            .context("--curve takes label=dir[,dir...]")?;
        order.push(label.to_string());
        runs.insert(
            label.to_string(),
            dirs.split(',').map(PathBuf::from).collect::<Vec<_>>(),
        );
    }
    let mut curves = aggregate(&runs, &args.metric, args.smooth)?;
    curves.sort_by_key(|c| order.iter().position(|l| l == &c.label));
    if let Some(parent) = args.out.parent() {
        std::fs::create_dir_all(parent)?;
    }
    let title = if args.title.is_empty() {
        args.metric.clone()
    } else {
        args.title.clone()
    };
    std::fs::write(args.out.with_extension("csv"), to_csv(&curves))?;
    std::fs::write(
        args.out.with_extension("svg"),
        to_svg(&curves, &title, &args.metric),
    )?;
    for c in &curves {
        println!(
            "{:<24} final {:>8.3} ± {:.3} (n={})",
            c.label,
            c.mean.last().unwrap_or(&0.0),
            c.std.last().unwrap_or(&0.0),
            c.seeds
        );
    }
    Ok(())
}
