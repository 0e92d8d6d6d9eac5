//! Runs one task on the simulated cell, in this process, through the same cell and
//! control loop the server uses, and has the simulator's referee judge the result
//! from the physical state alone: when the tree has ended, the runner opens the
//! fingers, lifts clear and lets the world settle (through the rig, like any other
//! motion), and the referee judges that state with the history the simulator
//! recorded during the run.

use std::path::PathBuf;
use std::time::Duration;

use cablebt_core::Task;
use cablebt_sim::Scenario;
use cablebt_sim::history::History;
use cablebt_sim::judging::referee::{TaskVerdict, judge_task};
use cablebt_sim::release::{ReleaseReport, release_and_clear};
use cablebt_sim::start::HeldStart;
use cablebt_skills::AssemblyOptions;

use crate::config::ControlConfig;
use crate::error::ApiError;
use crate::events::Event;
use crate::execution::{Cell, ExecutionSnapshot};
use crate::plan::SkillSet;
use crate::simulation::{SimulatedCell, TouchSource};

/// What a simulated run is of.
#[derive(Debug, Clone)]
pub struct SimRunOptions {
    /// The physical board (fixtures at their nominal poses); usually the task itself.
    pub board: Task,
    /// The trial's seed (placement, calibration, cable, layout, sensor noise).
    pub seed: u64,
    /// Where the tactile state comes from.
    pub touch: TouchSource,
    /// The control loop.
    pub control: ControlConfig,
}

/// The trees a simulated run assembles its task from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum TreeSet {
    /// The tactile primitives ([`SkillSet::standard`]).
    #[default]
    Tactile,
    /// The open-loop baseline without tactile sensing ([`SkillSet::baseline`]).
    Baseline,
}

/// A simulated run in full: [`SimRunOptions`] and what a bench trial varies
/// beyond them.
#[derive(Debug, Clone)]
pub struct SimTrial {
    /// The board, seed, tactile source and control loop.
    pub options: SimRunOptions,
    /// The trees.
    pub trees: TreeSet,
    /// How the task is assembled (the route entries run, the insertion's seed).
    pub assembly: AssemblyOptions,
    /// The cable already held in the fingers at the start (a per-primitive
    /// trial), or `None` for the drawn starting layout.
    pub held_start: Option<HeldStart>,
    /// The trees' parameter file, or `None` for the shipped `trees/params.toml`.
    pub params: Option<PathBuf>,
    /// Whether the cable is held where the fingers pinch it before the release
    /// (a middle primitive's trial standing in for the rest of the route,
    /// [`cablebt_sim::handoff`]).
    pub hold_at_handoff: bool,
}

impl SimTrial {
    /// The whole task with the tactile trees from the drawn layout: what
    /// [`run_on_sim`] runs.
    pub fn of(options: SimRunOptions) -> SimTrial {
        SimTrial {
            options,
            trees: TreeSet::Tactile,
            assembly: AssemblyOptions::default(),
            held_start: None,
            params: None,
            hold_at_handoff: false,
        }
    }
}

/// How a simulated run ended.
#[derive(Debug, Clone)]
pub struct SimRunOutcome {
    /// The execution as it ended.
    pub execution: ExecutionSnapshot,
    /// The end-of-run release before judging, or why it could not be done.
    pub release: Result<ReleaseReport, String>,
    /// The referee's verdict on the physical state after the release, with the
    /// run's recorded history.
    pub verdict: TaskVerdict,
    /// Snapshots in the recorded history.
    pub history_len: usize,
    /// The trial as drawn (for the referee's other judgements).
    pub scenario: Scenario,
    /// The recorded history, to the settled state after the release.
    pub history: History,
}

/// Runs `task` on a simulated cell built from `options`, calling `on_event` with
/// every event in order, and returns the execution's end and the referee's verdict.
/// The trees are the shipped tactile ones, or the baseline's when the cell has
/// no tactile sensing ([`TouchSource::None`]), with the shipped parameters.
pub fn run_on_sim(
    task: &Task,
    options: &SimRunOptions,
    on_event: impl FnMut(&Event),
) -> Result<SimRunOutcome, ApiError> {
    let skills = SkillSet::choose(options.touch.is_tactile(), None)?;
    run_on_sim_with(task, options, skills, on_event)
}

/// As [`run_on_sim`], with the caller's trees (another parameter file, say).
pub fn run_on_sim_with(
    task: &Task,
    options: &SimRunOptions,
    skills: SkillSet,
    on_event: impl FnMut(&Event),
) -> Result<SimRunOutcome, ApiError> {
    run_trial_with(task, &SimTrial::of(options.clone()), skills, on_event)
}

/// [`run_on_sim`] in full: the trees, the route entries and the start are the
/// trial's. The end is the same: the runner releases, then the referee judges
/// the whole task (the outcome keeps the scenario and the history for the
/// referee's judgement of single operations).
pub fn run_trial_on_sim(
    task: &Task,
    trial: &SimTrial,
    on_event: impl FnMut(&Event),
) -> Result<SimRunOutcome, ApiError> {
    let skills = SkillSet::choose(trial.trees == TreeSet::Tactile, trial.params.as_deref())?;
    run_trial_with(task, trial, skills, on_event)
}

fn run_trial_with(
    task: &Task,
    trial: &SimTrial,
    skills: SkillSet,
    mut on_event: impl FnMut(&Event),
) -> Result<SimRunOutcome, ApiError> {
    let options = &trial.options;
    let scenario = match &trial.held_start {
        None => Scenario::draw(&options.board, options.seed),
        Some(held) => Scenario::draw_held(&options.board, options.seed, held).map_err(|e| {
            ApiError::Backend {
                detail: e.to_string(),
            }
        })?,
    };
    let simulated = SimulatedCell::from_scenario(scenario, options.touch)?;
    let rig = cablebt_hw::limits::limit_rig(simulated.rig.clone());
    let cell = Cell::new(rig, skills, options.control);
    let execution = cell.start_with(task, &trial.assembly)?;
    let mut next = 0;
    loop {
        let (events, _) = execution.events_from(next);
        for event in &events {
            on_event(event);
            next = event.sequence + 1;
        }
        if events.is_empty() {
            if execution.state().is_terminal() {
                break;
            }
            // The control loop runs on its own thread; this one only reads its log.
            std::thread::sleep(Duration::from_millis(20));
        }
    }
    cell.shutdown();
    if trial.hold_at_handoff {
        simulated.sim.hold_cable_where_pinched();
    }
    // The release is the runner's, through the same (limited) devices.
    let release = release_and_clear(&cablebt_hw::limits::limit_rig(simulated.rig.clone()))
        .map_err(|e| e.to_string());
    let scenario = simulated.sim.scenario();
    let final_state = simulated.sim.snapshot();
    let history = simulated.sim.history();
    let verdict = judge_task(&scenario, &final_state, history.samples());
    Ok(SimRunOutcome {
        execution: execution.snapshot(),
        release,
        verdict,
        history_len: history.len(),
        scenario,
        history,
    })
}

/// Writes recorded snapshots as JSON lines (one [`cablebt_sim::WorldSnapshot`]
/// a line), for `cablebt run --history-json` and the benchmarks' traces.
pub fn write_history(
    path: &std::path::Path,
    samples: &[cablebt_sim::WorldSnapshot],
) -> std::io::Result<()> {
    use std::io::Write;
    let mut out = std::io::BufWriter::new(std::fs::File::create(path)?);
    for snapshot in samples {
        serde_json::to_writer(&mut out, snapshot)?;
        writeln!(out)?;
    }
    out.flush()
}
