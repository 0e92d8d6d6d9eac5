//! Sleeping: resting cable stops costing work, and wakes when something acts on it.
//!
//! The physics checks in `physics.rs` hold with sleeping on; these check the
//! sleeping itself: that a cable at rest falls asleep whether or not it lies on
//! anything, that its resting stress does not keep waking it, and that what
//! acts on it (a pull, the fingers) wakes it again.

use nalgebra::{Point3, Vector3};

use cablebt_sim::physics::world::{Holder, World, WorldSetup, straight_nodes};
use cablebt_sim::scenario::reference_task;
use cablebt_sim::{Scenario, SimCell};

fn wakes(world: &World) -> u64 {
    world.wake_counts().iter().sum()
}

/// The reference scenario's cable, laid out with its bends and set, falls
/// asleep with the arm parked, and its resting stress does not wake it.
#[test]
fn a_resting_routed_cable_sleeps_and_stays_asleep() {
    let cell = SimCell::new(Scenario::draw(&reference_task(), 1));
    for _ in 0..1500 {
        cell.step();
    }
    let (asleep, nodes, wakes_before) = cell.with_state(|s| {
        (
            s.world.asleep_count(),
            s.world.cable.nodes(),
            wakes(&s.world),
        )
    });
    assert!(
        asleep as f64 >= 0.9 * nodes as f64,
        "only {asleep} of {nodes} nodes asleep after 1.5 s at rest"
    );
    for _ in 0..1000 {
        cell.step();
    }
    let (asleep_after, wakes_after) =
        cell.with_state(|s| (s.world.asleep_count(), wakes(&s.world)));
    assert!(
        wakes_after - wakes_before <= 5,
        "the resting cable was woken {} times in 1 s",
        wakes_after - wakes_before
    );
    assert!(
        asleep_after >= asleep,
        "{asleep} asleep, then {asleep_after}"
    );
}

/// A clamped overhang rests in the air, supported by nothing but its own
/// stiffness: it sleeps as one island once calm, and wakes when its tip is
/// pulled down, following the pull.
#[test]
fn a_hanging_overhang_sleeps_as_an_island_and_wakes_when_pulled() {
    let segments = 15;
    let nodes = straight_nodes(Point3::new(0.2, 0.2, 0.2), Vector3::x(), segments);
    let mut setup = WorldSetup::bare(nodes);
    setup.clamped = true;
    let mut world = World::new(setup);
    for _ in 0..3000 {
        world.step();
    }
    // Every node but the clamped one.
    assert_eq!(
        world.asleep_count(),
        segments,
        "the calm overhang did not fall asleep"
    );
    let tip = world.cable.x[segments];
    let before = world.cable.x[segments / 2];
    // Pull the tip 2 cm down over 0.5 s.
    world.holders.push(Holder {
        node: segments,
        target_in_board_m: tip,
        force_n: Vector3::zeros(),
    });
    for i in 1..=500 {
        world.holders[0].target_in_board_m = tip - Vector3::new(0.0, 0.0, 0.02 * i as f64 / 500.0);
        world.step();
    }
    assert!(
        world.asleep_count() < segments / 2,
        "{} of {segments} nodes still asleep under the pull",
        world.asleep_count()
    );
    let moved = (world.cable.x[segments / 2] - before).norm();
    assert!(
        moved > 2e-3,
        "the middle of the overhang moved only {moved} m under a 2 cm pull of the tip"
    );
}
