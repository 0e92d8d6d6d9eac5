//! `cablebt tactile ...`: perception on frames, calibration, thresholds.

use std::path::Path;

use anyhow::{Context, Result, bail};
use cablebt_core::taskfile::read_task_file;

pub(crate) fn tactile_view(
    frames: &Path,
    reference: Option<&Path>,
    calibration: Option<&Path>,
    out: &Path,
) -> Result<()> {
    let calibration = match calibration {
        Some(path) => cablebt_tactile::Calibration::load(path)
            .with_context(|| format!("loading {}", path.display()))?,
        None => cablebt_tactile_bench::calibrate_simulated(1)
            .context("calibrating the simulated sensor")?,
    };
    let paths = cablebt_tactile::frame_paths(frames)
        .with_context(|| format!("reading {}", frames.display()))?;
    let states = cablebt_tactile::view_frames(&paths, reference, &calibration, out)
        .with_context(|| format!("viewing {}", frames.display()))?;
    for state in states {
        println!("{}", serde_json::to_string(&state)?);
    }
    Ok(())
}

pub(crate) fn tactile_calibrate(seed: u64, out: &Path) -> Result<()> {
    let calibration = cablebt_tactile_bench::calibrate_simulated(seed)
        .context("calibrating the simulated sensor")?;
    calibration
        .save(out)
        .with_context(|| format!("writing {}", out.display()))?;
    println!(
        "calibration of the simulated GelSight (seed {seed}): {}",
        out.display()
    );
    Ok(())
}

/// The tactile sections' numeric values of the trees' parameter file, by
/// `section.key`.
fn tree_param_values(
    params: Option<&Path>,
) -> Result<cablebt_tactile_bench::thresholds::ParamValues> {
    use cablebt_skills::params::{ParamSet, TreeParams};
    let file = match params {
        Some(path) => TreeParams::load(path)?,
        None => TreeParams::builtin()?,
    };
    let mut values = cablebt_tactile_bench::thresholds::ParamValues::new();
    for id in file.section_ids(ParamSet::Tactile) {
        for (key, value) in file.section(ParamSet::Tactile, id).into_iter().flatten() {
            let number = value
                .as_float()
                .or_else(|| value.as_integer().map(|v| v as f64));
            if let Some(v) = number {
                values.insert(format!("{id}.{key}"), v);
            }
        }
    }
    Ok(values)
}

pub(crate) fn tactile_thresholds(
    board: Option<&Path>,
    options: cablebt_tactile_bench::thresholds::ThresholdOptions,
    params: Option<&Path>,
    strict_params: bool,
    json: Option<&Path>,
) -> Result<()> {
    let task = match board {
        Some(path) => read_task_file(path)?,
        None => cablebt_sim::scenario::reference_task(),
    };
    let values = tree_param_values(params)?;
    let bar = indicatif::ProgressBar::new(2 * options.episodes as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} episodes  {elapsed} {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let report =
        cablebt_tactile_bench::thresholds::calibrate_thresholds(&task, &options, &values, &|e| {
            bar.inc(1);
            if !e.valid {
                bar.set_message(format!("seed {} did not run through", e.seed));
            }
        })
        .context("the threshold calibration run")?;
    bar.finish_and_clear();
    print!("{}", report.table());
    if let Some(path) = json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    let failing: Vec<String> = report
        .failing_params()
        .iter()
        .map(|r| format!("{} = {:?} (calibrated {:.4})", r.key, r.value, r.calibrated))
        .collect();
    if !failing.is_empty() {
        println!(
            "trees' thresholds at 2 % or more false triggers: {}",
            failing.join(", ")
        );
    }
    if !report.all_ran_through() {
        bail!(
            "{} episodes did not run through (listed above)",
            report.invalid.len()
        );
    }
    if !report.all_pass() {
        bail!(
            "a calibrated threshold's false-trigger rate on the held-out episodes is 2 % or more"
        );
    }
    if strict_params && !failing.is_empty() {
        bail!(
            "{} of the trees' thresholds fail the 2 % rule",
            failing.len()
        );
    }
    Ok(())
}
