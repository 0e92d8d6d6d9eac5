//! Runs the simulator bench and prints its report (a quick look; the criterion
//! bench and `cablebt bench sim` are the real entry points).
//!
//! `bench_once [SIM_SECONDS=5] [CAMERA_PERIOD_S=5] [RUNS=1] [SEED=1]`
fn main() {
    let arg = |i: usize, default: f64| {
        std::env::args()
            .nth(i)
            .and_then(|a| a.parse().ok())
            .unwrap_or(default)
    };
    let task = cablebt_sim::scenario::reference_task();
    let (seconds, camera, runs, seed) = (
        arg(1, 5.0),
        arg(2, cablebt_sim::bench::CAMERA_PERIOD_S),
        arg(3, 1.0),
        arg(4, 1.0),
    );
    let report = cablebt_sim::bench::real_time_factor_with(
        &task,
        seed as u64,
        seconds,
        runs as usize,
        Default::default(),
        camera,
    );
    match serde_json::to_string_pretty(&report) {
        Ok(json) => println!("{json}"),
        Err(e) => eprintln!("report not serialisable: {e}"),
    }
}
