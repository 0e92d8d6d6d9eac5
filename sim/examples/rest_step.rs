//! Times physics steps of the settled reference scenario (no sensors).
use std::time::Instant;
fn main() {
    let task = cablebt_sim::scenario::reference_task();
    let scenario = cablebt_sim::Scenario::draw(&task, 1);
    let cell = cablebt_sim::SimCell::new(scenario);
    cell.with_state(|s| {
        let cpu = || {
            std::fs::read_to_string("/proc/thread-self/schedstat")
                .ok()
                .and_then(|t| {
                    t.split_whitespace()
                        .next()
                        .and_then(|v| v.parse::<f64>().ok())
                })
                .unwrap_or(0.0)
                * 1e-9
        };
        let c0 = cpu();
        let t = Instant::now();
        for _ in 0..30000 {
            s.world.step();
        }
        println!("cpu {:.1} us a step", (cpu() - c0) / 30000.0 * 1e6);
        println!(
            "ranges {:?} plug awake {:?} contacts {}",
            s.world.cable.ranges,
            s.world.cable.plug.as_ref().map(|p| p.awake),
            s.world.contacts().len()
        );
        println!(
            "asleep {} of {}: {:.1} us a step",
            s.world.asleep_count(),
            s.world.cable.nodes(),
            t.elapsed().as_secs_f64() / 30000.0 * 1e6
        );
    });
}
