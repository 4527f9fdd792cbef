//! Segment-to-segment integration of the contact tractions.
//!
//! Gauss points on the slave facet integrate N_b(xi_m) p over the master
//! facet only approximately when a slave facet straddles master edges (the
//! master shape functions have kinks there), and the soft bodies answer that
//! inconsistency with a non-uniform pressure: the contact patch test fails
//! on non-matching meshes (24% with 2 x 2 points). Here each slave facet is
//! cut into SEGMENTS, one per master facet it overlaps, and the normal
//! traction is integrated segment by segment, so every integration point
//! lies inside one master facet and the integrand is smooth on each piece.
//!
//! Construction, in the slave facet's natural coordinates (xi, eta):
//! the four nodes of a candidate master facet are mapped onto the slave
//! facet (closest point of its bilinear surface, not clamped); the image
//! quadrilateral is clipped against [-1, 1]^2 (Sutherland-Hodgman); the clip
//! polygon is split into a fan of triangles with signed areas, each with the
//! symmetric 3-point rule (exact for quadratics, so for uniform pressure on
//! flat facets it integrates N_a^s and N_b^m exactly). Adjacent master
//! facets share nodes, so their images share edges and the segments tile
//! the slave facet without gaps or overlaps.
//!
//! Friction needs a stick anchor (a master material point) per point, and
//! segment points change as the bodies slide, so the history lives on the
//! slave facet's fixed Gauss points: they are evaluated as before, are not
//! assembled, and their committed anchors are re-expressed in the natural
//! coordinates of each candidate master facet when the plan is made (once
//! per increment, like [`super::reexpress_history`]). A segment point takes
//! as anchor the Lagrange interpolation of those coordinates at its own
//! position (through the n x n Gauss points) and applies the full interface
//! law, normal and friction, with its own pressure, so that CS = mu CN in
//! full slip holds for the forces actually assembled. The commit moves the
//! Gauss points' anchors from their own evaluation.
//!
//! The cut itself is computed in dual numbers over the 24 unknowns of the
//! facet pair (the images of the master nodes, the clip intersections, the
//! triangle areas), so a segment point's natural coordinates, weight and
//! interpolated anchor carry their derivatives into the kernel and the
//! tangent is the exact derivative of the segment-integrated residual,
//! moving cut included (the master normal jumps across faceted master
//! edges, so the cut's motion is not a null term).
//!
//! Measured: the non-matching patch test passes to rounding (pressure
//! deviation 4e-15 against 24% with Gauss points), and the Coulomb block
//! slides with CS/CN = mu to 3e-5. But the penalty acts at every segment
//! point, several per master facet overlapped, i.e. many more gap
//! constraints than slave nodes: on the crossed-cylinders Hertz case
//! (penalty 50 E / h) the total force stays within 1% of the Gauss-point
//! solution while the pressure breaks up (peak 0.61 MPa against Hertz's
//! 0.156, the pressed area 28% short). So this is not the default; the
//! remedy is a gap constraint per Gauss point (or per node, mortar) with
//! only the force distribution integrated by segments.
//!
//! Which slave facets are cut: a facet whose assigned Gauss points all
//! face their master facets (n_s . n_m <= [`FACING`]), and only against
//! candidate master facets that face it too (the 1-ring of its assigned
//! facets). A facet at a rim or edge, where master facets turn away, keeps
//! the plain Gauss-point treatment, whose single best facet per point does
//! not double count the two sides of the edge.

use rayon::prelude::*;

use super::dual::{dot, sub, vals, Real, V3};
use super::kernel::{contribution_at, nodes_as_unknowns, KernelInput, PointHistory, D};
use super::law::{adhesive_range, InterfaceLaw};
use super::projection::{project_on_facet, refine_dual, FacetProjection};
use super::surface::{facet_normal, facet_point, facet_tangents, gauss_legendre, ContactSurface};
use super::{on_facet, ContactPair, PointContribution, PointState};

/// A master facet that a slave facet is cut against, with the anchors of the
/// slave facet's Gauss points (in integration-point order) in that master
/// facet's natural coordinates (`None`: a point without history).
#[derive(Clone, Debug, PartialEq)]
pub struct Candidate {
    pub master: usize,
    pub anchors: Vec<Option<[f64; 2]>>,
}

/// Largest n_s . n_m (cosine between the slave and master outward normals)
/// of a facet pair treated by segments: within 60 degrees of facing.
pub const FACING: f64 = -0.5;

/// Area (on [-1, 1]^2) below which a segment or triangle is dropped.
const TINY: f64 = 1e-12;

/// For every slave facet, the master facets it is cut against (sorted) with
/// the re-expressed anchors; empty for a facet left to Gauss points. Built
/// from the Gauss-point assignment `assignment` and the committed `states`
/// (both indexed like the slave points of `pair`) at positions `x`.
pub fn plan(
    pair: &ContactPair,
    x: &[[f64; 3]],
    states: &[PointState],
    assignment: &[Option<(usize, FacetProjection)>],
    out: &mut Vec<Vec<Candidate>>,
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
        let points = fs * per..(fs + 1) * per;
        let assigned: Vec<usize> = assignment[points.clone()]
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
        let mut masters: Vec<u32> = Vec::new();
        for &fm in &assigned {
            for &a in &pair.master.faces[fm] {
                masters.extend_from_slice(&by_node[a]);
            }
        }
        masters.sort_unstable();
        masters.dedup();
        masters.retain(|&fm| dot(n_s, center_normal(&pair.master, fm as usize)) <= FACING);
        *cands = masters
            .into_iter()
            .map(|fm| Candidate {
                master: fm as usize,
                anchors: states[points.clone()]
                    .iter()
                    .map(|st| on_facet(st.anchor, fm as usize, &pair.master, x))
                    .collect(),
            })
            .collect();
    });
}

/// Lagrange interpolation at `xi` of values given at the n x n Gauss points
/// (integration-point order), `None` unless every value is given.
fn interpolate(order: usize, values: &[Option<[f64; 2]>], xi: [D; 2]) -> Option<[D; 2]> {
    let (g, _) = gauss_legendre(order);
    let basis = |t: D, i: usize| {
        let mut l = D::cst(1.0);
        for (j, &gj) in g.iter().enumerate().take(order) {
            if j != i {
                l = l * ((t - gj) * (1.0 / (g[i] - gj)));
            }
        }
        l
    };
    let mut out = [D::cst(0.0), D::cst(0.0)];
    for (q, v) in values.iter().enumerate() {
        let v = (*v)?;
        let l = basis(xi[0], q % order) * basis(xi[1], q / order);
        out = [out[0] + l * v[0], out[1] + l * v[1]];
    }
    Some(out)
}

/// The cut of slave facet `xs` by master facet `xm`, in the slave's natural
/// coordinates: the clip polygon (counter-clockwise) and its signed-area
/// fan of triangles, for any [`Real`] (f64 to decide, dual for the
/// tangent). `None` when they do not overlap.
fn cut<T: Real>(xs: &[V3<T>; 4], xm: &[V3<T>; 4]) -> Option<Vec<[[T; 2]; 3]>> {
    let xs0 = xs.map(vals);
    let mut image = Vec::with_capacity(4);
    for p in xm {
        let xi = inverse_map(&xs0, vals(*p))?;
        image.push(refine_dual(xs, *p, xi));
    }
    let poly = clip_to_square(&image);
    let area = signed_area(&poly).val();
    if poly.len() < 3 || area.abs() < TINY {
        return None;
    }
    // Slave and master face each other, so the image is usually clockwise.
    let sign = area.signum();
    let mut tris = Vec::with_capacity(poly.len() - 2);
    for k in 1..poly.len() - 1 {
        let tri = if sign > 0.0 {
            [poly[0], poly[k], poly[k + 1]]
        } else {
            [poly[0], poly[k + 1], poly[k]]
        };
        if signed_area(&tri).val().abs() >= TINY {
            tris.push(tri);
        }
    }
    Some(tris)
}

/// The contributions of the segment points of slave facet `fs` cut by the
/// candidate master facet `cand` at positions `x`; only points that press
/// (or adhere) contribute. Appended to `out`.
pub fn segment_contributions(
    pair: &ContactPair,
    x: &[[f64; 3]],
    fs: usize,
    cand: &Candidate,
    law: &InterfaceLaw,
    out: &mut Vec<PointContribution>,
) {
    let fm = cand.master;
    let xs0 = pair.slave.facet_coords(fs, x);
    let xm0 = pair.master.facet_coords(fm, x);
    if cut(&xs0, &xm0).is_none() {
        return;
    }
    let mut input = KernelInput {
        slave_nodes: xs0,
        master_nodes: xm0,
        slave_xi: [0.0; 2],
        weight: 0.0,
        master_xi_guess: [0.0; 2],
        history: PointHistory::default(),
    };
    let (xs, xm) = nodes_as_unknowns(&input);
    let Some(tris) = cut(&xs, &xm) else { return };
    let reach = adhesive_range(law).max(0.0);
    let (s, m) = (pair.slave.faces[fs], pair.master.faces[fm]);
    for tri in &tris {
        let area = signed_area(tri);
        for b in TRIANGLE_RULE {
            let xi: [D; 2] =
                std::array::from_fn(|i| tri[0][i] * b[0] + tri[1][i] * b[1] + tri[2][i] * b[2]);
            let x_s = facet_point(&xs0, xi[0].v, xi[1].v);
            let pr = project_on_facet(&xm0, x_s, None);
            if !pr.converged || pr.gap >= reach {
                continue;
            }
            input.master_xi_guess = pr.xi;
            let anchor = interpolate(pair.gauss_order, &cand.anchors, xi);
            let mut c = PointContribution {
                point: usize::MAX,
                nodes: [s[0], s[1], s[2], s[3], m[0], m[1], m[2], m[3]],
                ..PointContribution::default()
            };
            let w = area * (pair.weight / 3.0);
            c.output = contribution_at(
                &xs,
                &xm,
                xi,
                w,
                anchor,
                &input,
                law,
                &mut c.residual,
                &mut c.tangent,
            );
            out.push(c);
        }
    }
}

/// The contributions of every planned slave facet (see [`plan`]) against
/// its candidates, appended to `out`.
pub fn contributions(
    pair: &ContactPair,
    x: &[[f64; 3]],
    plan: &[Vec<Candidate>],
    law: &InterfaceLaw,
    out: &mut Vec<PointContribution>,
) {
    out.par_extend(plan.par_iter().enumerate().flat_map_iter(|(fs, cands)| {
        let mut v = Vec::new();
        for cand in cands {
            segment_contributions(pair, x, fs, cand, law, &mut v);
        }
        v
    }));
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

/// Sutherland-Hodgman clip of a polygon against the square [-1, 1]^2.
pub fn clip_to_square<T: Real>(poly: &[[T; 2]]) -> Vec<[T; 2]> {
    let mut cur: Vec<[T; 2]> = poly.to_vec();
    // Half-planes s * x[axis] <= 1.
    for (axis, s) in [(0, 1.0), (0, -1.0), (1, 1.0), (1, -1.0)] {
        if cur.is_empty() {
            break;
        }
        let inside = |v: &[T; 2]| s * v[axis].val() <= 1.0;
        let mut next = Vec::with_capacity(cur.len() + 2);
        for i in 0..cur.len() {
            let (a, b) = (cur[i], cur[(i + 1) % cur.len()]);
            let (ia, ib) = (inside(&a), inside(&b));
            if ia {
                next.push(a);
            }
            if ia != ib {
                let t = (T::cst(1.0) - a[axis] * s) / ((b[axis] - a[axis]) * s);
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
        let p = clip_to_square(&sq([0.5, 0.25]));
        assert!((signed_area(&p) - 1.5 * 1.75).abs() < 1e-14);
        let inner = [[-0.5, -0.5], [0.5, -0.4], [0.3, 0.6], [-0.2, 0.5]];
        let q = clip_to_square(&inner);
        assert!((signed_area(&q) - signed_area(&inner)).abs() < 1e-15);
        assert!(
            clip_to_square(&sq([2.5, 0.0])).len() < 3
                || signed_area(&clip_to_square(&sq([2.5, 0.0]))).abs() < 1e-15
        );
        // Clockwise input keeps its (negative) orientation.
        let mut cw = sq([0.5, 0.25]);
        cw.reverse();
        assert!((signed_area(&clip_to_square(&cw)) + 1.5 * 1.75).abs() < 1e-14);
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
