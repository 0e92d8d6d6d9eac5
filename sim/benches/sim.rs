#![allow(missing_docs)] // criterion_group! generates an undocumented fn.
//! Criterion benches of the simulator: a physics step of the resting reference
//! scenario, a step of a fully awake 1 m cable sliding on the bare board
//! (sleeping off: the rod's own cost), and one second of the scripted scenario
//! with every sensor rendering (what `cablebt bench sim` times).

use criterion::{Criterion, criterion_group, criterion_main};

use nalgebra::{Point3, Vector3};

use cablebt_sim::physics::world::{SimConfig, World, WorldSetup, straight_nodes};
use cablebt_sim::scenario::{cable_segment_count, reference_task};
use cablebt_sim::{Scenario, SimCell};

fn step_resting(c: &mut Criterion) {
    let cell = SimCell::new(Scenario::draw(&reference_task(), 1));
    c.bench_function("sim step, reference board at rest", |b| {
        b.iter(|| cell.step())
    });
}

fn step_awake(c: &mut Criterion) {
    let nodes = straight_nodes(
        Point3::new(0.1, 0.1, 0.02),
        Vector3::new(1.0, 0.6, 0.05),
        cable_segment_count(),
    );
    let mut setup = WorldSetup::bare(nodes);
    setup.config = SimConfig {
        sleeping: false,
        ..SimConfig::default()
    };
    let mut world = World::new(setup);
    // Dropped onto the board: it lands, slides and keeps every segment busy.
    for _ in 0..200 {
        world.step();
    }
    c.bench_function("sim step, 143 awake segments on the board", |b| {
        b.iter(|| world.step())
    });
}

fn scripted_second(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim scripted scenario");
    group.sample_size(10);
    group.bench_function("1 s of grasp-pull-carry with sensors", |b| {
        b.iter(|| cablebt_sim::bench::real_time_factor(&reference_task(), 1, 1.0, 1))
    });
    group.finish();
}

criterion_group!(benches, step_resting, step_awake, scripted_second);
criterion_main!(benches);
