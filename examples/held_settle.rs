//! Debug: how far the insert row's held-start cable moves while the world
//! starts (`cargo run --release --example held_settle -- SEED`).
use cablebt_sim::physics::world::World;

fn main() -> anyhow::Result<()> {
    let seed: u64 = std::env::args()
        .nth(1)
        .and_then(|s| s.parse().ok())
        .unwrap_or(2);
    let setup = cablebt::bench::primitives::setup("insert", seed)?;
    let held = setup
        .held_start
        .clone()
        .ok_or_else(|| anyhow::anyhow!("no held start"))?;
    let scenario = cablebt_sim::Scenario::draw_held(&setup.board, seed, &held)?;
    let mut world = World::new(cablebt_sim::cell::setup_from_scenario(
        &scenario,
        Default::default(),
    ));
    let init = world.snapshot().cable_centreline_in_board_m;
    for step in 0..600 {
        world.step();
        if step % 25 == 0 {
            let now = world.snapshot().cable_centreline_in_board_m;
            let (i, d) = init
                .iter()
                .zip(now.iter())
                .enumerate()
                .map(|(i, (a, b))| (i, (a - b).norm()))
                .fold((0, 0.0), |m, x| if x.1 > m.1 { x } else { m });
            println!(
                "{:.3} s: most moved node {i} by {:.1} mm (z now {:.1} mm)",
                world.time_s,
                d * 1e3,
                now[i].z * 1e3
            );
        }
    }
    Ok(())
}
