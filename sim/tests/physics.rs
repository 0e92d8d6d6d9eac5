//! Physics validation of the simulator against analytic results.
//!
//! Each test builds a small world of its own (a short cable, one fixture) so the
//! suite stays fast; the loops are bounded and the assert messages say what never
//! happened.

use nalgebra::{Point3, Vector3};

use cablebt_core::spec;
use cablebt_sim::world::{World, WorldSetup, straight_nodes};

/// Tip deflection of a clamped horizontal overhang under its own weight
/// matches Euler-Bernoulli, `q L^4 / (8 EI)`, within 10 %.
#[test]
fn cantilever_tip_deflection_matches_euler_bernoulli() {
    for ei in [2e-4, 5e-4, 1e-3] {
        let segments = 15;
        let nodes = straight_nodes(Point3::new(0.2, 0.2, 0.2), Vector3::x(), segments);
        let mut setup = WorldSetup::bare(nodes);
        setup.clamped = true;
        setup.params.bending_stiffness_nm2 = ei;
        setup.params.torsional_stiffness_nm2 = 0.75 * ei;
        let mut world = World::new(setup);
        let z0 = world.cable.x[segments].z;
        // 3 s to settle, then the mean tip height over 0.5 s.
        for _ in 0..3000 {
            world.step();
        }
        let mut tip_z = 0.0;
        for _ in 0..500 {
            world.step();
            tip_z += world.cable.x[segments].z / 500.0;
        }
        let length = segments as f64 * world.cable.params.segment_length_m;
        let q = spec::cable::LINEAR_DENSITY_KG_PER_M * 9.81;
        let expected = q * length.powi(4) / (8.0 * ei);
        let measured = z0 - tip_z;
        let speed = world.cable.v[segments].norm();
        println!("EI {ei}: tip deflection {measured:.5} m, Euler-Bernoulli {expected:.5} m, tip speed {speed:.2e}");
        assert!(speed < 1e-2, "EI {ei}: the overhang never came to rest (tip speed {speed} m/s)");
        assert!(
            (measured - expected).abs() < 0.1 * expected,
            "EI {ei}: tip deflection {measured} m is not within 10 % of {expected} m"
        );
    }
}
