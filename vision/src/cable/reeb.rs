//! The cable's skeleton: the cable points voxelised, the voxels joined into a
//! neighbour graph, and in each connected piece a Reeb graph of the geodesic
//! distance from a root voxel (Schulman et al. 2013; Jin et al. 2022): the
//! level sets of that distance, a node for each connected part of a level,
//! edges between touching parts of neighbouring levels. The piece's chain of
//! nodes is the Reeb graph's path from the root to its farthest level.

use std::cmp::Ordering;
use std::collections::{BinaryHeap, HashMap};

use nalgebra::{Point3, Vector3};

use crate::grid::{Grid, euclidean_clusters};

/// The voxelised cable and its connected pieces.
#[derive(Debug, Clone)]
pub struct Skeleton {
    /// Voxel centroids, m.
    pub voxels_m: Vec<Point3<f64>>,
    /// Each voxel's neighbours within the graph radius.
    pub neighbours: Vec<Vec<usize>>,
    /// Connected pieces (voxel indices), largest first.
    pub pieces: Vec<Vec<usize>>,
    /// The piece each voxel is in.
    pub piece_of: Vec<usize>,
}

/// Voxelises `points` at `voxel_m` and links voxels within `radius_m`.
pub fn skeleton(points: &[Point3<f64>], voxel_m: f64, radius_m: f64) -> Skeleton {
    let mut cells: HashMap<[i64; 3], (Vector3<f64>, usize)> = HashMap::new();
    for p in points {
        // Board-sized coordinates over millimetre voxels: far inside i64.
        let key = [p.x, p.y, p.z].map(|v| (v / voxel_m).floor() as i64);
        let e = cells.entry(key).or_insert((Vector3::zeros(), 0));
        e.0 += p.coords;
        e.1 += 1;
    }
    let mut keyed: Vec<([i64; 3], Point3<f64>)> = cells
        .into_iter()
        .map(|(k, (sum, n))| (k, Point3::from(sum / n as f64)))
        .collect();
    // Deterministic order whatever the hash map's.
    keyed.sort_by_key(|a| a.0);
    let voxels_m: Vec<Point3<f64>> = keyed.into_iter().map(|(_, p)| p).collect();
    let grid = Grid::new(&voxels_m, radius_m);
    let neighbours: Vec<Vec<usize>> = voxels_m
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let mut n = Vec::new();
            grid.for_each_within(&voxels_m, v, radius_m, |j| {
                if j != i {
                    n.push(j);
                }
            });
            n
        })
        .collect();
    let pieces = euclidean_clusters(&voxels_m, radius_m);
    let mut piece_of = vec![0; voxels_m.len()];
    for (k, piece) in pieces.iter().enumerate() {
        for &i in piece {
            piece_of[i] = k;
        }
    }
    Skeleton {
        voxels_m,
        neighbours,
        pieces,
        piece_of,
    }
}

#[derive(PartialEq)]
struct Item(f64, usize);

impl Eq for Item {}

impl PartialOrd for Item {
    fn partial_cmp(&self, other: &Self) -> Option<Ordering> {
        Some(self.cmp(other))
    }
}

impl Ord for Item {
    fn cmp(&self, other: &Self) -> Ordering {
        // A min-heap on distance.
        other.0.total_cmp(&self.0).then(other.1.cmp(&self.1))
    }
}

/// A walk of a piece's Reeb graph from a root voxel (see
/// [`Skeleton::reeb_walk`]).
#[derive(Debug, Clone, Default)]
pub struct ReebWalk {
    /// The chain of points from the root voxel to the farthest voxel.
    pub chain: Vec<Point3<f64>>,
    /// The voxels of the Reeb nodes the chain went through.
    pub covered: Vec<usize>,
    /// A voxel of each long branch left at a junction (another strand the
    /// cable touches there, to be traced later).
    pub branches_left: Vec<usize>,
}

impl Skeleton {
    /// Geodesic distances from `root` over the voxels `allowed` (all when
    /// `None`) of its piece (infinite elsewhere).
    pub fn geodesic(&self, root: usize, allowed: Option<&[bool]>) -> Vec<f64> {
        let mut dist = vec![f64::INFINITY; self.voxels_m.len()];
        dist[root] = 0.0;
        let mut heap = BinaryHeap::from([Item(0.0, root)]);
        while let Some(Item(d, i)) = heap.pop() {
            if d > dist[i] {
                continue;
            }
            for &j in &self.neighbours[i] {
                if allowed.is_some_and(|a| !a[j]) {
                    continue;
                }
                let nd = d + (self.voxels_m[j] - self.voxels_m[i]).norm();
                if nd < dist[j] {
                    dist[j] = nd;
                    heap.push(Item(nd, j));
                }
            }
        }
        dist
    }

    /// The chain of Reeb nodes of `root`'s piece, from the root to the
    /// farthest level, with levels `level_m` wide. The first point is the
    /// root voxel, the last the farthest voxel.
    pub fn reeb_chain(&self, root: usize, level_m: f64) -> Vec<Point3<f64>> {
        self.reeb_walk(root, level_m, None, None, usize::MAX).chain
    }

    /// [`Skeleton::reeb_chain`] over the voxels `allowed` (all when `None`),
    /// with junctions: where the Reeb graph forks into two or more branches
    /// each at least `branch_levels` levels long, the cable touches another
    /// strand of itself (or crosses it), and the walk goes on along the
    /// branch that best continues its heading (`heading_in` until the walk
    /// has 12 mm of its own), leaving the others in
    /// [`ReebWalk::branches_left`]. At any other fork (a spur of noise) it
    /// takes the branch that reaches farthest.
    pub fn reeb_walk(
        &self,
        root: usize,
        level_m: f64,
        allowed: Option<&[bool]>,
        heading_in: Option<Vector3<f64>>,
        branch_levels: usize,
    ) -> ReebWalk {
        let dist = self.geodesic(root, allowed);
        // The piece (what the allowed voxels reach), in index order.
        let piece: Vec<usize> = (0..dist.len()).filter(|&i| dist[i].is_finite()).collect();
        // Level of each voxel of the piece; a few hundred levels at most.
        let level = |i: usize| (dist[i] / level_m).floor() as usize;
        // Connected parts of each level: union-find over same-level edges.
        let mut parent: HashMap<usize, usize> = piece.iter().map(|&i| (i, i)).collect();
        fn find(parent: &mut HashMap<usize, usize>, i: usize) -> usize {
            let mut r = i;
            while parent[&r] != r {
                r = parent[&r];
            }
            let mut k = i;
            while parent[&k] != r {
                let next = parent[&k];
                parent.insert(k, r);
                k = next;
            }
            r
        }
        for &i in &piece {
            for &j in &self.neighbours[i] {
                if dist[j].is_finite() && level(i) == level(j) {
                    let (a, b) = (find(&mut parent, i), find(&mut parent, j));
                    if a != b {
                        parent.insert(a.max(b), a.min(b));
                    }
                }
            }
        }
        // Reeb nodes: one a part, with its level and centroid.
        let mut node_of: HashMap<usize, usize> = HashMap::new();
        let mut nodes: Vec<(usize, Vector3<f64>, usize)> = Vec::new();
        for &i in &piece {
            let r = find(&mut parent, i);
            let k = *node_of.entry(r).or_insert_with(|| {
                nodes.push((level(i), Vector3::zeros(), 0));
                nodes.len() - 1
            });
            nodes[k].1 += self.voxels_m[i].coords;
            nodes[k].2 += 1;
        }
        let voxel_node: HashMap<usize, usize> = piece
            .iter()
            .map(|&i| (i, node_of[&find(&mut parent, i)]))
            .collect();
        // Edges from each node to the touching nodes one level up.
        let mut up: Vec<Vec<usize>> = vec![Vec::new(); nodes.len()];
        for &i in &piece {
            for &j in &self.neighbours[i] {
                let (Some(&a), Some(&b)) = (voxel_node.get(&i), voxel_node.get(&j)) else {
                    continue;
                };
                if nodes[b].0 == nodes[a].0 + 1 && !up[a].contains(&b) {
                    up[a].push(b);
                }
            }
        }
        // Farthest level reachable from each node, top levels first.
        let mut order: Vec<usize> = (0..nodes.len()).collect();
        order.sort_by_key(|&k| std::cmp::Reverse(nodes[k].0));
        let mut reach: Vec<usize> = nodes.iter().map(|n| n.0).collect();
        for &k in &order {
            for &u in &up[k] {
                reach[k] = reach[k].max(reach[u]);
            }
        }
        let centroid = |k: usize| Point3::from(nodes[k].1 / nodes[k].2 as f64);
        let mut chain = vec![self.voxels_m[root]];
        let mut path = Vec::new();
        let mut branches_left = Vec::new();
        let mut at = voxel_node[&root];
        loop {
            path.push(at);
            chain.push(centroid(at));
            let long: Vec<usize> = up[at]
                .iter()
                .copied()
                .filter(|&u| reach[u] >= nodes[at].0.saturating_add(branch_levels))
                .collect();
            let next = if long.len() >= 2 {
                let here = chain[chain.len() - 1];
                let heading = chain
                    .iter()
                    .rev()
                    .find(|p| (here - *p).norm() > 0.012)
                    .map(|p| here - p)
                    .or(heading_in)
                    .and_then(|h| h.try_normalize(1e-9));
                let straightness = |u: usize| {
                    let v = (centroid(u) - here).try_normalize(1e-9);
                    match (heading, v) {
                        (Some(h), Some(v)) => h.dot(&v),
                        _ => -1.0,
                    }
                };
                let best = long
                    .iter()
                    .copied()
                    .max_by(|&a, &b| straightness(a).total_cmp(&straightness(b)));
                for &u in &long {
                    if Some(u) != best
                        && let Some(&v) = piece.iter().find(|&&v| voxel_node[&v] == u)
                    {
                        branches_left.push(v);
                    }
                }
                best
            } else {
                up[at]
                    .iter()
                    .copied()
                    .max_by_key(|&u| (reach[u], nodes[u].2))
            };
            let Some(next) = next else {
                break;
            };
            at = next;
        }
        // The farthest voxel of the branch walked closes the chain.
        let on_path: std::collections::HashSet<usize> = path.iter().copied().collect();
        let covered: Vec<usize> = piece
            .iter()
            .copied()
            .filter(|v| on_path.contains(&voxel_node[v]))
            .collect();
        let far = if branches_left.is_empty() {
            piece
                .iter()
                .copied()
                .max_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        } else {
            covered
                .iter()
                .copied()
                .max_by(|&a, &b| dist[a].total_cmp(&dist[b]))
        };
        if let Some(far) = far {
            chain.push(self.voxels_m[far]);
        }
        // Drop the second point when it doubles back (the root's own level).
        ReebWalk {
            chain: dedupe(chain, level_m * 0.3),
            covered,
            branches_left,
        }
    }
}

/// Drops points nearer than `min_m` to the previous kept one.
fn dedupe(chain: Vec<Point3<f64>>, min_m: f64) -> Vec<Point3<f64>> {
    let mut out: Vec<Point3<f64>> = Vec::with_capacity(chain.len());
    for p in chain {
        if out.last().is_none_or(|q| (p - q).norm() >= min_m) {
            out.push(p);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 4 mm wide strand's points from `a` to `b`, a millimetre apart.
    fn strand(a: [f64; 2], b: [f64; 2]) -> Vec<Point3<f64>> {
        let d = [b[0] - a[0], b[1] - a[1]];
        let len = d[0].hypot(d[1]);
        let (u, w) = ([d[0] / len, d[1] / len], [-d[1] / len, d[0] / len]);
        let mut out = Vec::new();
        for s in 0..=(len * 1000.0) as usize {
            for k in -2i32..=2 {
                let (s, k) = (s as f64 * 0.001, f64::from(k) * 0.001);
                out.push(Point3::new(
                    a[0] + u[0] * s + w[0] * k,
                    a[1] + u[1] * s + w[1] * k,
                    0.002,
                ));
            }
        }
        out
    }

    #[test]
    fn a_walk_goes_straight_through_a_strand_it_touches() {
        // The cable along y = 0, and another strand of it coming down to
        // 6 mm from it at x = 0.1 (its end touches, as where a loop of the
        // cable lies against itself), longer than the way on.
        let mut points = strand([0.0, 0.0], [0.2, 0.0]);
        points.extend(strand([0.1, 0.006], [0.1, 0.25]));
        let sk = skeleton(&points, 0.003, 0.006);
        assert_eq!(sk.pieces.len(), 1, "the strands touch");
        let root = (0..sk.voxels_m.len())
            .min_by(|&a, &b| sk.voxels_m[a].x.total_cmp(&sk.voxels_m[b].x))
            .unwrap();
        // Without junctions the chain takes the farthest branch, up.
        let plain = sk.reeb_chain(root, 0.008);
        let end = plain[plain.len() - 1];
        assert!(end.y > 0.2, "plain chain ends at {end:?}");
        let walk = sk.reeb_walk(root, 0.008, None, None, 3);
        let end = walk.chain[walk.chain.len() - 1];
        println!(
            "walk ends at ({:.3}, {:.3}), {} branch(es) left",
            end.x,
            end.y,
            walk.branches_left.len()
        );
        assert!(end.x > 0.19 && end.y.abs() < 0.004, "walk ends at {end:?}");
        assert_eq!(walk.branches_left.len(), 1);
        let left = sk.voxels_m[walk.branches_left[0]];
        assert!(
            (left.x - 0.1).abs() < 0.01 && left.y > 0.003,
            "left {left:?}"
        );
    }
}
