//! The contact kernel: residual and exact tangent of one slave integration
//! point against its master facet.
//!
//! Unknowns q (24): the current coordinates of the 4 slave-facet nodes
//! (entries 0..12, node-major, x y z) then the 4 master-facet nodes
//! (12..24). d/dq = d/du since x = X + u.
//!
//! With the slave point x_s = sum_a N_a(xi_s) x_a^s (xi_s fixed), its weight
//! w = w_pair * w_gauss * |a_1^s x a_2^s| (current area), the closest point
//! xi_m(q) on the master facet, master normal n, gap g_N, and the traction on
//! the slave t = t_N n + t_T from [`super::law`]:
//!
//! SIGN CONVENTION (internal-force). The contact force on node b is
//! f_b = -r_b, and r is ADDED to the internal force vector, so that Newton
//! solves f_int(u) + r_c(u) - f_ext = 0 with tangent K + dr_c/du:
//!
//!   r_a^s = -w N_a(xi_s) t        (slave nodes, pushed along +t),
//!   r_b^m = +w N_b(xi_m) t        (master nodes, reaction -t).
//!
//! For frictionless penalty contact r = dPi/dq up to the area-variation
//! term, Pi = integral eps_N / 2 <-g_N>^2 dA.
//!
//! The kernel is written once in `Dual<24>`: (xi_m) is found in f64 and
//! refined by two dual Newton steps (exact derivatives, see
//! [`super::projection`]), then every quantity carries its gradient, so the
//! tangent K_ij = dr_i/dq_j is exact, including the variation of the current
//! area, of the normal, of the master shape functions at the moving contact
//! point and of the anchor position. It is unsymmetric in slip.
//!
//! The anchor (stick point) enters as natural coordinates xi_a on the SAME
//! master facet (the caller re-expresses it when the contact point has moved
//! to another facet); x_a = x_m(xi_a) moves with the master nodes.

use super::dual::{dot, scale, sub, tangential_part, vals, Dual, Real, V3};
use super::law::{
    adhesive_potential, adhesive_traction, compressive_pressure, friction_return_map, ContactState,
    InterfaceLaw,
};
use super::projection::{project_on_facet, refine_dual};
use super::surface::{facet_normal, facet_point, facet_shape, facet_tangents};

/// Number of unknowns of one contribution (8 nodes x 3).
pub const NDOF: usize = 24;

pub(crate) type D = Dual<NDOF>;

/// History of a point, expressed on the master facet of this evaluation.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointHistory {
    /// Anchor (stick point) xi_a on the master facet; `None` for a point
    /// with no history: its tangential gap is then identically zero in this
    /// increment (frictionless until the first commit).
    pub anchor: Option<[f64; 2]>,
    /// Master material point the slave point touched at the last commit,
    /// for the slip increment (output only).
    pub previous: Option<[f64; 2]>,
    /// Uzawa multiplier lambda_N (MPa), 0 for pure penalty.
    pub lambda_n: f64,
}

/// Input of [`point_contribution`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KernelInput {
    /// Current coordinates of the slave-facet nodes (mm).
    pub slave_nodes: [[f64; 3]; 4],
    /// Current coordinates of the master-facet nodes (mm).
    pub master_nodes: [[f64; 3]; 4],
    /// Natural coordinates of the slave integration point.
    pub slave_xi: [f64; 2],
    /// Gauss weight times the pair weight (without the area element).
    pub weight: f64,
    /// Start for the closest-point projection (from the search).
    pub master_xi_guess: [f64; 2],
    pub history: PointHistory,
}

/// Output quantities of one point (tractions act ON the slave body).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PointOutput {
    pub state: ContactState,
    /// Signed normal gap g_N (mm), negative = penetration.
    pub gap: f64,
    /// Compressive pressure p >= 0 (MPa).
    pub pressure: f64,
    /// Net normal traction t_N = p - adhesive traction (MPa).
    pub normal_traction: f64,
    /// Master outward unit normal at the contact point.
    pub normal: [f64; 3],
    /// Tangential traction t_T (MPa).
    pub tangential_traction: [f64; 3],
    /// Total traction t = t_N n + t_T (MPa).
    pub traction: [f64; 3],
    /// Relative tangential motion of the slave point against the master
    /// since the last commit (mm).
    pub slip_increment: [f64; 3],
    /// w = pair weight * Gauss weight * current area element (mm^2).
    pub weight: f64,
    /// Current slave point x_s (mm).
    pub slave_point: [f64; 3],
    /// Natural coordinates of the closest point on the master facet.
    pub master_xi: [f64; 2],
    /// Energy the interface stores at the point per unit area (N/mm):
    /// p^2 / (2 eps_N) + |t_T|^2 / (2 eps_T) + the adhesive potential
    /// (pure penalty; with an Uzawa multiplier the first term is not an
    /// energy of the point alone).
    pub stored_energy: f64,
    /// Energy per unit area (N/mm) that friction dissipates if this state
    /// is committed: the return map's slip |t_T| (|t_trial| - |t_T|) / eps_T,
    /// zero in stick.
    pub slip_dissipation: f64,
}

/// Residual (internal-force convention, see the module docs) and tangent
/// `tangent[i * 24 + j] = d residual_i / d q_j` of one slave point. Both
/// buffers are overwritten; an inactive point (no pressure, no adhesion)
/// leaves zeros and state `Open`.
pub fn point_contribution(
    input: &KernelInput,
    law: &InterfaceLaw,
    residual: &mut [f64; NDOF],
    tangent: &mut [f64; NDOF * NDOF],
) -> PointOutput {
    residual.fill(0.0);
    tangent.fill(0.0);
    let pt = traction_at(input, law);
    if pt.output.state == ContactState::Open && pt.output.normal_traction == 0.0 {
        return pt.output;
    }
    let ns = facet_shape(input.slave_xi[0], input.slave_xi[1]);
    let nm = facet_shape(pt.master_xi[0], pt.master_xi[1]);
    let wt = scale(pt.area * pt.fade, pt.traction);
    for a in 0..4 {
        let rs = scale(D::cst(-ns[a]), wt);
        let rm = scale(nm[a], wt);
        for i in 0..3 {
            for (k, r) in [(3 * a + i, rs[i]), (12 + 3 * a + i, rm[i])] {
                residual[k] = r.v;
                tangent[k * NDOF..(k + 1) * NDOF].copy_from_slice(&r.d);
            }
        }
    }
    pt.output
}

/// The 8 facet nodes of `input` as dual numbers: the 24 unknowns q.
pub(crate) fn nodes_as_unknowns(input: &KernelInput) -> ([V3<D>; 4], [V3<D>; 4]) {
    let xs = std::array::from_fn(|a| {
        std::array::from_fn(|i| D::variable(input.slave_nodes[a][i], 3 * a + i))
    });
    let xm = std::array::from_fn(|a| {
        std::array::from_fn(|i| D::variable(input.master_nodes[a][i], 12 + 3 * a + i))
    });
    (xs, xm)
}

/// The interface law at one slave point, in dual numbers over the 24
/// unknowns q (see the module docs).
pub(crate) struct PointTraction {
    /// w_pair * w_gauss * |a_1 x a_2| (mm^2), without the edge fade.
    pub area: D,
    /// The edge fade of the point (1 on its facet).
    pub fade: D,
    /// Traction on the slave t = t_N n + t_T (MPa).
    pub traction: V3<D>,
    /// Natural coordinates of the contact point on the master facet.
    pub master_xi: [D; 2],
    /// The point's outputs (weight = area * fade).
    pub output: PointOutput,
}

/// The traction of the slave point of `input` against its master facet.
pub(crate) fn traction_at(input: &KernelInput, law: &InterfaceLaw) -> PointTraction {
    let (xs, xm) = nodes_as_unknowns(input);
    let [s0, s1] = input.slave_xi.map(D::cst);
    let x_s = facet_point(&xs, s0, s1);
    let (b1, b2) = facet_tangents(&xs, s0, s1);
    let area = super::dual::norm(super::dual::cross(b1, b2)) * input.weight;

    let proj = project_on_facet(&input.master_nodes, vals(x_s), Some(input.master_xi_guess));
    let xi = refine_dual(&xm, x_s, proj.xi);
    let x_m = facet_point(&xm, xi[0], xi[1]);
    let (n, _) = facet_normal(&xm, xi[0], xi[1]);
    // Edge fade: a point that has slid past its facet's edge (beyond the
    // search's own tolerance) loses its weight smoothly instead of at once,
    // so contact released over a convex rim is continuous (the rim acts as
    // rounded over a quarter of a facet); see `edge_fade`.
    let fade = edge_fade(xi);
    let d = sub(x_s, x_m);
    let gap = dot(d, n);

    let h = input.history;
    let p = compressive_pressure(gap, h.lambda_n, law);
    let t_n = p - adhesive_traction(gap, law);
    let slip_increment = h.previous.map_or([0.0; 3], |xp| {
        let x_p = facet_point(&input.master_nodes, xp[0], xp[1]);
        tangential_part(vals(n), sub(vals(x_s), x_p))
    });
    let mut out = PointOutput {
        state: ContactState::Open,
        gap: gap.v,
        pressure: p.v,
        normal_traction: t_n.v,
        normal: vals(n),
        slip_increment,
        weight: (area * fade).v,
        slave_point: vals(x_s),
        master_xi: [xi[0].v, xi[1].v],
        ..PointOutput::default()
    };
    let zero = [D::cst(0.0); 3];
    let mut trial = 0.0;
    let (t_t, state) = match h.anchor {
        Some(xa) if p.v > 0.0 => {
            let x_a = facet_point(&xm, D::cst(xa[0]), D::cst(xa[1]));
            let g_t = tangential_part(n, sub(x_s, x_a));
            trial = law.penalty_tangential * super::dual::norm(vals(g_t));
            friction_return_map(g_t, p, law)
        }
        // No history: no tangential gap in this increment.
        None if p.v > 0.0 => (zero, ContactState::Stick),
        _ => (zero, ContactState::Open),
    };
    let traction = if p.v <= 0.0 && t_n.v == 0.0 {
        zero
    } else {
        super::dual::add(scale(t_n, n), t_t)
    };
    out.state = state;
    out.tangential_traction = vals(t_t);
    out.traction = vals(traction);
    let t_mag = super::dual::norm(out.tangential_traction);
    out.stored_energy = adhesive_potential(gap.v, law);
    if law.penalty_normal > 0.0 {
        out.stored_energy += p.v * p.v / (2.0 * law.penalty_normal);
    }
    if law.penalty_tangential > 0.0 {
        out.stored_energy += t_mag * t_mag / (2.0 * law.penalty_tangential);
        if state == ContactState::Slip {
            out.slip_dissipation = t_mag * (trial - t_mag).max(0.0) / law.penalty_tangential;
        }
    }
    PointTraction {
        area,
        fade,
        traction,
        master_xi: xi,
        output: out,
    }
}

/// Fade-out band of the edge fade, in natural coordinates beyond [-1, 1].
pub const EDGE_FADE: (f64, f64) = (0.05, 0.3);

/// C1 weight of a point whose master coordinates lie `outside` = max(|xi| -
/// 1, |eta| - 1) beyond its facet: 1 up to EDGE_FADE.0 (what the search
/// accepts), 0 from EDGE_FADE.1, the smoothstep 1 - 3 s^2 + 2 s^3 between.
pub fn edge_fade(xi: [D; 2]) -> D {
    let abs = |x: D| if x.v < 0.0 { -x } else { x };
    let (a, b) = (abs(xi[0]) - 1.0, abs(xi[1]) - 1.0);
    let outside = if a.v > b.v { a } else { b };
    let (o0, o1) = EDGE_FADE;
    if outside.v <= o0 {
        D::cst(1.0)
    } else if outside.v >= o1 {
        D::cst(0.0)
    } else {
        let s = (outside - o0) * (1.0 / (o1 - o0));
        D::cst(1.0) - s * s * 3.0 + s * s * s * 2.0
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::contact::law::Adhesion;

    pub(crate) fn law() -> InterfaceLaw {
        InterfaceLaw {
            penalty_normal: 100.0,
            penalty_tangential: 20.0,
            friction_coefficient: 0.4,
            shear_strength: 0.0,
            adhesion: None,
        }
    }

    /// A warped (non-planar) master facet about z = 0 and a tilted slave
    /// facet that faces it, penetrating by about `pen` at its centre.
    fn config(pen: f64, shift: [f64; 2]) -> ([[f64; 3]; 4], [[f64; 3]; 4]) {
        let master = [
            [0.0, 0.0, 0.0],
            [1.0, 0.05, 0.08],
            [1.1, 0.95, -0.06],
            [-0.05, 1.0, 0.04],
        ];
        // Slave facet: clockwise seen from +z, so its outward normal is -z.
        let c = [0.5 + shift[0], 0.5 + shift[1], -pen];
        let slave = [
            [c[0] - 0.2, c[1] - 0.25, c[2] + 0.01],
            [c[0] - 0.22, c[1] + 0.2, c[2] - 0.005],
            [c[0] + 0.25, c[1] + 0.22, c[2] + 0.008],
            [c[0] + 0.2, c[1] - 0.2, c[2] - 0.01],
        ];
        (slave, master)
    }

    fn input(
        slave: [[f64; 3]; 4],
        master: [[f64; 3]; 4],
        slave_xi: [f64; 2],
        anchor_offset: [f64; 2],
    ) -> KernelInput {
        let x_s = facet_point(&slave, slave_xi[0], slave_xi[1]);
        let pr = project_on_facet(&master, x_s, None);
        KernelInput {
            slave_nodes: slave,
            master_nodes: master,
            slave_xi,
            weight: 0.5,
            master_xi_guess: pr.xi,
            history: PointHistory {
                anchor: Some([pr.xi[0] + anchor_offset[0], pr.xi[1] + anchor_offset[1]]),
                previous: Some([pr.xi[0] - 0.05, pr.xi[1] + 0.02]),
                lambda_n: 0.1,
            },
        }
    }

    /// Relative Frobenius error of the tangent against central differences
    /// of the residual, asserting that the state does not change.
    fn fd_error(inp: &KernelInput, law: &InterfaceLaw, state: ContactState) -> f64 {
        let mut r = [0.0; NDOF];
        let mut k = [0.0; NDOF * NDOF];
        let out = point_contribution(inp, law, &mut r, &mut k);
        assert_eq!(out.state, state);
        let h = 1e-7;
        let (mut num, mut den) = (0.0, 0.0);
        let mut kk = [0.0; NDOF * NDOF];
        for j in 0..NDOF {
            let shifted = |s: f64, rr: &mut [f64; NDOF], kk: &mut [f64; NDOF * NDOF]| {
                let mut q = *inp;
                let nodes = if j < 12 {
                    &mut q.slave_nodes
                } else {
                    &mut q.master_nodes
                };
                nodes[(j % 12) / 3][j % 3] += s;
                let o = point_contribution(&q, law, rr, kk);
                assert_eq!(o.state, state);
            };
            let (mut rp, mut rm) = ([0.0; NDOF], [0.0; NDOF]);
            shifted(h, &mut rp, &mut kk);
            shifted(-h, &mut rm, &mut kk);
            for i in 0..NDOF {
                let fd = (rp[i] - rm[i]) / (2.0 * h);
                num += (fd - k[i * NDOF + j]).powi(2);
                den += k[i * NDOF + j].powi(2);
            }
        }
        (num / den).sqrt()
    }

    // Tangent vs central differences, h = 1e-7: truncation ~1e-12 and
    // rounding ~1e-16 / h ~ 1e-9 relative, so 1e-6 leaves a wide margin
    // while any missing term (normal, area or anchor variation) is O(1e-2+).
    #[test]
    fn tangent_matches_finite_differences_in_stick() {
        let (s, m) = config(0.01, [0.0, 0.0]);
        let e = fd_error(
            &input(s, m, [0.577, -0.577], [0.004, -0.003]),
            &law(),
            ContactState::Stick,
        );
        println!("stick: relative tangent error {e:.2e}");
        assert!(e < 1e-6, "{e}");
    }

    // As above, in slip (unsymmetric tangent).
    #[test]
    fn tangent_matches_finite_differences_in_slip() {
        let (s, m) = config(0.01, [0.0, 0.0]);
        let e = fd_error(
            &input(s, m, [-0.577, 0.577], [0.2, 0.12]),
            &law(),
            ContactState::Slip,
        );
        println!("slip: relative tangent error {e:.2e}");
        assert!(e < 1e-6, "{e}");
    }

    // As above, at a slave point projecting within 0.02 of the master edge
    // xi = 1 of the warped facet, in slip with tau0 and in stick with
    // adhesion; and for an open point held by adhesion only.
    #[test]
    fn tangent_matches_finite_differences_near_an_edge_with_tau0_and_adhesion() {
        // (the slave xi runs along y, its eta along x)
        let sxi = [0.2, 0.577];
        let (s, m) = config(0.03, [0.42, 0.1]);
        let inp = input(s, m, sxi, [-0.1, 0.06]);
        let mut t = project_on_facet(&m, facet_point(&s, sxi[0], sxi[1]), None);
        assert!(t.xi[0] > 0.97 && t.xi[0] < 1.0, "xi {:?}", t.xi);
        let mut l = law();
        l.shear_strength = 0.2;
        let e1 = fd_error(&inp, &l, ContactState::Slip);
        l.shear_strength = 0.0;
        l.adhesion = Some(Adhesion {
            work: 1e-3,
            range: 0.02,
        });
        let e2 = fd_error(&input(s, m, sxi, [0.002, 0.001]), &l, ContactState::Stick);
        let (s, m) = config(0.005, [0.42, 0.1]);
        let mut inp = input(s, m, sxi, [0.0, 0.0]);
        inp.history.lambda_n = 0.0;
        t = project_on_facet(&m, facet_point(&s, sxi[0], sxi[1]), None);
        assert!(t.gap > 0.0 && t.gap < 0.02);
        let e3 = fd_error(&inp, &l, ContactState::Open);
        println!("edge: slip+tau0 {e1:.2e}, stick+adhesion {e2:.2e}, open adhesive {e3:.2e}");
        assert!(e1 < 1e-6 && e2 < 1e-6 && e3 < 1e-6, "{e1} {e2} {e3}");
    }

    // Kernel-level return map: the output traction obeys Coulomb to 1e-12.
    #[test]
    fn kernel_tractions_obey_the_return_map() {
        let (s, m) = config(0.01, [0.0, 0.0]);
        let mut r = [0.0; NDOF];
        let mut k = [0.0; NDOF * NDOF];
        let inp = input(s, m, [0.577, 0.577], [0.2, 0.12]);
        let o = point_contribution(&inp, &law(), &mut r, &mut k);
        assert_eq!(o.state, ContactState::Slip);
        let tt = super::super::dual::norm(o.tangential_traction);
        assert!((tt - 0.4 * o.pressure).abs() < 1e-12 * tt);
        let xa = inp.history.anchor.unwrap();
        let g_t = tangential_part(o.normal, sub(o.slave_point, facet_point(&m, xa[0], xa[1])));
        let c = dot(o.tangential_traction, g_t) / (tt * super::super::dual::norm(g_t));
        assert!((c + 1.0).abs() < 1e-12, "{c}");
        assert!(dot(o.tangential_traction, o.normal).abs() < 1e-12 * tt);
        // Forces balance: slave and master residuals sum to zero.
        for i in 0..3 {
            let sum: f64 = (0..8).map(|a| r[3 * a + i]).sum();
            assert!(sum.abs() < 1e-14 * tt.max(o.pressure));
        }
    }
}
