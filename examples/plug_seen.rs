//! Debug: where the insert row's camera sees the plug against where it is
//! (`cargo run --release --example plug_seen -- SEED...`).
use cablebt::simulation::{SimulatedCell, TouchSource};
use nalgebra::{Point3, Vector3};

fn main() -> anyhow::Result<()> {
    for seed in std::env::args()
        .skip(1)
        .filter_map(|s| s.parse::<u64>().ok())
    {
        let setup = cablebt::bench::primitives::setup("insert", seed)?;
        let held = setup
            .held_start
            .clone()
            .ok_or_else(|| anyhow::anyhow!("no held start"))?;
        let scenario = cablebt_sim::Scenario::draw_held(&setup.board, seed, &held)?;
        let simulated = SimulatedCell::from_scenario(scenario, TouchSource::GroundTruth)?;
        let snap = simulated.sim.snapshot();
        let shell = snap.plug_shell_in_board;
        let init = &simulated.sim.scenario().initial_centreline_in_board_m;
        let off = |c: &[Point3<f64>]| {
            c.iter()
                .filter(|p| p.x < 0.0 || p.x > 0.6 || p.y < 0.0 || p.y > 0.45)
                .count()
        };
        let now = &snap.cable_centreline_in_board_m;
        let moved: Vec<(usize, f64)> = init
            .iter()
            .zip(now.iter())
            .enumerate()
            .map(|(i, (a, b))| (i, (a - b).norm()))
            .filter(|(i, _)| i % 10 == 0)
            .collect();
        println!(
            "  nodes {} vs {}; moved by index: {:?}",
            init.len(),
            now.len(),
            moved
                .iter()
                .map(|(i, d)| format!("{i}:{:.0}", d * 1e3))
                .collect::<Vec<_>>()
        );
        if let (Some(a), Some(b)) = (init.last(), snap.cable_centreline_in_board_m.last()) {
            println!(
                "  layout's last node ({:.1}, {:.1}) mm, {} nodes off the board; now ({:.1}, {:.1}) mm, {} off",
                a.x * 1e3,
                a.y * 1e3,
                off(init),
                b.x * 1e3,
                b.y * 1e3,
                off(&snap.cable_centreline_in_board_m)
            );
        }
        let tip = shell.translation.vector;
        let axis = shell.rotation * Vector3::z();
        let cloud = simulated.rig.camera.capture()?;
        let pts: Vec<(Point3<f64>, [u8; 3])> = cloud
            .points_in_camera_m
            .iter()
            .zip(cloud.colours.iter())
            .map(|(p, c)| (cloud.board_from_camera * p.cast::<f64>(), *c))
            .collect();
        let near: Vec<_> = pts
            .iter()
            .filter(|(p, _)| (p.xy().coords - tip.xy()).norm() < 0.04)
            .collect();
        let silver = near
            .iter()
            .filter(|(_, c)| c.iter().all(|&v| (v as i32 - 190).abs() < 15))
            .count();
        println!(
            "seed {seed}: tip ({:.1}, {:.1}, {:.1}) mm axis ({:.2}, {:.2}, {:.2}); {} points within 4 cm, {silver} silver",
            tip.x * 1e3,
            tip.y * 1e3,
            tip.z * 1e3,
            axis.x,
            axis.y,
            axis.z,
            near.len()
        );
        let socket = &setup.board.route[1].pose;
        println!(
            "  socket yaw {:.3} rad, its y ({:.2}, {:.2}), flipped {}",
            socket.yaw,
            -socket.yaw.sin(),
            socket.yaw.cos(),
            scenario_flipped(&simulated)
        );
        let true_socket = simulated.sim.snapshot();
        let _ = true_socket;
        let sc = tip - axis * 0.006;
        let sil: Vec<_> = pts
            .iter()
            .filter(|(p, c)| {
                (p.xy().coords - sc.xy()).norm() < 0.012
                    && c.iter().all(|&v| (v as i32 - 190).abs() < 12)
                    && p.z > 0.0015
                    && p.z < 0.014
            })
            .map(|(p, _)| p.coords)
            .collect();
        let m = sil.iter().fold(Vector3::zeros(), |a, b| a + b) / sil.len().max(1) as f64;
        let green: Vec<_> = pts
            .iter()
            .filter(|(p, c)| {
                (p.z - 0.025).abs() < 0.006
                    && c.iter()
                        .zip([40u8, 170, 70])
                        .all(|(&v, w)| (v as i32 - w as i32).abs() < 12)
            })
            .map(|(p, _)| p.coords)
            .collect();
        let allg: Vec<_> = pts
            .iter()
            .filter(|(_, c)| {
                c.iter()
                    .zip([40u8, 170, 70])
                    .all(|(&v, w)| (v as i32 - w as i32).abs() < 12)
            })
            .map(|(p, _)| p.coords)
            .collect();
        let mut hist = [0usize; 8];
        for p in &allg {
            let k = ((p.z / 0.005).floor().max(0.0) as usize).min(7);
            hist[k] += 1;
        }
        println!("  green points {} by 5 mm of z: {:?}", allg.len(), hist);
        let g = green.iter().fold(Vector3::zeros(), |a, b| a + b) / green.len().max(1) as f64;
        println!(
            "  raw shell centroid ({:.1}, {:.1}, {:.1}) of {} vs true centre ({:.1}, {:.1}, {:.1}); green top centroid ({:.1}, {:.1}) of {} vs task ({:.1}, {:.1})",
            m.x * 1e3,
            m.y * 1e3,
            m.z * 1e3,
            sil.len(),
            sc.x * 1e3,
            sc.y * 1e3,
            sc.z * 1e3,
            g.x * 1e3,
            g.y * 1e3,
            green.len(),
            socket.x * 1e3,
            socket.y * 1e3
        );
        match cablebt_skills::leaves::insert::find_plug(&pts, socket) {
            Ok(s) => {
                let om_true = tip - axis * 0.022;
                println!(
                    "  seen overmould ({:.1}, {:.1}) mm (true ({:.1}, {:.1})), axis ({:.2}, {:.2}), points {:?}",
                    s.overmould_centre.x * 1e3,
                    s.overmould_centre.y * 1e3,
                    om_true.x * 1e3,
                    om_true.y * 1e3,
                    s.axis.x,
                    s.axis.y,
                    s.points
                );
            }
            Err(e) => println!("  not found: {e}"),
        }
    }
    Ok(())
}

fn scenario_flipped(s: &SimulatedCell) -> bool {
    s.sim.scenario().plug_roll_flipped
}
