//! `cablebt run`: a task on the simulated cell, with a progress bar and the referee.

use std::path::PathBuf;

use anyhow::{Context, Result};
use cablebt::ServerConfig;

use super::args::Touch;
use super::tasks::{TreeChoice, read_task};

/// A line above the progress bar, or on stdout when the bar is hidden (not a terminal).
pub(crate) fn say(bar: &indicatif::ProgressBar, line: String) {
    if bar.is_hidden() {
        println!("{line}");
    } else {
        bar.println(line);
    }
}

pub(crate) struct RunArgs {
    pub(crate) task: PathBuf,
    pub(crate) board: Option<PathBuf>,
    pub(crate) seed: u64,
    pub(crate) touch: Touch,
    pub(crate) trees: TreeChoice,
    pub(crate) rate_hz: f64,
    pub(crate) max_duration_s: f64,
    pub(crate) verbose: bool,
    pub(crate) history_json: Option<PathBuf>,
}

pub(crate) fn run(args: RunArgs) -> Result<()> {
    use cablebt::events::EventKind;
    let task = read_task(&args.task)?;
    let board = match &args.board {
        Some(path) => read_task(path)?,
        None => task.clone(),
    };
    let control = cablebt::ControlConfig {
        rate_hz: args.rate_hz,
        realtime: false,
        max_duration_s: args.max_duration_s,
        // Unpaced on the simulator: a 1 s watchdog catches a hang, not a busy core.
        watchdog_periods: 250.0,
    };
    ServerConfig {
        control,
        ..ServerConfig::default()
    }
    .check()?;
    let options = cablebt::run::SimRunOptions {
        board,
        seed: args.seed,
        touch: match args.touch {
            _ if args.trees.no_tactile => cablebt::simulation::TouchSource::None,
            Touch::Perception => cablebt::simulation::TouchSource::Perception,
            Touch::GroundTruth => cablebt::simulation::TouchSource::GroundTruth,
        },
        control,
    };
    let skills = args.trees.skill_set()?;
    println!(
        "running {} ({} fixtures) on the simulated cell, seed {}, {}",
        args.task.display(),
        task.route.len(),
        args.seed,
        if args.trees.no_tactile {
            "baseline without tactile sensing (trees/baseline/)"
        } else {
            "tactile primitives"
        }
    );
    let bar = indicatif::ProgressBar::new(task.route.len() as u64);
    bar.set_style(
        indicatif::ProgressStyle::with_template("{bar:30} {pos}/{len} primitives  {msg}")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
    );
    let started = std::time::Instant::now();
    let outcome =
        cablebt::run::run_on_sim_with(&task, &options, skills, |event| match &event.kind {
            EventKind::PrimitiveStarted { primitive } => {
                bar.set_message(format!(
                    "t = {:6.2} s  {} {}",
                    event.time_s, primitive.primitive, primitive.fixture_id
                ));
            }
            EventKind::PrimitiveFinished {
                primitive,
                status,
                detail,
            } => {
                say(
                    &bar,
                    format!(
                        "t = {:7.2} s  {:<6} {:<12} {:?}{}",
                        event.time_s,
                        primitive.primitive,
                        primitive.fixture_id,
                        status,
                        detail
                            .as_deref()
                            .map(|d| format!(": {d}"))
                            .unwrap_or_default()
                    ),
                );
                bar.inc(1);
            }
            EventKind::NodeStatus { .. } if args.verbose => {
                if let Some(line) = event.node_line() {
                    say(&bar, line)
                }
            }
            _ => {}
        })?;
    bar.finish_and_clear();
    let execution = &outcome.execution;
    println!(
        "execution {}: {} after {:.2} s simulated ({} ticks, {:.1} s wall){}",
        execution.id,
        execution.state,
        execution.elapsed_s,
        execution.tick_count,
        started.elapsed().as_secs_f64(),
        execution
            .failure_reason
            .as_deref()
            .map(|r| format!(": {r}"))
            .unwrap_or_default()
    );
    match &outcome.release {
        Ok(r) => println!(
            "release: fingers opened to {:.1} mm, lifted {:.1} mm, settled at t = {:.2} s{}",
            r.opened_to_m * 1e3,
            r.lifted_m * 1e3,
            r.settled_at_s,
            if r.notes.is_empty() {
                String::new()
            } else {
                format!(" ({})", r.notes.join("; "))
            }
        ),
        Err(e) => println!("release: failed: {e}"),
    }
    println!(
        "referee (physical state only, {} recorded snapshots):",
        outcome.history_len
    );
    for fixture in &outcome.verdict.per_fixture {
        let held = fixture
            .first_held_s
            .map(|t| format!("held from t = {t:.2} s"))
            .unwrap_or_else(|| "never held".into());
        let at = fixture
            .at_arc_m
            .map(|s| format!(" at {s:.3} m"))
            .unwrap_or_default();
        println!(
            "  {:<12} {:<9} {}{at:<10} {held:<22} {}",
            fixture.id,
            fixture.kind.name(),
            if fixture.holds { "holds" } else { "no   " },
            fixture.detail
        );
    }
    if let Some(path) = &args.history_json {
        cablebt::run::write_history(path, outcome.history.samples())
            .with_context(|| format!("cannot write {}", path.display()))?;
        println!(
            "history: {} snapshots written to {}",
            outcome.history_len,
            path.display()
        );
    }
    match (&outcome.verdict.not_judged, &outcome.verdict.failure) {
        (Some(why), _) => println!("task: NOT JUDGED: {why}"),
        (None, None) => println!("task: SUCCESS"),
        (None, Some((mode, reason))) => {
            println!("task: FAILED, mode {}: {reason}", mode.letter())
        }
    }
    Ok(())
}
