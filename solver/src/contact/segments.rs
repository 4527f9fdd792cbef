//! Segment-to-segment distribution of the contact tractions.
//!
//! With Gauss points alone, the master nodal forces of a slave point are
//! w N_b(xi_m) t at the point's projection, a one-point sample of the
//! integral of the master shape functions over the area the point stands
//! for. Where a slave facet straddles master edges that sample is wrong
//! (the master shape functions have kinks there) and the soft bodies take
//! up the inconsistency as a non-uniform pressure: the contact patch test
//! fails on non-matching meshes (24% with 2 x 2 points).
//!
//! Here every Gauss point of a slave facet keeps its traction t_g (its gap,
//! its friction history and return map, exactly as with Gauss points, so
//! the number of gap constraints is unchanged) but stands for its CELL, the
//! sub-rectangle of the slave facet's natural coordinates of the size of its
//! Gauss weight, and its force is spread over that cell exactly: the cell is
//! cut into SEGMENTS, one per master facet it overlaps, and on each segment
//!
//!   r_a^s = -w_pair t_g  integral N_a^s dA,   r_b^m = +w_pair t_g  integral N_b^m dA,
//!
//! (dA the current slave area element). The traction is piecewise constant
//! per cell and integrated against both sides' shape functions, so a
//! uniform traction gives the consistent nodal forces on both sides and the
//! patch test passes; slave and master forces balance exactly (partition of
//! unity on the same rule points), and CS = mu CN in full slip holds as
//! with Gauss points. The point's weight (its outputs, the resultants) is
//! w_pair * fade * the covered part of its cell's area.
//!
//! Construction, in the slave facet's natural coordinates (xi, eta): the
//! four nodes of a candidate master facet are mapped onto the slave facet
//! (closest point of its bilinear surface, not clamped); the image
//! quadrilateral is clipped against the cell (Sutherland-Hodgman); the clip
//! polygon is split into a fan of triangles, each with the symmetric
//! 3-point rule (exact for quadratics: on flat parallelogram facets it
//! integrates N_a^s and N_b^m exactly). Adjacent master facets share nodes,
//! so their images share edges and the segments tile the cell without gaps
//! or overlaps. All of it is computed in dual numbers over the 24 unknowns
//! of the slave facet and the segment's master facet, and combined with the
//! traction's derivatives over the slave facet and the point's own master
//! facet, so a contribution couples up to 12 nodes and its tangent is the
//! exact derivative, moving cut included.
//!
//! Measured (solver/tests/verification, coarse meshes): the non-matching
//! patch test passes to rounding (pressure deviation 4e-15 against 24%
//! with Gauss points); Hertz (crossed cylinders, one point per facet) a
//! -3.2% (Gauss points -2.9%) with the peak pressure within 1.4% of Hertz
//! (Gauss points +3.8%); Mindlin stick radius -8.1%; the pair tangent
//! matches central differences to 2e-9 (the cut is differentiated too).
//! The SPP coarse run gives B = 0.6019 N at u = 6.65 mm (Gauss points
//! 0.6021 N), 141 increments, about the same time.
//!
//! Used by the SPP run for the pillar-against-pillar pairs (B 0.6019 N
//! against 0.6021 N with Gauss points; solver/tests/spp unchanged otherwise);
//! not the default of [`super::ContactPair`], and not used for the
//! tip-substrate pairs, because of its limit: the overlap area of a cell
//! and a master facet is not differentiable where their edges are parallel
//! and coincide (matched node lines), so the residual has kinks there.
//! Where those are everywhere at the solution itself, as for the pillar
//! tips resting on nodally matched substrate faces at l_z = 1, Newton
//! stagnates at 1e-8 N and the driver cannot leave u = 0; and sliding over
//! parallel node lines makes the Coulomb block's tangential reaction swing
//! by up to 2.05% of mu N at mu = 0.6 (1.55% with Gauss points; the issue's
//! bound is 2%), although CS/CN = mu holds to 4e-5. A mortar treatment with nodal
//! (weighted) gaps, or smoothing the clip, would remove the kinks.
//!
//! Which slave facets are cut: a facet whose assigned Gauss points all
//! face their master facets (n_s . n_m <= [`FACING`]), against the candidate
//! master facets that face it too (the 1-ring of its assigned facets). A
//! facet at a rim or edge, where master facets turn away, keeps the plain
//! Gauss-point treatment, whose single best facet per point does not double
//! count the two sides of the edge. So does a facet with a candidate whose
//! segments are not consistent ([`CONSISTENT_OUTSIDE`]): a master facet
//! across the other body's rim, still within 60 degrees of facing but far
//! off, whose node images reach into a cell although the cell's points do
//! not project onto it. Cut against it, the traction went to a facet 0.3 mm
//! away and the tangent was not the residual's derivative (the projection
//! clamped three facets out); in the sweep the l_x 1, H_c 0.8 run stalled
//! there in the snap (`segments_rim_tests.rs`).

use rayon::prelude::*;

use super::dual::{dot, sub, vals, Real, V3};
use super::kernel::{nodes_as_unknowns, traction_at, KernelInput, NDOF};
use super::law::InterfaceLaw;
use super::projection::{project_on_facet, refine_dual, FacetProjection};
use super::surface::{
    facet_normal, facet_point, facet_shape, facet_tangents, gauss_legendre, ContactSurface,
};
use super::{ContactPair, PointContribution, MAX_NDOF};

/// Largest n_s . n_m (cosine between the slave and master outward normals)
/// of a facet pair treated by segments: within 60 degrees of facing.
pub const FACING: f64 = -0.5;

/// Area (on the natural coordinates) below which a polygon or triangle is
/// dropped.
const TINY: f64 = 1e-12;

/// For every slave facet, the master facets it is cut against (sorted);
/// empty for a facet left to Gauss points. Built from the Gauss-point
/// assignment `assignment` (indexed like the slave points of `pair`).
pub fn plan(
    pair: &ContactPair,
    x: &[[f64; 3]],
    assignment: &[Option<(usize, FacetProjection)>],
    out: &mut Vec<Vec<u32>>,
) {
    let nf = pair.slave.n_facets();
    out.clear();
    out.resize(nf, Vec::new());
    if nf == 0 {
        return;
    }
    let per = pair.gauss_order * pair.gauss_order;
    // Master facets by node, for the 1-ring.
    let mut by_node: Vec<Vec<u32>> = vec![Vec::new(); x.len()];
    for (f, face) in pair.master.faces.iter().enumerate() {
        for &a in face {
            by_node[a].push(f as u32);
        }
    }
    let center_normal =
        |s: &ContactSurface, f: usize| facet_normal(&s.facet_coords(f, x), 0.0, 0.0).0;
    out.par_iter_mut().enumerate().for_each(|(fs, cands)| {
        let assigned: Vec<usize> = assignment[fs * per..(fs + 1) * per]
            .iter()
            .flatten()
            .map(|(f, _)| *f)
            .collect();
        if assigned.is_empty() {
            return;
        }
        let n_s = center_normal(&pair.slave, fs);
        if assigned
            .iter()
            .any(|&fm| dot(n_s, center_normal(&pair.master, fm)) > FACING)
        {
            return;
        }
        for &fm in &assigned {
            for &a in &pair.master.faces[fm] {
                cands.extend_from_slice(&by_node[a]);
            }
        }
        cands.sort_unstable();
        cands.dedup();
        cands.retain(|&fm| dot(n_s, center_normal(&pair.master, fm as usize)) <= FACING);
        let xs = pair.slave.facet_coords(fs, x);
        if !cands.iter().all(|&fm| {
            consistent(
                &xs,
                &pair.master.facet_coords(fm as usize, x),
                pair.gauss_order,
            )
        }) {
            cands.clear();
        }
    });
}

/// The cell of integration point `q` (within its facet) of an n x n rule:
/// lower and upper corners in natural coordinates. The cells tile
/// [-1, 1]^2 and each has the area of its Gauss weight.
pub fn cell(order: usize, q: usize) -> ([f64; 2], [f64; 2]) {
    let (_, w) = gauss_legendre(order);
    let bounds = |i: usize| {
        let lo = -1.0 + w[..i].iter().sum::<f64>();
        (lo, lo + w[i])
    };
    let (a, b) = (bounds(q % order), bounds(q / order));
    ([a.0, b.0], [a.1, b.1])
}

/// The image of master facet `xm` on slave facet `xs` (natural coordinates
/// of the slave facet's closest points to the master nodes), `None` if a
/// node has no image.
fn image<T: Real>(xs: &[V3<T>; 4], xm: &[V3<T>; 4]) -> Option<Vec<[T; 2]>> {
    let xs0 = xs.map(vals);
    let mut image = Vec::with_capacity(4);
    for p in xm {
        let xi = inverse_map(&xs0, vals(*p))?;
        image.push(refine_dual(xs, *p, xi));
    }
    Some(image)
}

/// The rule points of the part of the cell `(lo, hi)` covered by `image`
/// (a master facet's image on the slave facet): slave natural coordinates
/// and the natural area (counter-clockwise) of the triangle each belongs
/// to, three points of weight a third per triangle of the clip polygon's
/// fan; `None` if they do not overlap.
fn rule_points<T: Real>(image: &[[T; 2]], lo: [f64; 2], hi: [f64; 2]) -> Option<Vec<([T; 2], T)>> {
    let poly = clip_to_rect(image, lo, hi);
    let area = signed_area(&poly).val();
    if poly.len() < 3 || area.abs() < TINY {
        return None;
    }
    let mut points = Vec::with_capacity(3 * (poly.len() - 2));
    for k in 1..poly.len() - 1 {
        let tri = [poly[0], poly[k], poly[k + 1]];
        // Counter-clockwise area (the image of a facing master facet is
        // usually clockwise).
        let a = signed_area(&tri) * area.signum();
        if a.val().abs() < TINY {
            continue;
        }
        for b in TRIANGLE_RULE {
            let xi =
                std::array::from_fn(|i| tri[0][i] * b[0] + tri[1][i] * b[1] + tri[2][i] * b[2]);
            points.push((xi, a));
        }
    }
    Some(points)
}

/// Integrals over the part of the cell `(lo, hi)` covered by the image of
/// the master facet: (integral N_a^s dA, integral N_b^m dA) for the four
/// slave and the four master nodes; `None` if they do not overlap. `image`
/// is the master facet's image on the slave facet.
fn cell_integrals<T: Real>(
    xs: &[V3<T>; 4],
    xm: &[V3<T>; 4],
    image: &[[T; 2]],
    lo: [f64; 2],
    hi: [f64; 2],
) -> Option<([T; 4], [T; 4])> {
    let points = rule_points(image, lo, hi)?;
    let xm0 = xm.map(vals);
    let zero = T::cst(0.0);
    let (mut is, mut im) = ([zero; 4], [zero; 4]);
    for (xi, a) in points {
        let x_s = facet_point(xs, xi[0], xi[1]);
        let (_, jac) = facet_normal(xs, xi[0], xi[1]);
        let pr = project_on_facet(&xm0, vals(x_s), None);
        let xim = refine_dual(xm, x_s, pr.xi);
        let w = a * jac * (1.0 / 3.0);
        let (ns, nm) = (facet_shape(xi[0], xi[1]), facet_shape(xim[0], xim[1]));
        for c in 0..4 {
            is[c] = is[c] + ns[c] * w;
            im[c] = im[c] + nm[c] * w;
        }
    }
    Some((is, im))
}

/// How far (natural coordinates) a segment's rule point may project off
/// the segment's master facet: the images of the master nodes on the slave
/// facet and the projections of slave points on the master facet are each
/// other's inverse only for close, nearly parallel facets.
pub const CONSISTENT_OUTSIDE: f64 = 0.25;

/// Whether every segment of slave facet `xs` against master facet `xm`
/// (over all cells of an `order` x `order` rule) is consistent: each rule
/// point projects onto `xm` (converged, within [`CONSISTENT_OUTSIDE`]).
/// Where it is not (a master facet turned away across a rim, whose nodes'
/// images still reach into the cell), the segment would spread the
/// traction onto a facet the cell does not face, and the Newton step of
/// the projection would not have converged, so its derivative (the
/// tangent) would not be that of the residual.
fn consistent(xs: &[[f64; 3]; 4], xm: &[[f64; 3]; 4], order: usize) -> bool {
    let Some(im) = image(xs, xm) else {
        return true;
    };
    (0..order * order).all(|q| {
        let (lo, hi) = cell(order, q);
        rule_points(&im, lo, hi).is_none_or(|points| {
            points.iter().all(|(xi, _)| {
                let pr = project_on_facet(xm, facet_point(xs, xi[0], xi[1]), None);
                pr.converged && pr.outside <= CONSISTENT_OUTSIDE
            })
        })
    })
}

/// The contributions of the Gauss point of `input` (integration point `q` of
/// its slave facet, pair weight `pair_weight`) spread over its cell, cut by
/// the master facets `cands`; `nodes` are the global nodes of its slave
/// facet and own master facet, `faces` maps a candidate to its nodes.
/// Returns the point's output (weight = covered area) and appends one
/// contribution per overlapped master facet.
#[allow(clippy::too_many_arguments)]
pub fn gauss_point_contributions(
    pair: &ContactPair,
    x: &[[f64; 3]],
    input: &KernelInput,
    q: usize,
    nodes: [usize; 8],
    cands: &[u32],
    law: &InterfaceLaw,
    out: &mut Vec<PointContribution>,
) -> super::kernel::PointOutput {
    let pt = traction_at(input, law);
    let mut output = pt.output;
    let (lo, hi) = cell(pair.gauss_order, q);
    let tau = pt.traction.map(|t| t * pt.fade);
    let pw = pair.weight;
    let mut covered = 0.0;
    let xs0 = input.slave_nodes;
    let first = out.len();
    for &fm in cands {
        let fm = fm as usize;
        let xm0 = pair.master.facet_coords(fm, x);
        // Cheap rejection in f64 first.
        let Some(im0) = image(&xs0, &xm0) else {
            continue;
        };
        if cell_integrals(&xs0, &xm0, &im0, lo, hi).is_none() {
            continue;
        }
        let seg_input = KernelInput {
            master_nodes: xm0,
            ..*input
        };
        let (xs, xm) = nodes_as_unknowns(&seg_input);
        let Some(im) = image(&xs, &xm) else { continue };
        let Some((is, imm)) = cell_integrals(&xs, &xm, &im, lo, hi) else {
            continue;
        };
        covered += is.iter().map(|v| v.v).sum::<f64>();
        let m = pair.master.faces[fm];
        let mut c = PointContribution {
            nodes: [
                nodes[0], nodes[1], nodes[2], nodes[3], nodes[4], nodes[5], nodes[6], nodes[7],
                m[0], m[1], m[2], m[3],
            ],
            n_nodes: 12,
            ..PointContribution::default()
        };
        // Rows: slave nodes (sign -, slave integrals) and the segment's
        // master nodes (sign +, master integrals). Columns: slave facet
        // (0..12, through both factors), own master facet (12..24, through
        // the traction), segment master facet (24..36, through the
        // integrals).
        for (row0, ints, sign) in [(0, &is, -pw), (24, &imm, pw)] {
            for a in 0..4 {
                for i in 0..3 {
                    let k = row0 + 3 * a + i;
                    let (f, t) = (ints[a], tau[i]);
                    c.residual[k] = sign * f.v * t.v;
                    let row = &mut c.tangent[k * MAX_NDOF..(k + 1) * MAX_NDOF];
                    for j in 0..12 {
                        row[j] = sign * (f.d[j] * t.v + f.v * t.d[j]);
                    }
                    for j in 12..NDOF {
                        row[j] = sign * f.v * t.d[j];
                        row[j + 12] = sign * f.d[j] * t.v;
                    }
                }
            }
        }
        c.fold_repeated_facet();
        out.push(c);
    }
    output.weight = pw * pt.fade.v * covered;
    for c in &mut out[first..] {
        c.output = output;
    }
    output
}

/// Barycentric coordinates of the symmetric 3-point triangle rule (degree 2,
/// equal weights 1/3 of the area).
const TRIANGLE_RULE: [[f64; 3]; 3] = [
    [2.0 / 3.0, 1.0 / 6.0, 1.0 / 6.0],
    [1.0 / 6.0, 2.0 / 3.0, 1.0 / 6.0],
    [1.0 / 6.0, 1.0 / 6.0, 2.0 / 3.0],
];

/// Natural coordinates of the closest point to `p` on the bilinear surface
/// of the facet `xs`, extended beyond [-1, 1]^2 (no clamping), by
/// Gauss-Newton from the centre. `None` if the facet is degenerate.
pub fn inverse_map(xs: &[[f64; 3]; 4], p: [f64; 3]) -> Option<[f64; 2]> {
    let step = |xi: [f64; 2]| -> Option<[f64; 2]> {
        let (a1, a2) = facet_tangents(xs, xi[0], xi[1]);
        let d = sub(p, facet_point(xs, xi[0], xi[1]));
        let (g11, g12, g22) = (dot(a1, a1), dot(a1, a2), dot(a2, a2));
        let det = g11 * g22 - g12 * g12;
        if det.is_nan() || det <= 1e-14 * g11 * g22 {
            return None;
        }
        let (r1, r2) = (dot(d, a1), dot(d, a2));
        Some([(g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det])
    };
    let mut xi = [0.0, 0.0];
    for _ in 0..30 {
        let d = step(xi)?;
        xi = [xi[0] + d[0], xi[1] + d[1]];
        if d[0].abs().max(d[1].abs()) < 1e-14 * (1.0 + xi[0].abs().max(xi[1].abs())) {
            break;
        }
    }
    xi.iter().all(|v| v.is_finite()).then_some(xi)
}

fn cross2<T: Real>(a: [T; 2], b: [T; 2]) -> T {
    a[0] * b[1] - a[1] * b[0]
}

/// Signed area of a polygon (positive counter-clockwise).
pub fn signed_area<T: Real>(poly: &[[T; 2]]) -> T {
    let n = poly.len();
    let mut a = T::cst(0.0);
    for i in 0..n {
        a = a + cross2(poly[i], poly[(i + 1) % n]);
    }
    a * 0.5
}

/// Sutherland-Hodgman clip of a polygon against the rectangle [lo, hi].
pub fn clip_to_rect<T: Real>(poly: &[[T; 2]], lo: [f64; 2], hi: [f64; 2]) -> Vec<[T; 2]> {
    let mut cur: Vec<[T; 2]> = poly.to_vec();
    // Half-planes s * x[axis] <= c.
    for (axis, s, c) in [
        (0, 1.0, hi[0]),
        (0, -1.0, -lo[0]),
        (1, 1.0, hi[1]),
        (1, -1.0, -lo[1]),
    ] {
        if cur.is_empty() {
            break;
        }
        let inside = |v: &[T; 2]| s * v[axis].val() <= c;
        let mut next = Vec::with_capacity(cur.len() + 2);
        for i in 0..cur.len() {
            let (a, b) = (cur[i], cur[(i + 1) % cur.len()]);
            let (ia, ib) = (inside(&a), inside(&b));
            if ia {
                next.push(a);
            }
            if ia != ib {
                let t = (T::cst(c) - a[axis] * s) / ((b[axis] - a[axis]) * s);
                next.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1])]);
            }
        }
        cur = next;
    }
    cur
}

#[cfg(test)]
mod tests {
    use super::*;

    // A square clipped by a square shifted by (0.5, 0.25): the overlap is
    // 1.5 x 1.75; a polygon inside is unchanged; one outside vanishes.
    #[test]
    fn clipping_a_polygon_to_the_square() {
        let sq = |c: [f64; 2]| {
            [
                [c[0] - 1.0, c[1] - 1.0],
                [c[0] + 1.0, c[1] - 1.0],
                [c[0] + 1.0, c[1] + 1.0],
                [c[0] - 1.0, c[1] + 1.0],
            ]
        };
        let p = clip_to_rect(&sq([0.5, 0.25]), [-1.0, -1.0], [1.0, 1.0]);
        assert!((signed_area(&p) - 1.5 * 1.75).abs() < 1e-14);
        let inner = [[-0.5, -0.5], [0.5, -0.4], [0.3, 0.6], [-0.2, 0.5]];
        let q = clip_to_rect(&inner, [-1.0, -1.0], [1.0, 1.0]);
        assert!((signed_area(&q) - signed_area(&inner)).abs() < 1e-15);
        assert!(
            clip_to_rect(&sq([2.5, 0.0]), [-1.0, -1.0], [1.0, 1.0]).len() < 3
                || signed_area(&clip_to_rect(&sq([2.5, 0.0]), [-1.0, -1.0], [1.0, 1.0])).abs()
                    < 1e-15
        );
        // Clockwise input keeps its (negative) orientation.
        let mut cw = sq([0.5, 0.25]);
        cw.reverse();
        assert!(
            (signed_area(&clip_to_rect(&cw, [-1.0, -1.0], [1.0, 1.0])) + 1.5 * 1.75).abs() < 1e-14
        );
        // A cell of the 2 x 2 rule: [0, 1] x [-1, 0].
        let c = clip_to_rect(&sq([0.5, 0.25]), [0.0, -1.0], [1.0, 0.0]);
        assert!((signed_area(&c) - 0.75).abs() < 1e-14);
    }

    // The cells of every rule tile [-1, 1]^2 with the Gauss weights.
    #[test]
    fn cells_tile_the_facet_with_the_gauss_weights() {
        for order in 1..=4 {
            let (_, w) = gauss_legendre(order);
            let mut total = 0.0;
            for q in 0..order * order {
                let (lo, hi) = cell(order, q);
                let a = (hi[0] - lo[0]) * (hi[1] - lo[1]);
                assert!((a - w[q % order] * w[q / order]).abs() < 1e-14);
                total += a;
            }
            assert!((total - 4.0).abs() < 1e-13);
        }
    }

    // The inverse map recovers natural coordinates inside and far outside a
    // warped facet, for points on its bilinear surface.
    #[test]
    fn inverse_map_recovers_natural_coordinates() {
        let xs = [
            [0.0, 0.0, 0.0],
            [1.0, 0.1, 0.05],
            [1.2, 0.9, -0.04],
            [-0.1, 1.0, 0.03],
        ];
        for xi in [[0.3, -0.7], [-0.95, 0.99], [3.5, -2.0], [-4.0, 5.0]] {
            let p = facet_point(&xs, xi[0], xi[1]);
            let back = inverse_map(&xs, p).unwrap();
            assert!(
                (back[0] - xi[0]).abs() < 1e-10 && (back[1] - xi[1]).abs() < 1e-10,
                "{xi:?} -> {back:?}"
            );
        }
    }
}

#[cfg(test)]
mod fd_tests {
    use super::*;
    use crate::contact::kernel::PointHistory;
    use crate::contact::law::InterfaceLaw;
    use crate::contact::tests::{assemble_contributions, central_difference_error};

    // One Gauss point's cell spread over two master facets (flat, tilted
    // slave): the 12-node contribution against central differences (h =
    // 1e-7, rounding ~1e-9 relative; a missing term would be O(1e-2)),
    // measured 4e-10.
    #[test]
    fn cell_contribution_matches_finite_differences() {
        // Master: two facets side by side at z = 0 (nodes 0..6), outward +z.
        let mut x = vec![
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.02],
            [2.0, 0.0, 0.0],
            [0.0, 1.0, 0.01],
            [1.0, 1.0, -0.02],
            [2.0, 1.0, 0.03],
        ];
        let master = ContactSurface {
            faces: vec![[0, 1, 4, 3], [1, 2, 5, 4]],
        };
        // Slave facet straddling x = 1, slightly penetrating, outward -z.
        let z = -0.01;
        x.extend([
            [0.5, 0.2, z],
            [0.52, 0.8, z + 0.005],
            [1.3, 0.85, z - 0.004],
            [1.25, 0.15, z + 0.002],
        ]);
        let slave = ContactSurface {
            faces: vec![[6, 7, 8, 9]],
        };
        let pair = ContactPair::new(slave, master, 1.0, 1, 0);
        let law = InterfaceLaw {
            penalty_normal: 100.0,
            penalty_tangential: 20.0,
            friction_coefficient: 0.4,
            shear_strength: 0.0,
            adhesion: None,
        };
        let q = 3; // cell [0, 1] x [0, 1] of the 2 x 2 rule
        let (_, sxi, gw) = pair.slave.integration_point(q, 2);
        let start = project_on_facet(
            &pair.master.facet_coords(0, &x),
            facet_point(&pair.slave.facet_coords(0, &x), sxi[0], sxi[1]),
            None,
        )
        .xi;
        let eval = |x: &[[f64; 3]]| {
            let xs = pair.slave.facet_coords(0, x);
            let xp = facet_point(&xs, sxi[0], sxi[1]);
            let mf = 0;
            let xm = pair.master.facet_coords(mf, x);
            let pr = project_on_facet(&xm, xp, None);
            let input = KernelInput {
                slave_nodes: xs,
                master_nodes: xm,
                slave_xi: sxi,
                weight: gw,
                master_xi_guess: pr.xi,
                history: PointHistory {
                    anchor: Some([start[0] + 0.01, start[1] - 0.02]),
                    previous: None,
                    lambda_n: 0.0,
                },
            };
            let s = pair.slave.faces[0];
            let m = pair.master.faces[mf];
            let mut v = Vec::new();
            gauss_point_contributions(
                &pair,
                x,
                &input,
                q,
                [s[0], s[1], s[2], s[3], m[0], m[1], m[2], m[3]],
                &[0, 1],
                &law,
                &mut v,
            );
            v
        };
        let base = eval(&x);
        assert_eq!(base.len(), 2, "the cell overlaps both master facets");
        let n = 3 * x.len();
        let (_, k) = assemble_contributions(&base, n);
        let e = central_difference_error(&x, &k, 1e-7, |xp| assemble_contributions(&eval(xp), n).0);
        eprintln!("cell contribution: tangent error {e:.2e}");
        assert!(e < 1e-6, "{e}");
    }
}
