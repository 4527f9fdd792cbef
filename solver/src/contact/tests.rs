//! Tests of the pair-level functions: patch test, resultants, commit.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::dual::{cross, norm, sub};
use super::law::{ContactState, InterfaceLaw};
use super::search::SearchParams;
use super::surface::ContactSurface;
use super::*;

/// A flat nx x ny grid of facets on [x0, x0+lx] x [y0, y0+ly] at height z,
/// outward normal +z (`up`) or -z; interior nodes moved in-plane by up to
/// `jitter` (the facets stay flat). Nodes are appended to `x`.
#[allow(clippy::too_many_arguments)]
fn flat_grid(
    x: &mut Vec<[f64; 3]>,
    origin: [f64; 2],
    size: [f64; 2],
    n: [usize; 2],
    z: f64,
    up: bool,
    jitter: f64,
    rng: &mut ChaCha8Rng,
) -> ContactSurface {
    let base = x.len();
    for j in 0..=n[1] {
        for i in 0..=n[0] {
            let mut p = [
                origin[0] + size[0] * i as f64 / n[0] as f64,
                origin[1] + size[1] * j as f64 / n[1] as f64,
                z,
            ];
            if i > 0 && i < n[0] && j > 0 && j < n[1] {
                p[0] += jitter * rng.random_range(-1.0..1.0);
                p[1] += jitter * rng.random_range(-1.0..1.0);
            }
            x.push(p);
        }
    }
    let id = |i: usize, j: usize| base + j * (n[0] + 1) + i;
    let mut faces = Vec::new();
    for j in 0..n[1] {
        for i in 0..n[0] {
            faces.push(if up {
                [id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)]
            } else {
                [id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]
            });
        }
    }
    ContactSurface { faces }
}

fn params(mu: f64) -> ContactParams {
    ContactParams {
        law: InterfaceLaw {
            penalty_normal: 100.0,
            penalty_tangential: 20.0,
            friction_coefficient: mu,
            shear_strength: 0.0,
            adhesion: None,
        },
        search: SearchParams::default(),
    }
}

// Patch test: flat non-matching surfaces (master 5 x 4 facets of 0.4 mm,
// slave 3 x 3 jittered facets, offset) with uniform penetration g. The
// pressure is uniform and 2 x 2 Gauss integrates the flat bilinear facets
// exactly, so force = eps_N g A and zero moment hold to rounding: 1e-10;
// for both integrations (segments: exact by construction).
#[test]
fn patch_test_transmits_a_uniform_pressure_between_non_matching_surfaces() {
    for integration in [Integration::GaussPoints, Integration::Segments] {
        uniform_penetration_patch(integration);
    }
}

fn uniform_penetration_patch(integration: Integration) {
    let mut rng = ChaCha8Rng::seed_from_u64(7);
    let mut x = Vec::new();
    let master = flat_grid(
        &mut x,
        [0.0, 0.0],
        [2.0, 1.6],
        [5, 4],
        0.0,
        true,
        0.0,
        &mut rng,
    );
    let g = 0.004;
    let slave = flat_grid(
        &mut x,
        [0.35, 0.3],
        [1.2, 1.0],
        [3, 3],
        -g,
        false,
        0.08,
        &mut rng,
    );
    let pair = ContactPair::new(slave, master, 1.0, 1, 0).with_integration(integration);
    let prm = params(0.4);
    let states = pair.initial_states();
    let mut asm = ContactAssembly::default();
    evaluate(&pair, &x, &states, &prm, &mut asm);
    let f = prm.law.penalty_normal * g * 1.2;
    if integration == Integration::GaussPoints {
        assert_eq!(asm.contributions.len(), pair.n_points());
    }
    let (mut slave_f, mut master_f, mut moment) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let c = [0.95, 0.8, 0.0];
    for pc in &asm.contributions {
        for a in 0..pc.n_nodes {
            let fa = [0, 1, 2].map(|i| -pc.residual[3 * a + i]);
            let sum = if a < 4 { &mut slave_f } else { &mut master_f };
            for i in 0..3 {
                sum[i] += fa[i];
            }
            if a >= 4 {
                let m = cross(sub(x[pc.nodes[a]], c), fa);
                for i in 0..3 {
                    moment[i] += m[i];
                }
            }
        }
    }
    let e_slave = norm(sub(slave_f, [0.0, 0.0, f])) / f;
    let e_master = norm(sub(master_f, [0.0, 0.0, -f])) / f;
    let e_moment = norm(moment) / f;
    println!(
        "patch, {integration:?}: force errors {e_slave:.1e} (slave) {e_master:.1e} (master), \
         moment {e_moment:.1e}"
    );
    // Segments on the jittered (non-parallelogram) slave facets: the master
    // edges' images in the slave's natural coordinates are slightly curved
    // and the 3-point rule is exact to degree 2 only, so the moment carries
    // a quadrature error (measured 3.2e-7); the forces stay exact.
    let moment_tolerance = match integration {
        Integration::GaussPoints => 1e-10,
        Integration::Segments => 1e-6,
    };
    assert!(e_slave < 1e-10 && e_master < 1e-10 && e_moment < moment_tolerance);
    let r = resultants(&pair, &asm, 0);
    assert!((r.contact_normal_force() - f).abs() < 1e-10 * f);
    assert!(r.contact_shear_force() < 1e-12 * f);
    assert!((r.area - 1.2).abs() < 1e-10 * 1.2);
    assert!((max_penetration(&asm) - g).abs() < 1e-12);
}

/// Three separate 0.5 x 0.5 slave facets over a flat master: A presses by
/// 0.01 mm, B by 0.001 mm, C hovers 0.01 mm above (open, within reach).
fn three_patches() -> (ContactPair, Vec<[f64; 3]>) {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let mut x = Vec::new();
    let master = flat_grid(
        &mut x,
        [0.0, 0.0],
        [3.0, 2.0],
        [6, 4],
        0.0,
        true,
        0.0,
        &mut rng,
    );
    let mut faces = Vec::new();
    for (o, z) in [
        ([0.5, 0.5], -0.01),
        ([1.5, 0.5], -0.001),
        ([1.0, 1.2], 0.01),
    ] {
        faces.extend(flat_grid(&mut x, o, [0.5, 0.5], [1, 1], z, false, 0.0, &mut rng).faces);
    }
    (
        ContactPair::new(ContactSurface { faces }, master, 1.0, 1, 0),
        x,
    )
}

// Resultants on a synthetic configuration: slave moved by s = 0.005 mm in
// +x after a commit. A sticks (eps_T s = 0.1 < mu p = 0.4), B slips
// (0.1 > 0.04), C is open. Expected sums follow by hand; rounding: 1e-12.
#[test]
fn resultants_sum_forces_area_and_stick_fraction_on_a_chosen_body() {
    let (pair, x0) = three_patches();
    let prm = params(0.4);
    let mut states = pair.initial_states();
    let mut asm = ContactAssembly::default();
    evaluate(&pair, &x0, &states, &prm, &mut asm);
    commit(&pair, &x0, &mut states, &prm, &asm);
    let s = 0.005;
    let n_master = 35;
    let mut x = x0.clone();
    x.iter_mut().skip(n_master).for_each(|p| p[0] += s);
    evaluate(&pair, &x, &states, &prm, &mut asm);
    let top = resultants(&pair, &asm, 1);
    let (cn, cs) = (100.0 * 0.011 * 0.25, (0.1 + 0.04) * 0.25);
    assert!(norm(sub(top.normal_force, [0.0, 0.0, cn])) < 1e-12 * cn);
    assert!(norm(sub(top.tangential_force, [-cs, 0.0, 0.0])) < 1e-12 * cs);
    assert!((top.area - 0.5).abs() < 1e-12);
    assert_eq!((top.active_points, top.stick_points), (8, 4));
    assert_eq!(top.stick_fraction(), 0.5);
    let bottom = resultants(&pair, &asm, 0);
    assert!(norm(sub(bottom.normal_force, [0.0, 0.0, -cn])) < 1e-12 * cn);
    assert!(norm(sub(bottom.tangential_force, [cs, 0.0, 0.0])) < 1e-12 * cs);
    let both = top + bottom;
    assert!(norm(both.normal_force) < 1e-12 * cn && both.active_points == 16);
    for (p, res) in asm.points.iter().enumerate() {
        let expected = [ContactState::Stick, ContactState::Slip, ContactState::Open][p / 4];
        assert_eq!(res.output.state, expected, "point {p}");
        if p < 8 {
            assert!(norm(sub(res.output.slip_increment, [s, 0.0, 0.0])) < 1e-12);
        }
    }
}

// Commit: a slipping point's anchor moves so that the elastic gap equals the
// allowed one, so re-evaluating at the same positions gives the same
// traction with |t_trial| = mu p; a sticking anchor does not move. 1e-12.
#[test]
fn commit_moves_slipping_anchors_to_the_elastic_limit() {
    let (pair, x0) = three_patches();
    let prm = params(0.4);
    let mut states = pair.initial_states();
    let mut asm = ContactAssembly::default();
    evaluate(&pair, &x0, &states, &prm, &mut asm);
    commit(&pair, &x0, &mut states, &prm, &asm);
    let mut x = x0.clone();
    x.iter_mut().skip(35).for_each(|p| p[0] += 0.005);
    evaluate(&pair, &x, &states, &prm, &mut asm);
    let before: Vec<PointResult> = asm.points.clone();
    let old = states.clone();
    commit(&pair, &x, &mut states, &prm, &asm);
    evaluate(&pair, &x, &states, &prm, &mut asm);
    for p in 0..8 {
        let (b, a) = (&before[p].output, &asm.points[p].output);
        assert!(norm(sub(a.tangential_traction, b.tangential_traction)) < 1e-12);
        assert!(norm(a.slip_increment) < 1e-12);
        if p < 4 {
            assert_eq!(states[p].anchor, old[p].anchor);
        } else {
            let limit = 0.4 * a.pressure;
            assert!((norm(a.tangential_traction) - limit).abs() < 1e-12 * limit);
        }
    }
    // Uzawa: the multipliers take the pressures; C stays at zero.
    let change = update_multipliers(&mut states, &asm);
    assert!((change - 1.0).abs() < 1e-12);
    assert!((states[0].lambda_n - 1.0).abs() < 1e-12 && states[8].lambda_n == 0.0);
}

/// Dense global residual and tangent of a pair (test helper).
fn assemble(asm: &ContactAssembly, n_dofs: usize) -> (Vec<f64>, Vec<f64>) {
    assemble_contributions(&asm.contributions, n_dofs)
}

/// Dense global residual and tangent of contributions (test helper).
pub(super) fn assemble_contributions(
    contributions: &[PointContribution],
    n_dofs: usize,
) -> (Vec<f64>, Vec<f64>) {
    let (mut r, mut k) = (vec![0.0; n_dofs], vec![0.0; n_dofs * n_dofs]);
    for c in contributions {
        let nd = 3 * c.n_nodes;
        for a in 0..nd {
            let ga = 3 * c.nodes[a / 3] + a % 3;
            r[ga] += c.residual[a];
            for b in 0..nd {
                let gb = 3 * c.nodes[b / 3] + b % 3;
                k[ga * n_dofs + gb] += c.tangent_entry(a, b);
            }
        }
    }
    (r, k)
}

/// Relative Frobenius error of the dense tangent `k` (n x n, n = 3 x the
/// nodes of `x`) against central differences with step `h` of `residual`,
/// the dense residual as a function of the positions (test helper).
pub(super) fn central_difference_error(
    x: &[[f64; 3]],
    k: &[f64],
    h: f64,
    mut residual: impl FnMut(&[[f64; 3]]) -> Vec<f64>,
) -> f64 {
    let n = 3 * x.len();
    let (mut num, mut den) = (0.0, 0.0);
    for j in 0..n {
        let mut xp = x.to_vec();
        xp[j / 3][j % 3] += h;
        let rp = residual(&xp);
        xp[j / 3][j % 3] -= 2.0 * h;
        let rm = residual(&xp);
        for i in 0..n {
            let fd = (rp[i] - rm[i]) / (2.0 * h);
            num += (fd - k[i * n + j]).powi(2);
            den += k[i * n + j].powi(2);
        }
    }
    (num / den).sqrt()
}

// Global consistency: a curved slave patch pressed into a faceted cylinder,
// committed, then slid 0.05 mm along the axis (stick and slip mixed). The
// assembled tangent matches central differences (h = 1e-7) of the
// assembled residual over all dofs, relative Frobenius error below 1e-6
// (rounding ~1e-9, as in the kernel checks); states must not change.
fn cylinder_tangent_error(integration: Integration) -> f64 {
    let (master, mut x) = super::search::tests::cylinder(1.5, 3.0, 16, 4);
    let n_master = x.len();
    let (nt, nz, r) = (3, 3, 1.46);
    for j in 0..=nz {
        for i in 0..=nt {
            // Off the symmetric position: there master nodes map exactly
            // onto cell boundaries, where the clip is not differentiable.
            let t = -0.287 + 0.6 * i as f64 / nt as f64;
            x.push([r * t.cos(), r * t.sin(), 1.0 + j as f64 / nz as f64]);
        }
    }
    let id = |i: usize, j: usize| n_master + j * (nt + 1) + i;
    let mut faces = Vec::new();
    for j in 0..nz {
        for i in 0..nt {
            // Outward normal towards the cylinder axis (-radial).
            faces.push([id(i, j), id(i, j + 1), id(i + 1, j + 1), id(i + 1, j)]);
        }
    }
    let pair =
        ContactPair::new(ContactSurface { faces }, master, 0.5, 1, 0).with_integration(integration);
    let prm = params(0.4);
    let mut states = pair.initial_states();
    let mut asm = ContactAssembly::default();
    evaluate(&pair, &x, &states, &prm, &mut asm);
    commit(&pair, &x, &mut states, &prm, &asm);
    x.iter_mut().skip(n_master).for_each(|p| p[2] += 0.05);
    // As within a solver increment: facets and segment plan fixed.
    let mut assignment = Vec::new();
    assign(&pair, &x, &prm, &mut assignment);
    let mut plan = Vec::new();
    plan_segments(&pair, &x, &assignment, &mut plan);
    evaluate_assigned(&pair, &x, &states, &prm, &assignment, &plan, &mut asm);
    let st: Vec<ContactState> = asm.points.iter().map(|p| p.output.state).collect();
    let n_stick = st.iter().filter(|s| **s == ContactState::Stick).count();
    let n_slip = st.iter().filter(|s| **s == ContactState::Slip).count();
    assert!(n_stick > 0 && n_slip > 0, "stick {n_stick}, slip {n_slip}");
    let n = 3 * x.len();
    let (_, k) = assemble(&asm, n);
    let mut tmp = ContactAssembly::default();
    let e = central_difference_error(&x, &k, 1e-7, |xp| {
        evaluate_assigned(&pair, xp, &states, &prm, &assignment, &plan, &mut tmp);
        assert!(tmp
            .points
            .iter()
            .map(|p| p.output.state)
            .eq(st.iter().copied()));
        assemble(&tmp, n).0
    });
    let segs = asm.contributions.len();
    println!(
        "cylinder, {integration:?}: stick {n_stick} slip {n_slip}, {segs} contributions, \
         assembled tangent error {e:.2e}"
    );
    e
}

#[test]
fn assembled_tangent_matches_finite_differences_on_a_cylinder() {
    let e = cylinder_tangent_error(Integration::GaussPoints);
    assert!(e < 1e-6, "{e}");
}

// The same with segment integration: the cut is differentiated too (the
// segment points move with the nodes), so the tangent is exact to rounding.
#[test]
fn segment_tangent_matches_finite_differences_on_a_cylinder() {
    let e = cylinder_tangent_error(Integration::Segments);
    assert!(e < 1e-6, "{e}");
}

// A slave patch just off the edge of the master at the commit (no master
// facet within the edge tolerance), then slid 0.4 mm onto it: its points
// must enter with the tangential gap of that slide and slip, |t_T| = mu p
// against the slide (1e-12, rounding), not stick without friction.
#[test]
fn points_sliding_onto_the_master_from_beyond_its_edge_enter_slipping() {
    let mut rng = ChaCha8Rng::seed_from_u64(3);
    let mut x = Vec::new();
    let master = flat_grid(
        &mut x,
        [0.0, 0.0],
        [3.0, 2.0],
        [6, 4],
        0.0,
        true,
        0.0,
        &mut rng,
    );
    let n_master = x.len();
    let slave = flat_grid(
        &mut x,
        [3.1, 0.7],
        [0.5, 0.5],
        [1, 1],
        -0.01,
        false,
        0.0,
        &mut rng,
    );
    let pair = ContactPair::new(slave, master, 1.0, 1, 0);
    let prm = params(0.4);
    let mut states = pair.initial_states();
    let mut asm = ContactAssembly::default();
    evaluate(&pair, &x, &states, &prm, &mut asm);
    assert!(asm.points.iter().all(|p| p.master.is_none()));
    commit(&pair, &x, &mut states, &prm, &asm);
    assert!(states.iter().all(|s| s.anchor.is_some()));
    x.iter_mut().skip(n_master).for_each(|p| p[0] -= 0.4);
    evaluate(&pair, &x, &states, &prm, &mut asm);
    let on: Vec<&PointResult> = asm
        .points
        .iter()
        .filter(|p| p.output.pressure > 0.0)
        .collect();
    assert_eq!(on.len(), 2, "the two points now over the master");
    for p in on {
        let o = &p.output;
        assert_eq!(o.state, ContactState::Slip);
        let limit = 0.4 * o.pressure;
        assert!(
            (o.tangential_traction[0] - limit).abs() < 1e-12 * limit,
            "{:?}",
            o.tangential_traction
        );
        assert!(o.tangential_traction[1].abs() < 1e-12 * limit);
    }
}
