//! Contact search that follows large sliding.
//!
//! The master facets are bucketed into a uniform grid (a spatial hash) of
//! cubic cells of edge h (the largest facet diagonal, mm) in CURRENT
//! coordinates; each facet is entered into every cell that its bounding box,
//! inflated by the search distance d = `distance_factor` * h, overlaps. The
//! grid is rebuilt on every call (O(number of facets)), so a slave point is
//! found wherever it has slid to. A query looks only at the cell that holds
//! the point.
//!
//! Among the candidate facets of that cell, a projection is valid when the
//! Newton iteration converged, (xi, eta) lies within `edge_tolerance` outside
//! [-1, 1]^2 (so a point on a facet edge belongs to both neighbours), the
//! distance to the facet is at most d, and the facet does not face the same
//! way as the slave surface (n_s . n_m <= `max_normal_alignment`). The best
//! valid facet is the one with the smallest |g_N| among the facets that FACE
//! the point (n_s . n_m <= `facing_alignment`, opposed within 60 degrees),
//! and among all valid facets only when none faces it; near-ties (1e-12
//! relative) go to the projection that lies less outside its facet, then to
//! the lower index.
//!
//! Why facing first: a slave point that has pressed into a convex rim of the
//! master (the pillar's tip rim: lateral and tip faces of one surface) lies
//! near both faces of the rim. The face at right angles to the point's own
//! surface is often the nearer one, but its normal would push the point along
//! the rim's other face instead of away from the surface it presses: a
//! spurious force across the contact (at the pillars' tip rims, a tenth of
//! the SPP run's normal force that did not go away with the mesh). The face
//! that faces the point is the contact. A point with no facing candidate
//! keeps the nearest valid facet: a rim of the SLAVE pressed into a flat
//! master (the tip face's points against the other pillar's lateral face)
//! is pushed along the flat's normal, which is right.
//!
//! A candidate is projected only if the point lies within its reach: a
//! point of a bilinear facet at (xi, eta) with |xi|, |eta| <= 1 + t lies
//! within (1 + t)^2 r of the nodes' centroid (r the largest node distance
//! from it; sum |N_a| = max(1, |xi|) max(1, |eta|)), so a point farther than
//! that plus d has no valid projection on it. Skipping it changes nothing.

use std::collections::HashMap;

use super::dual::{dot, norm, sub};
use super::projection::{project_on_facet, FacetProjection};
use super::surface::{facet_size, ContactSurface};

/// Settings of the contact search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SearchParams {
    /// Search distance as a multiple of the largest master facet size.
    pub distance_factor: f64,
    /// Accepted excess of |xi|, |eta| over 1 (natural coordinates).
    pub edge_tolerance: f64,
    /// Reject master facets with n_s . n_m above this (same-facing).
    pub max_normal_alignment: f64,
    /// Master facets with n_s . n_m at or below this face the slave point
    /// and are preferred to nearer facets that do not (see the module docs).
    pub facing_alignment: f64,
    /// Reject master facets behind which the point lies deeper than this
    /// fraction of the search distance (a facet size): penalty contact
    /// leaves penetrations of about 1e-2 of it, so a deeper one is a point
    /// that crossed a convex rim edge-first, where the nearest facet it
    /// still projects onto would push it out the far side.
    pub max_depth: f64,
}

impl Default for SearchParams {
    fn default() -> Self {
        Self {
            distance_factor: 1.0,
            edge_tolerance: 0.05,
            max_normal_alignment: 0.3,
            // cos 120 degrees: opposed within 60, the segments' facing rule;
            // well clear of the faceting angle (20 degrees at 18 facets
            // around) and of the relative rotation across a contact.
            facing_alignment: -0.5,
            max_depth: 0.25,
        }
    }
}

/// Master facets bucketed by a uniform grid in current coordinates.
#[derive(Clone, Debug)]
pub struct MasterGrid {
    cell: f64,
    search_distance: f64,
    buckets: HashMap<[i64; 3], Vec<u32>>,
    /// Per facet: nodes' centroid and the squared distance from it beyond
    /// which no point has a valid projection on the facet.
    reach: Vec<([f64; 3], f64)>,
}

impl MasterGrid {
    /// Bucket the facets of `master` at current positions `x`.
    pub fn build(master: &ContactSurface, x: &[[f64; 3]], params: &SearchParams) -> Self {
        let h = (0..master.n_facets())
            .map(|f| facet_size(&master.facet_coords(f, x)))
            .fold(0.0_f64, f64::max)
            .max(f64::MIN_POSITIVE);
        let d = params.distance_factor * h;
        let cell = h.max(d);
        let mut buckets: HashMap<[i64; 3], Vec<u32>> = HashMap::new();
        let mut reach = Vec::with_capacity(master.n_facets());
        let stretch = (1.0 + params.edge_tolerance).powi(2);
        for f in 0..master.n_facets() {
            let xf = master.facet_coords(f, x);
            let c = [0, 1, 2].map(|i| 0.25 * (xf[0][i] + xf[1][i] + xf[2][i] + xf[3][i]));
            let r = xf.iter().map(|p| norm(sub(*p, c))).fold(0.0, f64::max);
            // A relative 1e-9 above the bound covers its round-off.
            let limit = (stretch * r + d) * (1.0 + 1e-9);
            reach.push((c, limit * limit));
            let mut lo = [f64::INFINITY; 3];
            let mut hi = [f64::NEG_INFINITY; 3];
            for p in &xf {
                for i in 0..3 {
                    lo[i] = lo[i].min(p[i] - d);
                    hi[i] = hi[i].max(p[i] + d);
                }
            }
            let (a, b) = (key(lo, cell), key(hi, cell));
            for i in a[0]..=b[0] {
                for j in a[1]..=b[1] {
                    for k in a[2]..=b[2] {
                        buckets.entry([i, j, k]).or_default().push(f as u32);
                    }
                }
            }
        }
        Self {
            cell,
            search_distance: d,
            buckets,
            reach,
        }
    }

    /// The search distance d (mm).
    pub fn search_distance(&self) -> f64 {
        self.search_distance
    }

    /// The best master facet for the slave point `p` (with slave outward
    /// normal `slave_normal`), or `None` if no facet is within reach.
    pub fn closest(
        &self,
        master: &ContactSurface,
        x: &[[f64; 3]],
        p: [f64; 3],
        slave_normal: [f64; 3],
        params: &SearchParams,
    ) -> Option<(usize, FacetProjection)> {
        let cands = self.buckets.get(&key(p, self.cell))?;
        // The best facing candidate and the best of the others.
        let mut best: [Option<(usize, FacetProjection)>; 2] = [None, None];
        for &f in cands {
            let f = f as usize;
            let (c, limit2) = self.reach[f];
            let to_c = sub(p, c);
            if dot(to_c, to_c) > limit2 {
                continue;
            }
            let pr = project_on_facet(&master.facet_coords(f, x), p, None);
            let alignment = dot(slave_normal, pr.normal);
            let valid = pr.converged
                && pr.outside <= params.edge_tolerance
                && norm(sub(p, pr.point)) <= self.search_distance
                && pr.gap >= -params.max_depth * self.search_distance
                && alignment <= params.max_normal_alignment;
            if !valid {
                continue;
            }
            let tier = &mut best[usize::from(alignment > params.facing_alignment)];
            *tier = match *tier {
                None => Some((f, pr)),
                Some((bf, bp)) => {
                    let tie = 1e-12 * self.cell;
                    let better = pr.gap.abs() < bp.gap.abs() - tie
                        || (pr.gap.abs() <= bp.gap.abs() + tie
                            && (pr.outside < bp.outside || (pr.outside == bp.outside && f < bf)));
                    Some(if better { (f, pr) } else { (bf, bp) })
                }
            };
        }
        best[0].or(best[1])
    }
}

fn key(p: [f64; 3], cell: f64) -> [i64; 3] {
    p.map(|c| (c / cell).floor() as i64)
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A faceted cylinder of radius `r` about the z axis, `nt` facets around
    /// and `nz` along z in [0, height], outward normals. Facet (i, j) has
    /// index j * nt + i.
    pub(crate) fn cylinder(
        r: f64,
        height: f64,
        nt: usize,
        nz: usize,
    ) -> (ContactSurface, Vec<[f64; 3]>) {
        let mut x = Vec::new();
        for j in 0..=nz {
            for i in 0..nt {
                let t = 2.0 * PI * i as f64 / nt as f64;
                x.push([r * t.cos(), r * t.sin(), height * j as f64 / nz as f64]);
            }
        }
        let n = |i: usize, j: usize| j * nt + i % nt;
        let mut faces = Vec::new();
        for j in 0..nz {
            for i in 0..nt {
                faces.push([n(i, j), n(i + 1, j), n(i + 1, j + 1), n(i, j + 1)]);
            }
        }
        (ContactSurface { faces }, x)
    }

    // A point slides inside a 32 x 10 faceted cylinder over 0.9 turns and
    // most of its height (290 facets crossed in angle and height). The found
    // facet must be the one whose angular sector and z slab hold the point
    // (either neighbour within 1e-9 of a boundary), and its gap must equal
    // the analytic distance to the chord plane to 1e-12 (rounding).
    #[test]
    fn search_follows_a_point_sliding_across_a_cylinder() {
        let (r, height, nt, nz) = (1.5, 3.0, 32, 10);
        let (master, x) = cylinder(r, height, nt, nz);
        let params = SearchParams::default();
        let grid = MasterGrid::build(&master, &x, &params);
        let dt = 2.0 * PI / nt as f64;
        let dz = height / nz as f64;
        let rp = 1.49;
        let mut seen = std::collections::BTreeSet::new();
        for s in 0..2000 {
            let t = 0.01 + 0.9 * 2.0 * PI * s as f64 / 2000.0;
            let z = 0.05 + 2.9 * s as f64 / 2000.0;
            let p = [rp * t.cos(), rp * t.sin(), z];
            let n_s = [-t.cos(), -t.sin(), 0.0];
            let (f, pr) = grid.closest(&master, &x, p, n_s, &params).expect("a facet");
            let (i, j) = (f % nt, f / nt);
            let (ti, zj) = ((t / dt).floor() as usize, (z / dz).floor() as usize);
            let near_t = ((t / dt) - (t / dt).round()).abs() < 1e-9;
            let near_z = ((z / dz) - (z / dz).round()).abs() < 1e-9;
            assert!(i == ti || near_t, "step {s}: facet i {i}, expected {ti}");
            assert!(j == zj || near_z, "step {s}: facet j {j}, expected {zj}");
            let mid = (i as f64 + 0.5) * dt;
            let g = r * (0.5 * dt).cos() - rp * (t - mid).cos();
            assert!(
                (pr.gap + g).abs() < 1e-12,
                "step {s}: gap {} vs {}",
                pr.gap,
                -g
            );
            seen.insert(f);
        }
        assert!(seen.len() > 30, "crossed {} facets", seen.len());
    }

    // The reach filter only skips facets without a valid projection: on a
    // randomly perturbed cylinder, 4000 points in a shell around it find the
    // same facet and projection with and without it, and it does skip
    // candidates (else it saves nothing).
    #[test]
    fn the_reach_filter_changes_no_search_result() {
        use rand::{Rng, SeedableRng};
        let (master, mut x) = cylinder(1.5, 3.0, 16, 6);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        for p in &mut x {
            p.iter_mut()
                .for_each(|v| *v += 0.1 * (rng.random::<f64>() - 0.5));
        }
        let params = SearchParams::default();
        let grid = MasterGrid::build(&master, &x, &params);
        let mut open = grid.clone();
        open.reach.iter_mut().for_each(|r| r.1 = f64::INFINITY);
        let (mut found, mut skipped) = (0, 0);
        for _ in 0..4000 {
            let t = 2.0 * PI * rng.random::<f64>();
            let rp = 1.5 + 1.8 * (rng.random::<f64>() - 0.5);
            let p = [rp * t.cos(), rp * t.sin(), 3.4 * rng.random::<f64>() - 0.2];
            let n_s = [-t.cos(), -t.sin(), 0.0];
            let hit = grid.closest(&master, &x, p, n_s, &params);
            assert_eq!(hit, open.closest(&master, &x, p, n_s, &params), "at {p:?}");
            found += usize::from(hit.is_some());
            for &f in grid.buckets.get(&key(p, grid.cell)).into_iter().flatten() {
                let (c, limit2) = grid.reach[f as usize];
                skipped += usize::from(dot(sub(p, c), sub(p, c)) > limit2);
            }
        }
        assert!(found > 1000, "{found} points found a facet");
        assert!(skipped > 1000, "{skipped} candidates skipped");
    }

    // Points far from the surface, or on its back side, find nothing.
    #[test]
    fn search_ignores_far_and_same_facing_points() {
        let (master, x) = cylinder(1.5, 3.0, 32, 10);
        let params = SearchParams::default();
        let grid = MasterGrid::build(&master, &x, &params);
        assert!(grid
            .closest(&master, &x, [0.0, 0.0, 1.5], [-1.0, 0.0, 0.0], &params)
            .is_none());
        assert!(grid
            .closest(&master, &x, [1.49, 0.0, 1.5], [1.0, 0.0, 0.0], &params)
            .is_none());
        assert!(grid
            .closest(&master, &x, [1.49, 0.0, 1.5], [-1.0, 0.0, 0.0], &params)
            .is_some());
    }

    // Inside a convex rim (the corner of a box's top face and its side
    // wall), a point of a surface that presses the side wall takes the wall
    // even where the top face is nearer; with no facing candidate it takes
    // the nearest valid one.
    #[test]
    fn search_prefers_the_facet_that_faces_the_point_at_a_rim() {
        // Top face z = 1 (normal +z) and side wall x = 1 (normal +x) of a
        // box, two facets each; the point is 0.01 below the top, 0.03
        // inside the wall.
        let x = vec![
            [0.0, -1.0, 1.0],
            [1.0, -1.0, 1.0],
            [1.0, 1.0, 1.0],
            [0.0, 1.0, 1.0],
            [1.0, -1.0, 0.0],
            [1.0, 1.0, 0.0],
        ];
        let master = ContactSurface {
            faces: vec![[0, 1, 2, 3], [4, 5, 2, 1]],
        };
        let params = SearchParams::default();
        let grid = MasterGrid::build(&master, &x, &params);
        let p = [0.97, 0.0, 0.99];
        let (f, pr) = grid
            .closest(&master, &x, p, [-1.0, 0.0, 0.0], &params)
            .unwrap();
        assert_eq!(f, 1, "the wall, not the nearer top face");
        assert!((pr.gap + 0.03).abs() < 1e-12, "{}", pr.gap);
        let (f, pr) = grid
            .closest(&master, &x, p, [0.0, 0.0, -1.0], &params)
            .unwrap();
        assert_eq!(f, 0, "a point pressing the top face takes the top face");
        assert!((pr.gap + 0.01).abs() < 1e-12, "{}", pr.gap);
        // A point of a slave rim (a tip face, normal -z) pressed into the
        // wall, too deep below the top face for it: the wall is its only
        // valid facet, perpendicular as it is, and it keeps it.
        let (f, pr) = grid
            .closest(&master, &x, [0.97, 0.0, 0.2], [0.0, 0.0, -1.0], &params)
            .unwrap();
        assert_eq!(f, 1);
        assert!((pr.gap + 0.03).abs() < 1e-12, "{}", pr.gap);
    }
}
