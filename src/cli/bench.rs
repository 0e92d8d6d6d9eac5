//! `cablebt sim render` and the benchmarks (`cablebt bench ...`).

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};
use cablebt::plan::SkillSet;

use super::args::SweepArgs;
use super::tasks::read_task;

pub(crate) fn sim_render(board: &Path, seed: u64, out: &Path) -> Result<()> {
    let task = read_task(board)?;
    let report = cablebt_sim::sensors::render::render_scene(&task, seed, out)
        .with_context(|| format!("rendering {} into {}", board.display(), out.display()))?;
    println!(
        "{}: {} points without the cable, {} with it (slack {:.3} m)",
        report.scene_json.display(),
        report.empty_points,
        report.goal_points,
        report.slack_m
    );
    println!("top view: {}", report.top_view_png.display());
    Ok(())
}

/// The first board in boards/ with six fixtures between START and CONNECTOR.
pub(crate) fn default_bench_board() -> Result<PathBuf> {
    let dir = PathBuf::from("boards");
    let mut paths: Vec<PathBuf> = std::fs::read_dir(&dir)
        .with_context(|| format!("reading {}", dir.display()))?
        .filter_map(|entry| entry.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "json"))
        .collect();
    paths.sort();
    for path in paths {
        if read_task(&path).is_ok_and(|t| t.route.len() == 8) {
            return Ok(path);
        }
    }
    bail!(
        "no board in {} has 6 fixtures between START and CONNECTOR; pass --board",
        dir.display()
    )
}

pub(crate) fn bench_tick(
    path: &Path,
    seed: u64,
    rate_hz: f64,
    max_sim_s: f64,
    json: Option<&Path>,
) -> Result<()> {
    if !(rate_hz.is_finite() && rate_hz > 0.0) {
        bail!("--rate-hz must be a positive number, not {rate_hz}");
    }
    if !(max_sim_s.is_finite() && max_sim_s > 0.0) {
        bail!("--max-sim-s must be a positive number, not {max_sim_s}");
    }
    let task = read_task(path)?;
    let progress = indicatif::ProgressBar::new_spinner();
    progress.set_message(format!("ticking {} at {rate_hz} Hz", path.display()));
    progress.enable_steady_tick(std::time::Duration::from_millis(200));
    let cost = cablebt::tick_cost::measure(
        &task,
        &task,
        seed,
        cablebt::simulation::TouchSource::Perception,
        rate_hz,
        max_sim_s,
    )?;
    progress.finish_and_clear();
    println!(
        "bench tick: {} ({} nodes), seed {seed}: {} ticks over {:.1} s simulated, tree ended {}",
        path.display(),
        cost.nodes,
        cost.ticks,
        cost.sim_time_s,
        cost.status
    );
    println!(
        "  tick cost without device calls: p50 {:.2} us, p99 {:.2} us, max {:.1} us (target p99 < 10 us)",
        cost.p50_us, cost.p99_us, cost.max_us
    );
    println!(
        "  device calls a tick: median {} taking {:.1} us",
        cost.median_device_calls, cost.median_device_us
    );
    if let Some(out) = json {
        std::fs::write(out, serde_json::to_string_pretty(&cost)?)
            .with_context(|| format!("writing {}", out.display()))?;
    }
    Ok(())
}

pub(crate) fn bench_sim(
    board: Option<&Path>,
    seed: u64,
    sim_seconds: f64,
    runs: usize,
    json: Option<&Path>,
) -> Result<()> {
    let path = match board {
        Some(path) => path.to_path_buf(),
        None => default_bench_board()?,
    };
    let task = read_task(&path)?;
    if !(sim_seconds.is_finite() && sim_seconds > 0.0) {
        bail!("--sim-seconds must be a positive number, not {sim_seconds}");
    }
    println!(
        "bench sim: {} ({} fixtures between START and CONNECTOR), seeds {seed}..{}, \
         {sim_seconds} s simulated a run",
        path.display(),
        task.route.len().saturating_sub(2),
        seed.wrapping_add(runs.max(1) as u64 - 1)
    );
    let progress = indicatif::ProgressBar::new_spinner();
    progress.set_message(format!("{runs} run(s) of {sim_seconds} s"));
    progress.enable_steady_tick(std::time::Duration::from_millis(200));
    let report = cablebt_sim::bench::real_time_factor(&task, seed, sim_seconds, runs.max(1));
    progress.finish_and_clear();
    let clock = if report.factor_from_cpu_time {
        "thread CPU time"
    } else {
        "wall clock"
    };
    for run in &report.runs {
        println!(
            "  seed {:>3}: {:5.1}x ({clock}), {:5.1}x wall; {} grasps held, {} missed, {} protective stops, \
             {} tactile frames, {} clouds ({:.2} s), asleep {:.0} %",
            run.seed,
            run.real_time_factor,
            run.wall_real_time_factor,
            run.grasps,
            run.failed_grasps,
            run.protective_stops,
            run.tactile_frames,
            run.camera_captures,
            run.camera_wall_s,
            100.0 * run.mean_asleep_fraction
        );
    }
    println!(
        "real-time factor {:.1} (median of {} runs, {clock}), {:.1} by the wall clock; \
         {} s simulated a run in steps of {} s x {} substeps, {} segments",
        report.real_time_factor,
        report.runs.len(),
        report.wall_real_time_factor,
        report.sim_seconds,
        report.dt_s,
        report.substeps,
        report.segments,
    );
    if let Some(json) = json {
        let text = serde_json::to_string_pretty(&report)?;
        std::fs::write(json, text).with_context(|| format!("writing {}", json.display()))?;
        println!("report: {}", json.display());
    }
    Ok(())
}

pub(crate) fn bench_run(sweep: &SweepArgs) -> Result<cablebt::bench::BenchRun> {
    if sweep.trials == 0 {
        bail!("--trials must be at least 1");
    }
    if !(sweep.max_sim_s.is_finite() && sweep.max_sim_s > 0.0) {
        bail!(
            "--max-sim-s must be a positive number, not {}",
            sweep.max_sim_s
        );
    }
    let mut run = cablebt::bench::BenchRun::new(sweep.seed, sweep.trials, !sweep.no_tactile);
    run.shard = sweep.shard;
    if let Some(threads) = sweep.threads {
        if threads == 0 {
            bail!("--threads must be at least 1");
        }
        run.threads = threads;
    }
    run.control.max_duration_s = sweep.max_sim_s;
    run.trace_dir = sweep.trace_dir.clone();
    if let Some(params) = &sweep.params {
        // Refused once here, naming the key, rather than in every trial.
        SkillSet::choose(!sweep.no_tactile, Some(params))?;
        run.params = Some(params.clone());
    }
    Ok(run)
}

/// Prints a report's table (and writes its JSON when asked).
pub(crate) fn print_report(report: &cablebt::bench::Report, json: Option<&Path>) -> Result<()> {
    println!(
        "bench {}: seed {}, {} trial(s) a row, {} tactile, shard(s) {:?} of {}, {:.1} s wall",
        report.benchmark,
        report.seed,
        report.trials_per_row,
        if report.tactile { "with" } else { "without" },
        report.shards,
        report.shard_count,
        report.wall_time_s
    );
    print!("{}", report.to_markdown());
    if let Some(out) = json {
        std::fs::write(out, serde_json::to_string_pretty(report)?)
            .with_context(|| format!("writing {}", out.display()))?;
        println!("report: {}", out.display());
    }
    Ok(())
}

pub(crate) fn bench_primitives(sweep: &SweepArgs, rows: &[String]) -> Result<()> {
    let run = bench_run(sweep)?;
    let report = cablebt::bench::primitives::run(&run, rows)?;
    print_report(&report, sweep.json.as_deref())
}

pub(crate) fn bench_pipeline(
    boards: &Path,
    sweep: &SweepArgs,
    mode: cablebt::bench::pipeline::PipelineMode,
) -> Result<()> {
    let run = bench_run(sweep)?;
    let report = cablebt::bench::pipeline::run_mode(&run, boards, mode)?;
    print_report(&report, sweep.json.as_deref())
}

pub(crate) fn bench_merge(paths: &[PathBuf], json: Option<&Path>) -> Result<()> {
    let mut reports = Vec::new();
    for path in paths {
        let text =
            std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
        let report: cablebt::bench::Report = serde_json::from_str(&text)
            .with_context(|| format!("{}: not a bench report", path.display()))?;
        reports.push(report);
    }
    let merged = cablebt::bench::Report::merge(reports)?;
    print_report(&merged, json)
}
