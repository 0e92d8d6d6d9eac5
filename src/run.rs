//! Runs one task on the simulated cell, in this process, through the same cell and
//! control loop the server uses, and has the simulator's referee judge the result
//! from the physical state alone.

use std::time::Duration;

use cablebt_core::Task;
use cablebt_sim::judging::referee::{TaskVerdict, judge_task};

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
    /// The referee's verdict on the final physical state.
    pub verdict: TaskVerdict,
}

/// Runs `task` on a simulated cell built from `options`, calling `on_event` with
/// every event in order, and returns the execution's end and the referee's verdict.
pub fn run_on_sim(
    task: &Task,
    options: &SimRunOptions,
    mut on_event: impl FnMut(&Event),
) -> Result<SimRunOutcome, ApiError> {
    let simulated = SimulatedCell::new(&options.board, options.seed, options.touch)?;
    let rig = cablebt_hw::limits::limit_rig(simulated.rig.clone());
    let cell = Cell::new(rig, SkillSet::standard()?, options.control);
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
    let scenario = simulated.sim.scenario();
    let final_state = simulated.sim.snapshot();
    let verdict = judge_task(&scenario, &final_state, &[]);
    Ok(SimRunOutcome {
        execution: execution.snapshot(),
        verdict,
    })
}
