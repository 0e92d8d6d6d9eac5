//! Per-frame cost of the tactile pipeline (contact, markers and forces
//! together) on 320 x 240 frames, and of the simulator's GelSight rendering.
//!
//! `cargo bench -p cablebt-tactile --bench pipeline`
//!
//! OpenCV runs on one thread here (the target is one core). Each benchmark is
//! measured twice: wall-clock time (criterion's default) and the thread's CPU
//! time (`clock_gettime(CLOCK_THREAD_CPUTIME_ID)`), which is what the frame
//! costs when other processes share the machine. The medians are in
//! `$CARGO_TARGET_DIR/criterion/<name>/new/estimates.json`.

// Criterion's macros generate undocumented functions; setup failures panic.
#![allow(missing_docs, clippy::expect_used)]

use std::hint::black_box;

use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use nalgebra::Vector2;

use cablebt_sim::PadContact;
use cablebt_sim::sensors::gelsight::GelSight;
use cablebt_tactile::TactilePipeline;
use cablebt_tactile_bench::{CableLoad, calibrate_simulated};

/// CPU time of the calling thread, ns.
struct ThreadCpuTime;

fn thread_cpu_ns() -> u64 {
    let t = rustix::time::clock_gettime(rustix::time::ClockId::ThreadCPUTime);
    t.tv_sec as u64 * 1_000_000_000 + t.tv_nsec as u64
}

impl Measurement for ThreadCpuTime {
    type Intermediate = u64;
    type Value = u64;
    fn start(&self) -> u64 {
        thread_cpu_ns()
    }
    fn end(&self, start: u64) -> u64 {
        thread_cpu_ns().saturating_sub(start)
    }
    fn add(&self, a: &u64, b: &u64) -> u64 {
        a + b
    }
    fn zero(&self) -> u64 {
        0
    }
    fn to_f64(&self, value: &u64) -> f64 {
        *value as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &CpuFormatter
    }
}

struct CpuFormatter;

impl ValueFormatter for CpuFormatter {
    fn scale_values(&self, _typical_ns: f64, values: &mut [f64]) -> &'static str {
        for v in values {
            *v *= 1e-3;
        }
        "µs (cpu)"
    }
    fn scale_throughputs(
        &self,
        _typical: f64,
        _t: &Throughput,
        values: &mut [f64],
    ) -> &'static str {
        for v in values {
            *v = 1e9 / v.max(1.0);
        }
        "frames/s (cpu)"
    }
    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// A grip with a slowly turning drag and twist, as eight consecutive frames.
fn loads() -> Vec<CableLoad> {
    (0..8)
        .map(|k| {
            let t = k as f64 / 8.0;
            CableLoad {
                center_m: Vector2::new(0.001, -0.0005),
                angle_rad: 0.3,
                length_m: 0.006,
                normal_force_n: 25.0 + 2.0 * t,
                shear_n: Vector2::new((3.0 * t).cos(), (3.0 * t).sin()) * 4.0,
                torque_nm: 0.02 * (2.0 * t - 1.0),
            }
        })
        .collect()
}

fn bench_pipeline<M: Measurement + 'static>(c: &mut Criterion<M>, name: &str) {
    opencv::core::set_num_threads(1).expect("one OpenCV thread");
    let calibration = calibrate_simulated(1).expect("calibration");
    let mut gelsight = GelSight::new(2);
    let frames: Vec<Vec<u8>> = loads()
        .iter()
        .map(|load| gelsight.render(&load.pad_contact(), 0.0).0)
        .collect();
    let mut pipeline = TactilePipeline::new(&calibration).expect("pipeline");
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % frames.len();
            black_box(
                pipeline
                    .process(320, 240, black_box(&frames[k]))
                    .expect("frame"),
            )
        })
    });
}

fn bench_render<M: Measurement + 'static>(c: &mut Criterion<M>, name: &str) {
    let mut gelsight = GelSight::new(3);
    let contacts: Vec<PadContact> = loads().iter().map(CableLoad::pad_contact).collect();
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            k = (k + 1) % contacts.len();
            black_box(gelsight.render(black_box(&contacts[k]), 0.0))
        })
    });
}

fn wall(c: &mut Criterion) {
    bench_pipeline(c, "tactile_pipeline_per_frame");
    bench_render(c, "gelsight_render");
}

fn cpu(c: &mut Criterion<ThreadCpuTime>) {
    bench_pipeline(c, "tactile_pipeline_per_frame_cpu");
    bench_render(c, "gelsight_render_cpu");
}

criterion_group!(wall_time, wall);
criterion_group! {
    name = cpu_time;
    config = Criterion::default().with_measurement(ThreadCpuTime);
    targets = cpu
}
criterion_main!(wall_time, cpu_time);
