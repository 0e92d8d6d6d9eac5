//! Per-frame cost of the tactile pipeline (contact, markers and forces
//! together) on 320 x 240 frames, and of the simulator's GelSight rendering.
//!
//! `cargo bench -p cablebt-tactile --bench pipeline`

// Criterion's macros generate undocumented functions; setup failures panic.
#![allow(missing_docs, clippy::expect_used)]

use std::hint::black_box;

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::Vector2;

use cablebt_sim::gelsight::GelSight;
use cablebt_tactile::{CableLoad, TactilePipeline, calibrate_simulated};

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

fn pipeline(c: &mut Criterion) {
    let calibration = calibrate_simulated(1).expect("calibration");
    let mut gelsight = GelSight::new(2);
    let frames: Vec<Vec<u8>> = loads()
        .iter()
        .map(|load| gelsight.render(&load.pad_contact(), 0.0).0)
        .collect();
    let mut pipeline = TactilePipeline::new(&calibration).expect("pipeline");
    let mut k = 0;
    c.bench_function("tactile_pipeline_per_frame", |b| {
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

fn render(c: &mut Criterion) {
    let mut gelsight = GelSight::new(3);
    let contacts: Vec<_> = loads().iter().map(CableLoad::pad_contact).collect();
    let mut k = 0;
    c.bench_function("gelsight_render", |b| {
        b.iter(|| {
            k = (k + 1) % contacts.len();
            black_box(gelsight.render(black_box(&contacts[k]), 0.0))
        })
    });
}

criterion_group!(benches, pipeline, render);
criterion_main!(benches);
