//! The USB-A receptacle's hold on a seated plug: its contact springs latch
//! into the shell's windows over the last part of the travel, so a free plug
//! seated deep enough stays until something pulls it out with more than
//! [`spec::sim_model::RECEPTACLE_RETENTION_N`].
//!
//! The hold is a catch, a static friction against the shell's slip out along
//! the receptacle's axis (the springs' ramps let it in freely), applied like
//! the contacts' friction (see [`crate::physics::contacts`]): each substep an
//! outward slip is undone where the hold's impulse budget `F h^2` reaches,
//! else reduced by that budget. It reads only the plug's pose and
//! the connectors' true poses; a plug the fingers carry is left to them (the
//! springs' insertion force is not modelled: the held plug is kinematic).

use nalgebra::{Point3, Vector3};

use cablebt_core::FixtureType;
use cablebt_core::frames::board_from_fixture;
use cablebt_core::spec;

use crate::physics::cable::Cable;
use crate::snapshot::PlacedFixture;

/// Depth of the shell's tip below the housing's top in `fixture`, m, and
/// whether the shell's tip lies across the opening (its centre inside the
/// opening's outline); `None` when the shell does not point down into the
/// receptacle.
pub fn seated_depth(
    shell_in_board: &nalgebra::Isometry3<f64>,
    fixture: &PlacedFixture,
) -> Option<(f64, bool)> {
    let fixture_from_shell = board_from_fixture(&fixture.actual_pose).inverse() * shell_in_board;
    // S's +z points out of the tip; seated it points down into the housing.
    let axis = fixture_from_shell.rotation * Vector3::z();
    if axis.z > -0.9 {
        return None;
    }
    let [sx, sy, _] = spec::plug::SHELL_SIZE_M;
    let shallowest = [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)]
        .iter()
        .map(|(a, b)| (fixture_from_shell * Point3::new(a * 0.5 * sx, b * 0.5 * sy, 0.0)).z)
        .fold(f64::NEG_INFINITY, f64::max);
    let depth = spec::connector::HEIGHT_M - shallowest;
    let tip = fixture_from_shell * Point3::origin();
    // Inside the opening's outline: a held plug pressed against a wall may
    // stand a fraction of a millimetre in it, beyond the clearance.
    let across = tip.x.abs() <= 0.5 * spec::connector::RECEPTACLE_X_M
        && tip.y.abs() <= 0.5 * spec::connector::RECEPTACLE_Y_M;
    Some((depth, across))
}

/// Applies the receptacles' hold to a free, awake plug for one substep of `h`
/// seconds.
pub fn hold(cable: &mut Cable, fixtures: &[PlacedFixture], h: f64) {
    let n = cable.nodes();
    let Some(p) = cable.plug.as_mut() else {
        return;
    };
    if !p.awake || p.held || n == 0 {
        return;
    }
    let shell = p.shell_in_board();
    let latched = fixtures
        .iter()
        .filter(|f| f.kind == FixtureType::Connector)
        .filter_map(|f| seated_depth(&shell, f))
        .any(|(depth, across)| across && depth >= spec::sim_model::RECEPTACLE_LATCH_DEPTH_M);
    if !latched {
        return;
    }
    let centre_in_shell = Vector3::new(0.0, 0.0, -0.5 * spec::plug::SHELL_SIZE_M[2]);
    let now = p.point(&centre_in_shell);
    let prev = p.com_prev + p.rot_prev * (centre_in_shell - p.com_in_shell);
    let axis = Vector3::z();
    // Only a slip out of the receptacle (up its axis) meets the catch.
    let slip = axis.dot(&(now - prev));
    let w = p.inv_mass_at(&now, &axis);
    if slip < 1e-15 || w <= 0.0 {
        return;
    }
    let stick = slip / w;
    let budget = spec::sim_model::RECEPTACLE_RETENTION_N * h * h;
    p.apply_at(&now, &(-axis * stick.min(budget)));
    cable.x[n - 1] = p.attach();
}
