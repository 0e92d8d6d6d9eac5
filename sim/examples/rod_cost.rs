//! Cost of the physics step with every segment awake: a 1 m cable dropped in
//! a zig-zag onto the bare board and left to slide and settle, sleeping off.
//! Prints nanoseconds per segment-substep (thread CPU time, median of runs),
//! a figure that does not depend on how much of a scenario sleeps.
//!
//! `rod_cost [STEPS=2000] [RUNS=5]`
use nalgebra::{Point3, Vector3};

use cablebt_sim::bench::thread_cpu_s;
use cablebt_sim::physics::world::{SimConfig, World, WorldSetup, straight_nodes};

fn main() {
    let arg = |i: usize, default: usize| {
        std::env::args()
            .nth(i)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    };
    let (steps, runs) = (arg(1, 2000), arg(2, 5));
    let segments = cablebt_sim::scenario::cable_segment_count();
    let mut per_segment_substep_ns = Vec::new();
    let config = SimConfig {
        sleeping: false,
        ..SimConfig::default()
    };
    for _ in 0..runs.max(1) {
        let nodes = straight_nodes(
            Point3::new(0.1, 0.1, 0.02),
            Vector3::new(1.0, 0.6, 0.05),
            segments,
        );
        let mut setup = WorldSetup::bare(nodes);
        setup.config = config;
        let mut world = World::new(setup);
        let start = thread_cpu_s().unwrap_or(0.0);
        let wall = std::time::Instant::now();
        for _ in 0..steps {
            world.step();
        }
        let cpu = thread_cpu_s().map_or(wall.elapsed().as_secs_f64(), |t| t - start);
        per_segment_substep_ns
            .push(cpu * 1e9 / (steps as f64 * config.substeps as f64 * segments as f64));
    }
    per_segment_substep_ns.sort_by(f64::total_cmp);
    let median = per_segment_substep_ns[per_segment_substep_ns.len() / 2];
    println!(
        "{segments} segments, {steps} steps x {} substeps, {runs} runs: median {median:.1} ns per segment-substep ({:.1}x real time with every segment awake)",
        config.substeps,
        1e9 / (median * config.substeps as f64 * segments as f64 / config.dt_s)
    );
}
