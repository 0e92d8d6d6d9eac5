//! The behaviour-tree runtime's own cost: a whole task's tree ticked on the
//! simulated cell as the control loop ticks it, each tick's wall time less the
//! time spent inside device calls (arm, gripper, tactile, clock), as counted by
//! [`cablebt_hw::timing::timed_rig`].

use std::time::Instant;

use cablebt_core::Task;
use cablebt_skills::{NodeStatus, Tree};
use serde::Serialize;

use crate::error::ApiError;
use crate::plan::SkillSet;
use crate::simulation::{SimulatedCell, TouchSource};

/// What one measured run gave.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TickCost {
    /// Ticks measured.
    pub ticks: u64,
    /// Nodes in the tree.
    pub nodes: usize,
    /// How the tree ended (`Running` when the time limit came first).
    pub status: String,
    /// Simulated time the run covered, s.
    pub sim_time_s: f64,
    /// Median tick cost without device calls, us.
    pub p50_us: f64,
    /// 99th percentile, us.
    pub p99_us: f64,
    /// Largest, us.
    pub max_us: f64,
    /// Median device calls a tick.
    pub median_device_calls: u64,
    /// Median time inside device calls a tick, us.
    pub median_device_us: f64,
}

/// The `q` quantile of sorted `values` (nearest rank).
fn quantile(sorted: &[f64], q: f64) -> f64 {
    if sorted.is_empty() {
        return f64::NAN;
    }
    let rank = ((q * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
    sorted[rank - 1]
}

/// Ticks `task`'s tree on the simulated cell of `board` drawn from `seed` at
/// `rate_hz` until it ends or `max_sim_s` of simulated time have passed.
pub fn measure(
    task: &Task,
    board: &Task,
    seed: u64,
    touch: TouchSource,
    rate_hz: f64,
    max_sim_s: f64,
) -> Result<TickCost, ApiError> {
    let simulated = SimulatedCell::new(board, seed, touch)?;
    let (rig, device) =
        cablebt_hw::timing::timed_rig(cablebt_hw::limits::limit_rig(simulated.rig.clone()));
    let skills = SkillSet::standard()?;
    let plan = skills.plan(task)?;
    let mut tree = Tree::new(&plan.tree, skills.nodes(), rig.clone())?;
    let period_s = 1.0 / rate_hz;
    let t0 = rig.clock.now_s();
    let mut now_s = t0;
    let mut costs = Vec::new();
    let mut device_us = Vec::new();
    let mut device_calls = Vec::new();
    let mut status = NodeStatus::Running;
    while status == NodeStatus::Running && now_s - t0 < max_sim_s {
        let target_s = t0 + (tree.tick_count() + 1) as f64 * period_s;
        rig.clock
            .advance_to(target_s)
            .map_err(|e| ApiError::Backend {
                detail: format!("rig clock: {e}"),
            })?;
        let (nanos0, calls0) = (device.nanos(), device.calls());
        let started = Instant::now();
        let tick_s = rig.clock.now_s();
        let dt_s = tick_s - now_s;
        now_s = tick_s;
        status = tree.tick(now_s, dt_s);
        let trace = tree.drain_trace();
        let total_ns = started.elapsed().as_nanos() as f64;
        drop(trace);
        let in_devices_ns = (device.nanos() - nanos0) as f64;
        costs.push((total_ns - in_devices_ns).max(0.0) / 1e3);
        device_us.push(in_devices_ns / 1e3);
        device_calls.push(device.calls() - calls0);
    }
    costs.sort_by(f64::total_cmp);
    device_us.sort_by(f64::total_cmp);
    device_calls.sort_unstable();
    Ok(TickCost {
        ticks: costs.len() as u64,
        nodes: plan.nodes.len(),
        status: format!("{status:?}"),
        sim_time_s: now_s - t0,
        p50_us: quantile(&costs, 0.5),
        p99_us: quantile(&costs, 0.99),
        max_us: costs.last().copied().unwrap_or(f64::NAN),
        median_device_calls: device_calls
            .get(device_calls.len() / 2)
            .copied()
            .unwrap_or(0),
        median_device_us: quantile(&device_us, 0.5),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn quantiles_are_nearest_rank() {
        let v: Vec<f64> = (1..=100).map(f64::from).collect();
        assert_eq!(quantile(&v, 0.5), 50.0);
        assert_eq!(quantile(&v, 0.99), 99.0);
        assert_eq!(quantile(&v, 1.0), 100.0);
        assert!(quantile(&[], 0.5).is_nan());
    }
}
