#![allow(missing_docs)] // criterion_group! generates an undocumented fn.
//! Criterion benches of the simulator: a physics step of the resting reference
//! scenario, and one second of the scripted scenario with every sensor rendering
//! (the figure `cablebt bench sim` reports as the real-time factor).

use criterion::{Criterion, criterion_group, criterion_main};

use cablebt_sim::scenario::reference_task;
use cablebt_sim::{Scenario, SimCell};

fn step_resting(c: &mut Criterion) {
    let cell = SimCell::new(Scenario::draw(&reference_task(), 1));
    c.bench_function("sim step, reference board at rest", |b| {
        b.iter(|| cell.step())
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

criterion_group!(benches, step_resting, scripted_second);
criterion_main!(benches);
