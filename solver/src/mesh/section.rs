//! Two-dimensional cross-sections (x, y in mm), later extruded along z.
//!
//! Pillar disc, an O-grid ("butterfly"): a core block of n x n quads whose
//! boundary is the square of half-width b = 0.5 R with its edges bulged
//! outwards (a blend of the square and the circle of radius b sqrt 2,
//! `CORE_BULGE` of the circle), and four ring blocks of n x m quads from the
//! core boundary out to the circle of radius R. Circle nodes are equally
//! spaced in angle (4n of them), so the arc spacing is pi R / (2 n).
//!
//! Substrate section: the disc, then four more ring blocks from the circle
//! out to the square of half-width a, graded radially, then a Cartesian grid
//! from that square out to the block edges (half-widths `half_x`, `half_y`),
//! graded so the element size grows towards at most `h_max`. Every quad
//! carries a flag: inside the pillar disc or not. Blocks are built
//! separately and their coincident nodes welded.

use super::grading::graded;
use super::weld::{model_size, weld};

/// Fraction of the circle in the bulged edges of the O-grid core.
pub(crate) const CORE_BULGE: f64 = 0.3;
/// Core half-width b over the pillar radius R.
pub(crate) const CORE_HALF_WIDTH: f64 = 0.5;

/// A 2-D quad mesh; quads counter-clockwise seen from +z.
#[derive(Clone, Debug, Default)]
pub(crate) struct Section {
    pub nodes: Vec<[f64; 2]>,
    pub quads: Vec<[usize; 4]>,
    pub in_disc: Vec<bool>,
}

impl Section {
    /// Adds a structured block from its (ni+1) x (nj+1) grid of points
    /// `grid[i][j]`, orienting every quad counter-clockwise.
    fn add_grid(&mut self, grid: &[Vec<[f64; 2]>], in_disc: bool) {
        let base = self.nodes.len();
        let nj = grid[0].len();
        for row in grid {
            self.nodes.extend_from_slice(row);
        }
        let id = |i: usize, j: usize| base + i * nj + j;
        for i in 0..grid.len() - 1 {
            for j in 0..nj - 1 {
                let q = [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)];
                let quad = if signed_area(&self.nodes, q) > 0.0 {
                    q
                } else {
                    [q[0], q[3], q[2], q[1]]
                };
                self.quads.push(quad);
                self.in_disc.push(in_disc);
            }
        }
    }

    /// Merges coincident nodes of separately built blocks.
    fn welded(self) -> Section {
        let pts: Vec<[f64; 3]> = self.nodes.iter().map(|p| [p[0], p[1], 0.0]).collect();
        let (unique, map) = weld(&pts, 1e-9 * model_size(&pts));
        Section {
            nodes: unique.iter().map(|p| [p[0], p[1]]).collect(),
            quads: self.quads.iter().map(|q| q.map(|a| map[a])).collect(),
            in_disc: self.in_disc,
        }
    }
}

fn signed_area(nodes: &[[f64; 2]], q: [usize; 4]) -> f64 {
    let mut a = 0.0;
    for k in 0..4 {
        let (p, r) = (nodes[q[k]], nodes[q[(k + 1) % 4]]);
        a += p[0] * r[1] - r[0] * p[1];
    }
    0.5 * a
}

fn rot(p: [f64; 2], quarter_turns: usize) -> [f64; 2] {
    match quarter_turns % 4 {
        0 => p,
        1 => [-p[1], p[0]],
        2 => [-p[0], -p[1]],
        _ => [p[1], -p[0]],
    }
}

fn lerp(a: [f64; 2], b: [f64; 2], t: f64) -> [f64; 2] {
    [a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]
}

/// Right edge (x > 0) of the bulged core, t in [-1, 1] from (b, -b) to (b, b).
fn core_right(b: f64, t: f64) -> [f64; 2] {
    let phi = t * std::f64::consts::FRAC_PI_4;
    let c = CORE_BULGE * std::f64::consts::SQRT_2;
    [
        b * ((1.0 - CORE_BULGE) + c * phi.cos()),
        b * ((1.0 - CORE_BULGE) * t + c * phi.sin()),
    ]
}

/// Side k (0 = +x, 1 = +y, 2 = -x, 3 = -y) of a curve family, t in [-1, 1]
/// counter-clockwise; angle of the matching circle point kpi/2 + t pi/4.
fn side(k: usize, t: f64, right: impl Fn(f64) -> [f64; 2]) -> [f64; 2] {
    rot(right(t), k)
}

fn circle(r: f64, k: usize, t: f64) -> [f64; 2] {
    let th = k as f64 * std::f64::consts::FRAC_PI_2 + t * std::f64::consts::FRAC_PI_4;
    [r * th.cos(), r * th.sin()]
}

fn params(n: usize) -> Vec<f64> {
    (0..=n).map(|i| -1.0 + 2.0 * i as f64 / n as f64).collect()
}

/// Adds the O-grid disc of radius `r`: core n x n, rings n x m.
fn add_disc(sec: &mut Section, r: f64, n: usize, m: usize) {
    let b = CORE_HALF_WIDTH * r;
    let t = params(n);
    let edge = |k: usize, t: f64| side(k, t, |s| core_right(b, s));
    // Coons patch of the four bulged edges; u, v in [-1, 1].
    let core: Vec<Vec<[f64; 2]>> = t
        .iter()
        .map(|&u| {
            t.iter()
                .map(|&v| {
                    let (s, q) = (0.5 * (u + 1.0), 0.5 * (v + 1.0));
                    let (bo, to) = (edge(3, u), edge(1, -u));
                    let (le, ri) = (edge(2, -v), edge(0, v));
                    let c = [[-b, -b], [b, -b], [b, b], [-b, b]];
                    let mut p = [0.0; 2];
                    for d in 0..2 {
                        p[d] = (1.0 - s) * le[d] + s * ri[d] + (1.0 - q) * bo[d] + q * to[d]
                            - ((1.0 - s) * (1.0 - q) * c[0][d]
                                + s * (1.0 - q) * c[1][d]
                                + s * q * c[2][d]
                                + (1.0 - s) * q * c[3][d]);
                    }
                    p
                })
                .collect()
        })
        .collect();
    sec.add_grid(&core, true);
    for k in 0..4 {
        let ring: Vec<Vec<[f64; 2]>> = t
            .iter()
            .map(|&ti| {
                let (a, c) = (edge(k, ti), circle(r, k, ti));
                (0..=m).map(|l| lerp(a, c, l as f64 / m as f64)).collect()
            })
            .collect();
        sec.add_grid(&ring, true);
    }
}

/// The O-grid disc alone (a cylinder's cross-section).
pub(crate) fn disc_section(radius: f64, n_core: usize, n_ring: usize) -> Section {
    let mut sec = Section::default();
    add_disc(&mut sec, radius, n_core, n_ring);
    sec.welded()
}

/// Sizes of the substrate cross-section.
#[derive(Clone, Copy, Debug)]
pub(crate) struct SubstrateLayout {
    pub radius: f64,
    pub n_core: usize,
    pub n_ring: usize,
    /// Radial size of the first substrate ring next to the circle (mm).
    pub first_ring: f64,
    /// Half-width a of the square that ends the substrate rings (mm).
    pub square_half: f64,
    /// Half-widths of the substrate block in x and y (mm).
    pub half_x: f64,
    pub half_y: f64,
    /// Largest element size allowed in the substrate (mm).
    pub h_max: f64,
}

/// Disc plus substrate rings plus Cartesian bands.
pub(crate) fn substrate_section(lay: &SubstrateLayout) -> Section {
    let (r, n, a) = (lay.radius, lay.n_core, lay.square_half);
    let mut sec = Section::default();
    add_disc(&mut sec, r, n, lay.n_ring);
    let t = params(n);
    // Radial fractions from the circle to the square, sized on the mean ring
    // width and capped so the longest (diagonal) ray stays below h_max.
    let h_sq = (2.0 * a / n as f64).min(lay.h_max);
    let widths: Vec<f64> = t
        .iter()
        .map(|&ti| {
            let (c, s) = (circle(r, 0, ti), [a, a * ti]);
            ((s[0] - c[0]).powi(2) + (s[1] - c[1]).powi(2)).sqrt()
        })
        .collect();
    let mean = widths.iter().sum::<f64>() / widths.len() as f64;
    let longest = widths.iter().cloned().fold(0.0, f64::max);
    let h_end = h_sq.min(lay.h_max * mean / longest);
    let frac: Vec<f64> = graded(mean, lay.first_ring.min(h_end), h_end)
        .iter()
        .map(|x| x / mean)
        .collect();
    for k in 0..4 {
        let ring: Vec<Vec<[f64; 2]>> = t
            .iter()
            .map(|&ti| {
                let (c, s) = (circle(r, k, ti), rot([a, a * ti], k));
                frac.iter().map(|&f| lerp(c, s, f)).collect()
            })
            .collect();
        sec.add_grid(&ring, false);
    }
    // Cartesian grid outside the square, skipping the cells inside it.
    let axis = |half: f64| -> Vec<f64> {
        let out = graded(half - a, h_sq, lay.h_max);
        let mut v: Vec<f64> = out.iter().rev().map(|x| -(a + x)).collect();
        v.extend(t[1..n].iter().map(|ti| a * ti));
        v.extend(out.iter().map(|x| a + x));
        v
    };
    let (xs, ys) = (axis(lay.half_x), axis(lay.half_y));
    let inside = |v: f64| v > -a * (1.0 - 1e-12) && v < a * (1.0 - 1e-12);
    for i in 0..xs.len() - 1 {
        for j in 0..ys.len() - 1 {
            let (xm, ym) = (0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1]));
            if inside(xm) && inside(ym) {
                continue;
            }
            let cell = vec![
                vec![[xs[i], ys[j]], [xs[i], ys[j + 1]]],
                vec![[xs[i + 1], ys[j]], [xs[i + 1], ys[j + 1]]],
            ];
            sec.add_grid(&cell, false);
        }
    }
    sec.welded()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn area(sec: &Section, disc: bool) -> f64 {
        (0..sec.quads.len())
            .filter(|&q| sec.in_disc[q] == disc)
            .map(|q| signed_area(&sec.nodes, sec.quads[q]))
            .sum()
    }

    #[test]
    fn mesh_section_areas_and_orientation() {
        let lay = SubstrateLayout {
            radius: 1.5,
            n_core: 8,
            n_ring: 2,
            first_ring: 0.3,
            square_half: 3.0,
            half_x: 7.5,
            half_y: 6.0,
            h_max: 1.0,
        };
        let sec = substrate_section(&lay);
        assert!(sec.quads.iter().all(|&q| signed_area(&sec.nodes, q) > 0.0));
        // Total area is exact (straight outer edges); 1e-9 covers rounding.
        let total = area(&sec, true) + area(&sec, false);
        assert!((total - 15.0 * 12.0).abs() < 1e-9, "total {total}");
        // Disc: 32-gon inscribed in the circle, area (N/2) R^2 sin(2 pi/N).
        let n = 32.0;
        let poly = 0.5 * n * 1.5f64.powi(2) * (2.0 * std::f64::consts::PI / n).sin();
        assert!((area(&sec, true) - poly).abs() < 1e-9);
        let disc = disc_section(1.5, 8, 2);
        assert_eq!(disc.nodes.len(), 81 + 4 * 8 * 2);
        assert_eq!(disc.quads.len(), 64 + 4 * 8 * 2);
    }
}
