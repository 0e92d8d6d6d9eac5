//! Small-world helpers the sim's integration tests share.
// Each test binary uses a part of these.
#![allow(dead_code)]

use nalgebra::Vector3;

use cablebt_core::{FixtureType, Pose2D};
use cablebt_sim::PlacedFixture;
use cablebt_sim::physics::world::{Holder, World};

/// A fixture standing exactly at its nominal pose, named after its kind.
pub fn placed(kind: FixtureType, x: f64, y: f64, yaw: f64) -> PlacedFixture {
    let pose = Pose2D { x, y, yaw };
    PlacedFixture {
        id: kind.name().to_lowercase(),
        kind,
        nominal_pose: pose,
        actual_pose: pose,
        wrap: None,
    }
}

/// A holder keeping `node` where it is now.
pub fn hold(world: &World, node: usize) -> Holder {
    Holder {
        node,
        target_in_board_m: world.cable.x[node],
        force_n: Vector3::zeros(),
    }
}

/// Grasps with `force_n` at 0.05 m/s, stepping at most `max_steps`; panics
/// unless the grasp took hold.
pub fn grasp_within(world: &mut World, force_n: f64, max_steps: usize) {
    let (op, done) = cablebt_hw::Operation::new();
    world.gripper.start_grasp(force_n, 0.05, done);
    for _ in 0..max_steps {
        world.step();
        if op.poll().is_done() {
            break;
        }
    }
    assert_eq!(
        op.poll(),
        cablebt_hw::OpState::Succeeded,
        "the grasp never took hold"
    );
}

/// [`grasp_within`] 2 s.
pub fn grasp(world: &mut World, force_n: f64) {
    grasp_within(world, force_n, 2000);
}
