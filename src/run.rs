//! Runs one task on the simulated cell, in this process, through the same cell and
//! control loop the server uses, and has the simulator's referee judge the result
//! from the physical state alone: when the tree has ended, the runner opens the
//! fingers, lifts clear and lets the world settle (through the rig, like any other
//! motion), and the referee judges that state with the history the simulator
//! recorded during the run.

use std::time::Duration;

use cablebt_core::Task;
use cablebt_sim::judging::referee::{TaskVerdict, judge_task};
use cablebt_sim::release::{ReleaseReport, release_and_clear};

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
    mut on_event: impl FnMut(&Event),
) -> Result<SimRunOutcome, ApiError> {
    let simulated = SimulatedCell::new(&options.board, options.seed, options.touch)?;
    let rig = cablebt_hw::limits::limit_rig(simulated.rig.clone());
    let cell = Cell::new(rig, skills, options.control);
    let execution = cell.start(task)?;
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
    })
}
