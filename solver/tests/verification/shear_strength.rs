//! Interfacial shear strength (SPEC 6): with |t_T| <= mu p + tau0 where the
//! surfaces press, a block in steady sliding carries Q = mu N + tau0 A,
//! A the pressed contact area. The set-up is the Coulomb test's
//! ([`super::coulomb`]): a 0.6 x 0.6 x 0.3 mm block pressed 0.01 mm into a
//! 1.0 x 1.5 x 0.3 mm flat with non-matching meshes, then slid 0.25 mm along
//! y, here with mu = 0.2 and tau0 = 0.01 MPa (tau0 A is about 0.8 mu N, so
//! a law that dropped either term fails by far more than the tolerance).

use std::time::Instant;

use super::common::{contact_newton, pressed_block_on_flat, solve_lu};
use spp_solver::contact::law::InterfaceLaw;
use spp_solver::material::NeoHooke;
use spp_solver::nonlinear::{Control, IncrementReport, IncrementSettings, NewtonSettings};
use spp_solver::problem::Problem;

const MU: f64 = 0.2;
/// tau0 (MPa).
const TAU0: f64 = 0.01;
const SLIDE: f64 = 0.25;
/// Steady sliding from here (mm), as in the Coulomb test.
const STEADY: f64 = 0.05;

#[test]
fn shear_strength_adds_tau0_times_the_contact_area_to_the_sliding_force() {
    let t = Instant::now();
    let (mut p, u, top) = pressed_block_on_flat(
        |eps| InterfaceLaw {
            penalty_normal: eps,
            penalty_tangential: eps,
            friction_coefficient: MU,
            shear_strength: TAU0,
            adhesion: None,
        },
        SLIDE,
    );
    // Per full-slip increment: (slide, Q / (mu N + tau0 A), CS / (mu CN +
    // tau0 A), tau0 A / (mu N)).
    let mut rows: Vec<(f64, f64, f64, f64)> = Vec::new();
    let mut obs = |p: &Problem<NeoHooke>, _: &[f64], r: &IncrementReport| {
        let res = p.contact.as_ref().unwrap().resultants_on(1);
        let reaction = p.resultant(&top);
        if res.active_points > 0 && res.stick_points == 0 {
            let shear = TAU0 * res.area;
            rows.push((
                SLIDE * r.load_factor,
                reaction[1].abs() / (MU * reaction[2].abs() + shear),
                res.contact_shear_force() / (MU * res.contact_normal_force() + shear),
                shear / (MU * reaction[2].abs()),
            ));
        }
        Control::Continue
    };
    let inc = IncrementSettings {
        initial_step: 0.02,
        max_step: 0.25,
        easy_iterations: 8,
        ..Default::default()
    };
    let newton = NewtonSettings {
        absolute_force_tolerance: 1e-7,
        ..contact_newton()
    };
    solve_lu(&mut p, u, newton, inc, &mut obs);
    for (s, q, cs, share) in &rows {
        eprintln!(
            "shear strength: slide {s:.3} mm: Q / (mu N + tau0 A) = {q:.5}, \
             CS / (mu CN + tau0 A) = {cs:.5}, tau0 A / (mu N) = {share:.3}"
        );
    }
    eprintln!(
        "shear strength: {} full-slip increments, {:.1} s",
        rows.len(),
        t.elapsed().as_secs_f64()
    );
    let steady: Vec<_> = rows.into_iter().filter(|r| r.0 >= STEADY).collect();
    assert!(
        steady.len() >= 3,
        "steady full slip in {} increments",
        steady.len()
    );
    for (s, q, cs, share) in steady {
        // The Coulomb test's tolerances and reasons: 2% on the reaction
        // (tilted normals move a little normal force into y), 0.5% on the
        // contact resultant (only the spread of slip directions lowers
        // |sum t_T| below its limit).
        assert!(
            (q - 1.0).abs() < 0.02,
            "slide {s}: Q / (mu N + tau0 A) = {q}"
        );
        assert!(
            (cs - 1.0).abs() < 0.005,
            "slide {s}: CS / (mu CN + tau0 A) = {cs}"
        );
        assert!(
            share > 0.5,
            "tau0 A is only {share} mu N: the test would not see it"
        );
    }
}
