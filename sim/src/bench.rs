//! The simulator's real-time factor on one core.
//!
//! [`real_time_factor`] runs whole scenarios (a task and a seed: every fixture,
//! the 1 m cable, the plug) through their `hw` rig exactly as a control loop
//! would, with every sensor rendering, and times them by the thread's CPU time
//! and the wall clock (the one place in the crate that reads a clock:
//! measuring, not simulating). Each run draws its own scenario from the next
//! seed, so the median covers the scenarios' variation (where the cable lies,
//! whether a grasp holds, how often a taut cable stops the arm) as well as the
//! machine's.
//!
//! # What runs
//! - The control loop streams a TCP target at 500 Hz and advances the clock
//!   2 ms at a time; it reads the arm state, the newest tactile frame and the
//!   ground-truth tactile state every cycle.
//! - GelSight frames are synthesised at 60 Hz (inside the physics step).
//! - The Kinect captures a cloud every [`CAMERA_PERIOD_S`] of simulated time.
//! - The motion, repeated until the time is up: pick the cable point 0.5 m from
//!   the clamp (then 0.1 m further each cycle); move 3 cm above it with T's x along
//!   the cable at 0.08 m/s; open to 30 mm; descend until the fingertips are
//!   0.5 mm over the board; grasp at 15 N; lift 4 cm while pulling 5 cm
//!   away from the clamp side; carry the cable 10 cm sideways; release to 30 mm;
//!   rise 5 cm. After a protective stop (a taut cable, a fixture in the way) the
//!   stop is reset, the fingers let go while the arm rises 5 cm from where it
//!   stopped, and the cycle goes on from there.

use std::time::Instant;

use nalgebra::{Isometry3, UnitQuaternion, Vector3};
use serde::{Deserialize, Serialize};

use cablebt_core::Task;
use cablebt_core::frames::base_from_board;
use cablebt_hw::{ArmMode, OpState, Operation};

use crate::cell::SimCell;
use crate::physics::world::SimConfig;
use crate::scenario::cable_segment_length_m;
use crate::snapshot::Scenario;

/// Simulated time between two camera captures in the bench, s (the cell's
/// perception takes a cloud when it parses the board and between primitives,
/// not continuously).
pub const CAMERA_PERIOD_S: f64 = 5.0;
/// Control loop period of the bench, s (500 Hz streaming).
pub const CONTROL_PERIOD_S: f64 = 0.002;
/// TCP speed of the scripted motion, m/s.
pub const MOTION_SPEED_M_PER_S: f64 = 0.08;

/// CPU time this thread has run, s, where the platform tells it
/// (`/proc/thread-self/schedstat` on Linux); `None` elsewhere.
pub fn thread_cpu_s() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: f64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns * 1e-9)
}

/// One run of the bench: one scenario, drawn from its seed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchRun {
    /// The scenario's seed.
    pub seed: u64,
    /// Simulated seconds over the seconds of thread CPU time the run took (wall
    /// time where the platform does not report CPU time).
    pub real_time_factor: f64,
    /// Simulated seconds over wall seconds.
    pub wall_real_time_factor: f64,
    /// Wall time, s.
    pub wall_s: f64,
    /// Thread CPU time, s, where the platform reports it.
    pub cpu_s: Option<f64>,
    /// Physics steps.
    pub steps: u64,
    /// GelSight frames synthesised.
    pub tactile_frames: u64,
    /// Kinect clouds captured.
    pub camera_captures: u64,
    /// Wall time spent in camera captures, s (part of the factor).
    pub camera_wall_s: f64,
    /// Grasps that took hold.
    pub grasps: u32,
    /// Grasps that closed on nothing.
    pub failed_grasps: u32,
    /// Protective stops (reset by the script).
    pub protective_stops: u32,
    /// Mean fraction of cable nodes asleep.
    pub mean_asleep_fraction: f64,
    /// The fastest any cable node moved at a control cycle, m/s (infinite if
    /// the state ever held a NaN): a guard against a solver blowing up.
    pub peak_node_speed_m_per_s: f64,
    /// Setup time of the cell (settling, static camera render), wall s; not
    /// part of the factor.
    pub setup_wall_s: f64,
}

/// What the bench measured.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BenchReport {
    /// The median of the runs' real-time factors (one core: thread CPU time
    /// where the platform reports it, so a machine shared with other work does
    /// not distort it, wall time otherwise).
    pub real_time_factor: f64,
    /// The median of the runs' wall-clock factors.
    pub wall_real_time_factor: f64,
    /// Whether the factors come from CPU time (else wall time).
    pub factor_from_cpu_time: bool,
    /// Simulated time of each run, s.
    pub sim_seconds: f64,
    /// Step length, s.
    pub dt_s: f64,
    /// Substeps a step.
    pub substeps: usize,
    /// Rod segments.
    pub segments: usize,
    /// Fixtures on the board.
    pub fixtures: usize,
    /// The board.
    pub board_id: String,
    /// Simulated time between camera captures, s.
    pub camera_period_s: f64,
    /// The runs, one a seed: `seed`, `seed + 1`, ...
    pub runs: Vec<BenchRun>,
}

/// Runs the scripted scenario on `runs` scenarios of `task` drawn from seeds
/// `seed`, `seed + 1`, ... for `sim_seconds` each and reports the real-time
/// factor (median over the runs: over the scenario's variation and the
/// machine's).
pub fn real_time_factor(task: &Task, seed: u64, sim_seconds: f64, runs: usize) -> BenchReport {
    real_time_factor_with(
        task,
        seed,
        sim_seconds,
        runs,
        SimConfig::default(),
        CAMERA_PERIOD_S,
    )
}

/// As [`real_time_factor`], with a stepping configuration.
pub fn real_time_factor_with(
    task: &Task,
    seed: u64,
    sim_seconds: f64,
    runs: usize,
    config: SimConfig,
    camera_period_s: f64,
) -> BenchReport {
    let mut results = Vec::with_capacity(runs.max(1));
    let mut fixtures = 0;
    for i in 0..runs.max(1) as u64 {
        let run_seed = seed.wrapping_add(i);
        let scenario = Scenario::draw(task, run_seed);
        fixtures = scenario.fixtures.len();
        let setup = Instant::now();
        let cell = SimCell::with_config(scenario, config);
        let setup_wall_s = setup.elapsed().as_secs_f64();
        let start = Instant::now();
        let cpu_start = thread_cpu_s();
        let stats = run_script(&cell, sim_seconds, camera_period_s);
        let wall_s = start.elapsed().as_secs_f64();
        let cpu_s = match (cpu_start, thread_cpu_s()) {
            (Some(a), Some(b)) => Some(b - a),
            _ => None,
        };
        results.push(BenchRun {
            seed: run_seed,
            real_time_factor: sim_seconds / cpu_s.unwrap_or(wall_s),
            wall_real_time_factor: sim_seconds / wall_s,
            wall_s,
            cpu_s,
            steps: stats.steps,
            tactile_frames: stats.tactile_frames,
            camera_captures: stats.camera_captures,
            camera_wall_s: stats.camera_wall_s,
            grasps: stats.grasps,
            failed_grasps: stats.failed_grasps,
            protective_stops: stats.protective_stops,
            mean_asleep_fraction: stats.asleep_fraction,
            peak_node_speed_m_per_s: stats.peak_node_speed_m_per_s,
            setup_wall_s,
        });
    }
    let median_of = |values: Vec<f64>| {
        let mut sorted = values;
        sorted.sort_by(f64::total_cmp);
        let n = sorted.len();
        if n % 2 == 1 {
            sorted[n / 2]
        } else {
            0.5 * (sorted[n / 2 - 1] + sorted[n / 2])
        }
    };
    BenchReport {
        real_time_factor: median_of(results.iter().map(|r| r.real_time_factor).collect()),
        wall_real_time_factor: median_of(results.iter().map(|r| r.wall_real_time_factor).collect()),
        factor_from_cpu_time: results.iter().all(|r| r.cpu_s.is_some()),
        sim_seconds,
        dt_s: config.dt_s,
        substeps: config.substeps,
        segments: crate::scenario::cable_segment_count(),
        fixtures,
        board_id: task.board_id.clone(),
        camera_period_s,
        runs: results,
    }
}

#[derive(Debug, Default, Clone)]
struct RunStats {
    steps: u64,
    tactile_frames: u64,
    camera_captures: u64,
    grasps: u32,
    failed_grasps: u32,
    protective_stops: u32,
    asleep_fraction: f64,
    camera_wall_s: f64,
    peak_node_speed_m_per_s: f64,
}

#[derive(Debug)]
enum Phase {
    Approach,
    Open(Operation),
    Descend,
    Grasp(Operation),
    Lift,
    Carry,
    Release(Operation),
    Rise,
}

/// The scripted motion of the module docs, through the rig only.
fn run_script(cell: &SimCell, sim_seconds: f64, camera_period_s: f64) -> RunStats {
    // The oracle's touch, chosen explicitly: the perception lives in the
    // tactile crate (which depends on this one), so the bench measures the
    // simulator with the cheapest touch on top.
    let rig = cell.rig_with_ground_truth_touch();
    let base = base_from_board();
    let mut stats = RunStats::default();
    let mut arc_m = 0.5;
    let mut phase = Phase::Approach;
    let mut tcp = cell.snapshot().tcp_in_board;
    let mut waypoint = plan_approach(cell, arc_m);
    let mut next_camera = 0.0;
    let mut asleep_sum: f64 = 0.0;
    let mut samples: f64 = 0.0;
    let mut t = rig.clock.now_s();
    let end = t + sim_seconds;
    while t < end {
        // Sensors, as a control loop reads them.
        let _ = rig.arm.state();
        let _ = rig.tactile.latest_frame();
        let _ = rig.touch.tactile_state(t);
        if t >= next_camera {
            let started = Instant::now();
            let _ = rig.camera.capture();
            stats.camera_wall_s += started.elapsed().as_secs_f64();
            next_camera += camera_period_s;
        }
        if matches!(rig.arm.state().map(|s| s.mode), Ok(ArmMode::ProtectiveStop)) {
            stats.protective_stops += 1;
            let _ = rig.arm.reset_protective_stop();
            tcp = cell.snapshot().tcp_in_board;
            // Let go and back out upward from where it stopped (waiting for
            // the fingers to open first could leave the arm pressed into
            // what stopped it).
            let _ = rig.gripper.release(0.03, 0.1);
            waypoint = tcp;
            waypoint.translation.vector.z += 0.05;
            phase = Phase::Rise;
        }
        let reached = step_towards(&mut tcp, &waypoint, MOTION_SPEED_M_PER_S * CONTROL_PERIOD_S);
        phase = match phase {
            Phase::Approach if reached => match rig.gripper.move_to(0.03, 0.1) {
                Ok(op) => Phase::Open(op),
                Err(_) => Phase::Approach,
            },
            Phase::Open(op) if op.poll().is_done() => {
                waypoint = Isometry3::from_parts(
                    Vector3::new(waypoint.translation.x, waypoint.translation.y, 0.0005).into(),
                    waypoint.rotation,
                );
                Phase::Descend
            }
            Phase::Descend if reached => match rig.gripper.grasp(15.0, 0.05) {
                Ok(op) => Phase::Grasp(op),
                Err(_) => Phase::Descend,
            },
            Phase::Grasp(op) => match op.poll() {
                OpState::Running => Phase::Grasp(op),
                OpState::Succeeded => {
                    stats.grasps += 1;
                    let along = waypoint.rotation * Vector3::x();
                    waypoint.translation.vector += along * 0.05 + Vector3::new(0.0, 0.0, 0.04);
                    Phase::Lift
                }
                _ => {
                    stats.failed_grasps += 1;
                    waypoint.translation.vector.z += 0.05;
                    Phase::Rise
                }
            },
            Phase::Lift if reached => {
                let side = waypoint.rotation * Vector3::y();
                waypoint.translation.vector += side * 0.10;
                Phase::Carry
            }
            Phase::Carry if reached => match rig.gripper.release(0.03, 0.1) {
                Ok(op) => Phase::Release(op),
                Err(_) => Phase::Carry,
            },
            Phase::Release(op) if op.poll().is_done() => {
                waypoint.translation.vector.z += 0.05;
                Phase::Rise
            }
            Phase::Rise if reached => {
                arc_m += 0.1;
                if arc_m > 0.9 {
                    arc_m = 0.3;
                }
                waypoint = plan_approach(cell, arc_m);
                Phase::Approach
            }
            other => other,
        };
        let _ = rig.arm.stream_pose(&(base * tcp));
        t += CONTROL_PERIOD_S;
        let _ = rig.clock.advance_to(t);
        cell.with_state(|s| {
            asleep_sum += s.world.asleep_count() as f64 / s.world.cable.nodes() as f64;
            let fastest2 =
                s.world
                    .cable
                    .v
                    .iter()
                    .map(|v| v.norm_squared())
                    .fold(
                        0.0,
                        |a: f64, b| if b.is_nan() { f64::INFINITY } else { a.max(b) },
                    );
            stats.peak_node_speed_m_per_s = stats.peak_node_speed_m_per_s.max(fastest2.sqrt());
        });
        samples += 1.0;
    }
    cell.with_state(|s| {
        stats.steps = s.world.steps;
        stats.tactile_frames = s.tactile_frames;
        stats.camera_captures = s.camera_captures;
    });
    stats.asleep_fraction = asleep_sum / samples.max(1.0);
    stats
}

/// 3 cm above the cable point `arc_m` from the clamp, T's x along the cable,
/// pointing down.
fn plan_approach(cell: &SimCell, arc_m: f64) -> Isometry3<f64> {
    let snap = cell.snapshot();
    let line = &snap.cable_centreline_in_board_m;
    // The nearest node at or past `arc_m` whose surroundings (4 cm) are clear of
    // every fixture, so the fingers come down on the board.
    let first = ((arc_m / cable_segment_length_m()).round() as usize).clamp(1, line.len() - 2);
    let scenario = cell.scenario();
    let clear = |k: usize| {
        let q = nalgebra::Point2::new(line[k].x, line[k].y);
        scenario
            .fixtures
            .iter()
            .all(|f| crate::scenario::footprint_distance_m(f, q) > 0.04)
    };
    let k = (first..line.len() - 2)
        .chain(1..first)
        .find(|&k| clear(k))
        .unwrap_or(first);
    let p = line[k];
    let d = line[k + 1] - line[k - 1];
    let yaw = d.y.atan2(d.x);
    let down = UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI);
    let rotation = UnitQuaternion::from_axis_angle(&Vector3::z_axis(), yaw) * down;
    Isometry3::from_parts(Vector3::new(p.x, p.y, 0.03).into(), rotation)
}

/// Moves `tcp` toward `target` by at most `max_step_m` (and a proportional turn);
/// returns whether it has arrived.
fn step_towards(tcp: &mut Isometry3<f64>, target: &Isometry3<f64>, max_step_m: f64) -> bool {
    let d = target.translation.vector - tcp.translation.vector;
    let dist = d.norm();
    let angle = tcp.rotation.angle_to(&target.rotation);
    let max_turn = 0.5 * CONTROL_PERIOD_S;
    let f_lin = if dist > max_step_m {
        max_step_m / dist
    } else {
        1.0
    };
    let f_ang = if angle > max_turn {
        max_turn / angle
    } else {
        1.0
    };
    let f = f_lin.min(f_ang);
    tcp.translation.vector += d * f;
    tcp.rotation = tcp.rotation.slerp(&target.rotation, f);
    f >= 1.0
}

/// Node speed the tests take for a solver blowing up, m/s. Nothing in the cell
/// moves faster than a few m/s: the arm moves at 0.08 m/s in the script, and
/// stick-slip of a taut cable through a one- or two-node pinch flicks the
/// nodes beside the fingers at up to about 5 m/s (seen in the sweep below).
#[cfg(test)]
const PEAK_SPEED_GUARD_M_PER_S: f64 = 20.0;

#[cfg(test)]
mod tests {
    use super::*;

    /// The scripted motion really grasps and carries the cable, every sensor
    /// renders, and a run is reproducible (in debug builds the world also
    /// checks every step that the mobilities it keeps are current).
    #[test]
    fn the_script_grasps_renders_and_repeats() {
        let task = crate::scenario::reference_task();
        let scenario = Scenario::draw(&task, 1);
        let run = || {
            let cell = SimCell::with_config(scenario.clone(), SimConfig::default());
            let stats = run_script(&cell, 12.0, CAMERA_PERIOD_S);
            let snapshot = cell.snapshot();
            (stats, snapshot.cable_centreline_in_board_m)
        };
        let (stats, line) = run();
        assert_eq!(stats.steps, 12_000);
        assert!(stats.grasps >= 1, "no grasp took hold: {stats:?}");
        assert!(
            (710..=730).contains(&stats.tactile_frames),
            "{} tactile frames in 12 s at 60 Hz",
            stats.tactile_frames
        );
        assert_eq!(stats.camera_captures, 3);
        assert!(stats.asleep_fraction > 0.0 && stats.asleep_fraction < 1.0);
        assert!(
            stats.peak_node_speed_m_per_s < PEAK_SPEED_GUARD_M_PER_S,
            "a node reached {} m/s",
            stats.peak_node_speed_m_per_s
        );
        let (again, line_again) = run();
        assert_eq!(
            stats.asleep_fraction.to_bits(),
            again.asleep_fraction.to_bits()
        );
        assert_eq!(line, line_again);
    }
}

/// The bench's script on every standard board and several seeds: nothing blows
/// up. A sweep of about a minute in release; run with
/// `cargo test --release -p cablebt-sim -- --ignored sweep`.
#[cfg(test)]
mod sweep {
    use super::*;

    #[test]
    #[ignore]
    fn sweep_boards_and_seeds_without_blow_up() {
        let dir = std::path::Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../boards"));
        let mut boards: Vec<_> = std::fs::read_dir(dir)
            .expect("boards/")
            .filter_map(|e| e.ok().map(|e| e.path()))
            .filter(|p| p.extension().is_some_and(|x| x == "json"))
            .collect();
        boards.sort();
        assert_eq!(boards.len(), 6);
        for board in &boards {
            let task = cablebt_core::taskfile::read_task_file(board).expect("a task file");
            let report = real_time_factor(&task, 1, 20.0, 4);
            for run in &report.runs {
                println!(
                    "{} seed {}: {:.1}x, {} grasps, {} stops, peak {:.2} m/s, asleep {:.0} %",
                    board.display(),
                    run.seed,
                    run.real_time_factor,
                    run.grasps,
                    run.protective_stops,
                    run.peak_node_speed_m_per_s,
                    100.0 * run.mean_asleep_fraction
                );
                // A stop the arm cannot back out of repeats every cycle.
                assert!(
                    run.protective_stops < 500,
                    "{} seed {}: {} protective stops in 20 s",
                    board.display(),
                    run.seed,
                    run.protective_stops
                );
                assert!(
                    run.peak_node_speed_m_per_s < PEAK_SPEED_GUARD_M_PER_S,
                    "{} seed {}: a node reached {} m/s",
                    board.display(),
                    run.seed,
                    run.peak_node_speed_m_per_s
                );
            }
        }
    }
}
