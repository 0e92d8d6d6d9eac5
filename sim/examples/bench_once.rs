//! Runs the simulator bench once and prints the report (a quick look; the
//! criterion bench and `cablebt bench sim` are the real entry points).
fn main() {
    let task = cablebt_sim::scenario::reference_task();
    let seconds: f64 = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(5.0);
    let camera: f64 = std::env::args()
        .nth(2)
        .and_then(|a| a.parse().ok())
        .unwrap_or(cablebt_sim::bench::CAMERA_PERIOD_S);
    let report =
        cablebt_sim::bench::real_time_factor_with(&task, 1, seconds, 1, Default::default(), camera);
    match serde_json::to_string_pretty(&report) {
        Ok(json) => println!("{json}"),
        Err(e) => eprintln!("report not serialisable: {e}"),
    }
}
