//! Connected regions of a binary mask, found on its runs (row segments).
//!
//! GelSight masks are sparse (63 dots and one contact on 76 800 pixels), so
//! labelling runs with a union-find is several times faster here than OpenCV's
//! `connectedComponentsWithStats`, which labels every pixel.

/// A horizontal segment of set pixels: `row`, columns `start..end`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Run {
    pub row: u32,
    pub start: u32,
    pub end: u32,
}

/// A region's size and bounding box (inclusive), px.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Region {
    pub area: usize,
    pub left: u32,
    pub top: u32,
    pub right: u32,
    pub bottom: u32,
}

/// The 8-connected regions of a mask.
#[derive(Debug, Default)]
pub(crate) struct Regions {
    /// The runs, row by row.
    pub runs: Vec<Run>,
    /// The region of each run.
    pub run_region: Vec<u32>,
    /// The regions.
    pub regions: Vec<Region>,
    parent: Vec<u32>,
    root_region: Vec<u32>,
}

impl Regions {
    /// Labels the non-zero pixels of `mask` (`width` a row).
    pub(crate) fn label(&mut self, mask: &[u8], width: usize) {
        self.runs.clear();
        self.parent.clear();
        let mut prev_row = 0..0;
        for (row, pixels) in mask.chunks_exact(width).enumerate() {
            let row_start = self.runs.len();
            let mut col = 0;
            while col < width {
                // Skip empty pixels eight at a time, landing on the first set one.
                while let Some(word) = pixels.get(col..col + 8) {
                    let word = <[u8; 8]>::try_from(word).map_or(0, u64::from_le_bytes);
                    if word != 0 {
                        col += (word.trailing_zeros() / 8) as usize;
                        break;
                    }
                    col += 8;
                }
                while col < width && pixels[col] == 0 {
                    col += 1;
                }
                if col >= width {
                    break;
                }
                let start = col;
                // Run on eight at a time, landing on the first empty pixel.
                while let Some(word) = pixels.get(col..col + 8) {
                    let word = <[u8; 8]>::try_from(word).map_or(0, u64::from_le_bytes);
                    let zero_bytes =
                        word.wrapping_sub(0x0101_0101_0101_0101) & !word & 0x8080_8080_8080_8080;
                    if zero_bytes != 0 {
                        col += (zero_bytes.trailing_zeros() / 8) as usize;
                        break;
                    }
                    col += 8;
                }
                while col < width && pixels[col] != 0 {
                    col += 1;
                }
                let id = self.runs.len() as u32;
                self.runs.push(Run {
                    row: row as u32,
                    start: start as u32,
                    end: col as u32,
                });
                self.parent.push(id);
            }
            // Join this row's runs with the previous row's they touch
            // (diagonals count).
            let current = row_start..self.runs.len();
            let mut p = prev_row.start;
            for c in current.clone() {
                let run = self.runs[c];
                while p < prev_row.end && self.runs[p].end < run.start {
                    p += 1;
                }
                let mut q = p;
                while q < prev_row.end && self.runs[q].start <= run.end {
                    self.union(c as u32, q as u32);
                    q += 1;
                }
            }
            prev_row = current;
        }
        // Number the regions and measure them.
        self.regions.clear();
        self.run_region.clear();
        self.root_region.clear();
        self.root_region.resize(self.runs.len(), u32::MAX);
        for i in 0..self.runs.len() {
            let root = self.find(i as u32) as usize;
            let run = self.runs[i];
            if self.root_region[root] == u32::MAX {
                self.root_region[root] = self.regions.len() as u32;
                self.regions.push(Region {
                    area: 0,
                    left: run.start,
                    top: run.row,
                    right: run.end - 1,
                    bottom: run.row,
                });
            }
            let id = self.root_region[root];
            let region = &mut self.regions[id as usize];
            region.area += (run.end - run.start) as usize;
            region.left = region.left.min(run.start);
            region.right = region.right.max(run.end - 1);
            region.bottom = run.row;
            self.run_region.push(id);
        }
    }

    fn find(&mut self, mut i: u32) -> u32 {
        while self.parent[i as usize] != i {
            let grandparent = self.parent[self.parent[i as usize] as usize];
            self.parent[i as usize] = grandparent;
            i = grandparent;
        }
        i
    }

    fn union(&mut self, a: u32, b: u32) {
        let (ra, rb) = (self.find(a), self.find(b));
        if ra != rb {
            // The older run's root stays root, so regions number top-down.
            let (keep, join) = if ra < rb { (ra, rb) } else { (rb, ra) };
            self.parent[join as usize] = keep;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn regions_join_across_rows_and_diagonals() {
        #[rustfmt::skip]
        let mask = [
            1, 1, 0, 0, 0, 1, 0, 0, 0, 0,
            0, 0, 1, 0, 0, 1, 0, 0, 0, 0,
            0, 0, 0, 0, 0, 0, 0, 0, 1, 1,
            1, 0, 0, 0, 0, 0, 0, 0, 0, 1,
        ];
        let mut regions = Regions::default();
        regions.label(&mask, 10);
        assert_eq!(regions.regions.len(), 4, "{:?}", regions.regions);
        let areas: Vec<usize> = regions.regions.iter().map(|r| r.area).collect();
        assert_eq!(areas, vec![3, 2, 3, 1]);
        assert_eq!(
            regions.regions[0],
            Region {
                area: 3,
                left: 0,
                top: 0,
                right: 2,
                bottom: 1
            }
        );
        assert_eq!(
            regions.regions[2],
            Region {
                area: 3,
                left: 8,
                top: 2,
                right: 9,
                bottom: 3
            }
        );
    }

    #[test]
    fn a_u_shape_is_one_region() {
        #[rustfmt::skip]
        let mask = [
            1, 0, 0, 0, 0, 0, 0, 0, 0, 1,
            1, 0, 0, 0, 1, 1, 0, 0, 0, 1,
            1, 1, 1, 1, 0, 0, 1, 1, 1, 1,
        ];
        let mut regions = Regions::default();
        regions.label(&mask, 10);
        assert_eq!(regions.regions.len(), 1, "{:?}", regions.regions);
        assert_eq!(regions.regions[0].area, 14);
    }
}
