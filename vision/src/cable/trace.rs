//! Tracing the cable from the START clamp to the CONNECTOR, and reading the
//! route off it: the order fixtures are passed in, the yaw of START, SLOT and
//! CONNECTOR from the cable's heading through them, and each pivot's wrap
//! direction from which side of the cable the peg lies on.

use nalgebra::{Point2, Point3, Vector2, Vector3};

use cablebt_core::spec;
use cablebt_core::{Fixture, FixtureType, Pose2D, WrapDirection};

use super::reeb::{Skeleton, skeleton};
use super::wrap::{arc_round_shaft, pivot_wrap};
use crate::cpd::{CpdParams, register_nonrigid};
use crate::error::VisionError;
use crate::fixtures::Detection;
use crate::params::VisionParams;

/// The traced cable and the route read off it.
#[derive(Debug, Clone, PartialEq)]
pub struct Trace {
    /// The route: START first, CONNECTOR last.
    pub route: Vec<Fixture>,
    /// The completed cable's nodes from the clamp on, in B, m.
    pub nodes_m: Vec<Point3<f64>>,
    /// The skeleton's chain before completion (Reeb nodes, gaps unbridged).
    pub chain_m: Vec<Point3<f64>>,
    /// Fixtures the cable does not pass (left out of the route).
    pub unrouted: Vec<Detection>,
    /// Voxels of cable pieces the trace did not reach.
    pub unreached_voxels: usize,
}

fn xy(p: &Point3<f64>) -> Point2<f64> {
    Point2::new(p.x, p.y)
}

/// The chain of the visible cable pieces from `start`, each a Reeb chain,
/// bridging gaps up to `params.max_gap_m`.
fn chain_pieces(
    sk: &Skeleton,
    start: &Detection,
    params: &VisionParams,
) -> Result<(Vec<Point3<f64>>, usize), VisionError> {
    let centre = start.centre();
    let reach = spec::start::HALF_EXTENTS_M[0] + 0.025;
    let root = (0..sk.voxels_m.len())
        .filter(|&i| sk.pieces[sk.piece_of[i]].len() >= 2)
        .min_by(|&a, &b| {
            (xy(&sk.voxels_m[a]) - centre)
                .norm()
                .total_cmp(&(xy(&sk.voxels_m[b]) - centre).norm())
        })
        .filter(|&i| (xy(&sk.voxels_m[i]) - centre).norm() < reach)
        .ok_or_else(|| {
            VisionError::Untraceable(format!(
                "no cable within {:.0} mm of the START clamp at ({:.3}, {:.3})",
                reach * 1e3,
                centre.x,
                centre.y
            ))
        })?;
    // Pieces the chain has entered, voxels it has gone through, and the
    // voxels of strands left at junctions (where the cable touches itself)
    // that it may come back to.
    let mut used = vec![false; sk.pieces.len()];
    let mut covered = vec![false; sk.voxels_m.len()];
    let mut left: Vec<usize> = Vec::new();
    let mut chain: Vec<Point3<f64>> = Vec::new();
    let mut root = root;
    let mut heading: Option<Vector3<f64>> = None;
    loop {
        let piece = sk.piece_of[root];
        used[piece] = true;
        let allowed: Vec<bool> = covered.iter().map(|c| !c).collect();
        let walk = sk.reeb_walk(
            root,
            params.reeb_level_m,
            Some(&allowed),
            heading,
            JUNCTION_BRANCH_LEVELS,
        );
        for &v in &walk.covered {
            covered[v] = true;
        }
        left.extend(walk.branches_left);
        chain.extend(walk.chain);
        let end = chain[chain.len() - 1];
        let back = chain
            .iter()
            .rev()
            .find(|p| (*p - end).norm() > 0.012)
            .copied()
            .unwrap_or(chain[0]);
        heading = (end - back).try_normalize(1e-9);
        // Where the chain may go on: a piece not entered yet, or the rest of
        // a strand left at a junction.
        let mut open = vec![false; sk.voxels_m.len()];
        for (k, p) in sk.pieces.iter().enumerate() {
            if !used[k] && p.len() >= 2 {
                p.iter().for_each(|&i| open[i] = true);
            }
        }
        let mut stack: Vec<usize> = left.iter().copied().filter(|&i| !covered[i]).collect();
        while let Some(i) = stack.pop() {
            if open[i] || covered[i] {
                continue;
            }
            open[i] = true;
            stack.extend(sk.neighbours[i].iter().copied());
        }
        let mut best: Option<(f64, usize)> = None;
        for (i, v) in sk.voxels_m.iter().enumerate() {
            if !open[i] {
                continue;
            }
            let v = v - end;
            let d = v.norm();
            // Onward, not back along where the cable came from.
            let onward = heading.is_none_or(|h| d < 0.01 || h.dot(&v) > -0.35 * d);
            if onward && d <= params.max_gap_m && best.is_none_or(|b| d < b.0) {
                best = Some((d, i));
            }
        }
        match best {
            Some((_, i)) => root = i,
            None => break,
        }
    }
    let unreached = sk
        .pieces
        .iter()
        .enumerate()
        .filter(|(k, p)| !used[*k] && p.len() >= 3)
        .map(|(_, p)| p.len())
        .sum();
    Ok((chain, unreached))
}

/// A fork of the skeleton whose branches are each at least this many Reeb
/// levels long is a junction, where the cable touches or crosses itself;
/// shorter branches are spurs of noise.
const JUNCTION_BRANCH_LEVELS: usize = 3;

/// Points along `chain` every `spacing_m` (straight across gaps).
fn resample(chain: &[Point3<f64>], spacing_m: f64) -> Vec<Point3<f64>> {
    let mut out = vec![chain[0]];
    let mut carry = 0.0;
    for w in chain.windows(2) {
        let seg = w[1] - w[0];
        let len = seg.norm();
        let mut s = spacing_m - carry;
        while s <= len {
            out.push(w[0] + seg * (s / len));
            s += spacing_m;
        }
        carry = len - (s - spacing_m);
    }
    if let Some(last) = chain.last()
        && out
            .last()
            .is_some_and(|p| (p - last).norm() > 0.3 * spacing_m)
    {
        out.push(*last);
    }
    out
}

/// Cumulative arc length at each node.
fn arc_lengths(nodes: &[Point3<f64>]) -> Vec<f64> {
    let mut s = vec![0.0];
    for w in nodes.windows(2) {
        s.push(s[s.len() - 1] + (w[1] - w[0]).norm());
    }
    s
}

/// The point at arc length `s` (clamped to the ends).
fn at_arc(nodes: &[Point3<f64>], arcs: &[f64], s: f64) -> Point3<f64> {
    let k = arcs.partition_point(|&a| a < s);
    if k == 0 {
        return nodes[0];
    }
    if k >= nodes.len() {
        return nodes[nodes.len() - 1];
    }
    let t = (s - arcs[k - 1]) / (arcs[k] - arcs[k - 1]).max(1e-12);
    nodes[k - 1] + (nodes[k] - nodes[k - 1]) * t
}

/// Nearest approach of the cable (in plan view) to `c`: distance and arc length.
fn closest(nodes: &[Point3<f64>], arcs: &[f64], c: Point2<f64>) -> (f64, f64) {
    let mut best = (f64::INFINITY, 0.0);
    for (k, w) in nodes.windows(2).enumerate() {
        let (a, b) = (xy(&w[0]), xy(&w[1]));
        let ab = b - a;
        let t = ((c - a).dot(&ab) / ab.norm_squared().max(1e-18)).clamp(0.0, 1.0);
        let d = (a + ab * t - c).norm();
        if d < best.0 {
            best = (d, arcs[k] + t * (arcs[k + 1] - arcs[k]));
        }
    }
    best
}

/// The axis angle (mod pi) turned to point along `heading`, and how far off
/// the axis the heading is, rad.
fn resolve_axis(axis_rad: f64, heading: Vector2<f64>) -> (f64, f64) {
    let a = Vector2::new(axis_rad.cos(), axis_rad.sin());
    let h = heading.try_normalize(1e-12).unwrap_or(a);
    let yaw = if a.dot(&h) >= 0.0 {
        axis_rad
    } else {
        axis_rad + std::f64::consts::PI
    };
    let off = a.dot(&h).abs().clamp(0.0, 1.0).acos();
    // Wrapped into (-pi, pi].
    let yaw = (yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU) - std::f64::consts::PI;
    (yaw, off)
}

/// How far off a fixture's axis the cable may run through it before the
/// parse refuses it, rad.
const MAX_AXIS_OFF_RAD: f64 = 0.7;

/// Traces the cable in `cable_m` (in B) from the START detection and reads
/// the route off it.
pub fn trace_cable(
    cable_m: &[Point3<f64>],
    detections: &[Detection],
    params: &VisionParams,
) -> Result<Trace, VisionError> {
    if cable_m.len() < params.min_cable_points {
        return Err(VisionError::NoCable(cable_m.len()));
    }
    let find = |kind| detections.iter().find(|d| d.kind == kind);
    let (Some(start), Some(connector)) = (find(FixtureType::Start), find(FixtureType::Connector))
    else {
        return Err(VisionError::NoStart);
    };
    let sk = skeleton(
        cable_m,
        params.cable_voxel_m,
        params.cable_neighbour_radius_m,
    );
    let (chain, unreached) = chain_pieces(&sk, start, params)?;
    let total: usize = sk
        .pieces
        .iter()
        .filter(|p| p.len() >= 3)
        .map(Vec::len)
        .sum();
    if unreached * 5 > total {
        return Err(VisionError::Untraceable(format!(
            "{unreached} of {total} cable voxels are in pieces the trace from START cannot reach \
             (gaps over {:.0} mm?)",
            params.max_gap_m * 1e3
        )));
    }
    let end = xy(&chain[chain.len() - 1]);
    let end_off = (end - connector.centre()).norm();
    if end_off > 0.05 {
        return Err(VisionError::Untraceable(format!(
            "the traced cable ends at ({:.3}, {:.3}), {:.0} mm from the CONNECTOR",
            end.x,
            end.y,
            end_off * 1e3
        )));
    }
    // Wraps from the chain's jumps under the caps, and the chain bridged
    // round each shaft the way it wraps.
    let mut wraps: Vec<Option<WrapDirection>> = vec![None; detections.len()];
    let mut bridges: Vec<(usize, Vec<Point3<f64>>)> = Vec::new();
    for (k, d) in detections.iter().enumerate() {
        if d.kind != FixtureType::Pivot {
            continue;
        }
        let (dist, _) = closest(&chain, &arc_lengths(&chain), d.centre());
        if dist > spec::pivot::CAP_RADIUS_M + params.pass_margin_m {
            continue;
        }
        let (wrap, gap) = pivot_wrap(&chain, d.centre())?;
        wraps[k] = Some(wrap);
        if let Some(i) = gap {
            let arc = arc_round_shaft(
                &chain[i],
                &chain[i + 1],
                d.centre(),
                wrap,
                params.node_spacing_m,
            );
            bridges.push((i, arc));
        }
    }
    bridges.sort_by_key(|b| std::cmp::Reverse(b.0));
    let mut bridged = chain.clone();
    for (i, arc) in bridges {
        bridged.splice(i + 1..i + 1, arc);
    }
    // Completion: nodes along the chain registered onto the cable voxels.
    let init = resample(&bridged, params.node_spacing_m);
    let voxels: Vec<Point3<f64>> = sk
        .voxels_m
        .iter()
        .enumerate()
        .filter(|(i, _)| sk.pieces[sk.piece_of[*i]].len() >= 3)
        .map(|(_, p)| *p)
        .collect();
    let t0 = std::time::Instant::now();
    let cpd = register_nonrigid(&voxels, &init, &CpdParams::default());
    tracing::debug!(
        iterations = cpd.iterations,
        sigma_mm = cpd.sigma2_m2.sqrt() * 1e3,
        nodes = init.len(),
        points = voxels.len(),
        ms = t0.elapsed().as_secs_f64() * 1e3,
        "CPD completed the cable"
    );
    let nodes = cpd.moved;
    let arcs = arc_lengths(&nodes);
    let length = arcs[arcs.len() - 1];
    // Order: the arc length where the cable passes each fixture.
    let mut passed: Vec<(f64, usize)> = Vec::new();
    let mut unrouted = Vec::new();
    for (k, d) in detections.iter().enumerate() {
        if d.kind == FixtureType::Start {
            continue;
        }
        let half_minor = match d.kind {
            FixtureType::Pivot => spec::pivot::CAP_RADIUS_M,
            FixtureType::Slot => spec::slot::WALL_OUTER_Y_M,
            _ => spec::connector::HALF_EXTENTS_M[1],
        };
        let (dist, s) = closest(&nodes, &arcs, d.centre());
        if d.kind == FixtureType::Connector {
            passed.push((length, k));
        } else if dist <= half_minor + params.pass_margin_m {
            if d.kind == FixtureType::Pivot && wraps[k].is_none() {
                // Passed by the completed cable but not by the chain: the
                // wrap is judged on the completed cable.
                wraps[k] = Some(pivot_wrap(&nodes, d.centre())?.0);
            }
            passed.push((s, k));
        } else {
            unrouted.push(d.clone());
        }
    }
    passed.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut route = Vec::with_capacity(passed.len() + 1);
    let heading_at = |s: f64, half: f64| -> Vector2<f64> {
        let a = at_arc(&nodes, &arcs, s - half);
        let b = at_arc(&nodes, &arcs, s + half);
        xy(&b) - xy(&a)
    };
    // START: the cable leaves its +x face.
    let out_of_start = xy(&at_arc(&nodes, &arcs, 0.03)) - start.centre();
    let (yaw, off) = resolve_axis(start.footprint.axis_rad, out_of_start);
    check_axis("START", off, start)?;
    route.push(fixture("start".into(), start, yaw, None));
    let (mut pivots, mut slots) = (0, 0);
    for (s, k) in passed {
        let d = &detections[k];
        match d.kind {
            FixtureType::Pivot => {
                pivots += 1;
                let wrap = wraps[k].ok_or_else(|| {
                    VisionError::Untraceable(format!(
                        "no wrap found for the pivot at ({:.3}, {:.3})",
                        d.centre().x,
                        d.centre().y
                    ))
                })?;
                route.push(Fixture {
                    id: format!("p{pivots}"),
                    kind: Some(FixtureType::Pivot),
                    pose: Pose2D {
                        x: d.centre().x,
                        y: d.centre().y,
                        yaw: 0.0,
                    },
                    wrap: Some(wrap),
                });
            }
            FixtureType::Slot => {
                slots += 1;
                let (yaw, off) = resolve_axis(d.footprint.axis_rad, heading_at(s, 0.02));
                check_axis("SLOT", off, d)?;
                route.push(fixture(format!("s{slots}"), d, yaw, None));
            }
            FixtureType::Connector => {
                // The cable arrives from the -x side: the last node more than
                // 30 mm from the socket in plan view.
                let c = d.centre();
                let before = nodes
                    .iter()
                    .rev()
                    .find(|p| (xy(p) - c).norm() > 0.03)
                    .map_or(c, xy);
                let (yaw, off) = resolve_axis(d.footprint.axis_rad, c - before);
                check_axis("CONNECTOR", off, d)?;
                route.push(fixture("conn".into(), d, yaw, None));
            }
            FixtureType::Start => {}
        }
    }
    Ok(Trace {
        route,
        nodes_m: nodes,
        chain_m: chain,
        unrouted,
        unreached_voxels: unreached,
    })
}

fn fixture(id: String, d: &Detection, yaw: f64, wrap: Option<WrapDirection>) -> Fixture {
    Fixture {
        id,
        kind: Some(d.kind),
        pose: Pose2D {
            x: d.centre().x,
            y: d.centre().y,
            yaw,
        },
        wrap,
    }
}

fn check_axis(name: &str, off: f64, d: &Detection) -> Result<(), VisionError> {
    if off > MAX_AXIS_OFF_RAD {
        return Err(VisionError::Untraceable(format!(
            "the cable runs {:.0} deg off the axis of the {name} at ({:.3}, {:.3})",
            off.to_degrees(),
            d.centre().x,
            d.centre().y
        )));
    }
    Ok(())
}
