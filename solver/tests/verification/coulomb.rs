//! Coulomb sliding (SPEC 7): a 0.6 x 0.6 x 0.3 mm block pressed 0.01 mm
//! into a 1.0 x 1.5 x 0.3 mm flat block (stage 1), then its top face slid
//! 0.25 mm along y with the press held (stage 2), far beyond the stick limit
//! (mu p / eps_T plus the shear of the blocks: about 5 microns). In steady
//! sliding the tangential force is mu N and CS/CN = mu.
//!
//! The block slides off the base's mesh lines and over base facets that
//! were beyond its edge at the previous commit: those points must enter
//! slipping (see `contact::commit`), else CS/CN dips to 0.87-0.94 mu in
//! every increment in which a row of base points comes under the block.

use std::time::Instant;

use super::common::{contact_newton, coulomb, pressed_block_on_flat, solve_lu};
use spp_solver::material::NeoHooke;
use spp_solver::nonlinear::{Control, IncrementReport, IncrementSettings, NewtonSettings};
use spp_solver::problem::Problem;

/// Prescribed slide of stage 2 (mm).
const SLIDE: f64 = 0.25;
/// Steady sliding from here (mm): ten times the stick-limit displacement,
/// once the slip directions have turned from the radial ones the press left.
const STEADY: f64 = 0.05;

/// One full-slip increment of the slide.
struct Row {
    /// Slide of the top face (mm).
    slide: f64,
    /// Tangential reaction / (mu N).
    force: f64,
    /// CS/CN / mu.
    ratio: f64,
    /// CS (N) and the friction energy dissipated so far (N mm).
    cs: f64,
    friction_energy: f64,
}

fn slide(mu: f64) -> Vec<Row> {
    // Penalties 50 E / h (normal and tangential): penetration p / eps_N is
    // about 3e-5 mm, 0.3% of the press; it does not enter Coulomb's ratio.
    let (mut p, u, top) = pressed_block_on_flat(|eps| coulomb(eps, eps, mu).law, SLIDE);
    let mut out = Vec::new();
    let mut penetration: f64 = 0.0;
    let mut obs = |p: &Problem<NeoHooke>, _: &[f64], r: &IncrementReport| {
        let c = p.contact.as_ref().unwrap();
        let res = c.resultants_on(1);
        let reaction = p.resultant(&top);
        penetration = penetration.max(c.max_penetration());
        if res.active_points > 0 && res.stick_points == 0 {
            let ratio = res.contact_shear_force() / res.contact_normal_force();
            out.push(Row {
                slide: SLIDE * r.load_factor,
                force: reaction[1].abs() / (mu * reaction[2].abs()),
                ratio: ratio / mu,
                cs: res.contact_shear_force(),
                friction_energy: c.friction_energy,
            });
        }
        Control::Continue
    };
    let inc = IncrementSettings {
        initial_step: 0.02,
        max_step: 0.25,
        easy_iterations: 8,
        ..Default::default()
    };
    // A floor of 1e-7 N (3e-6 of N): a base Gauss point that the punch edge
    // passes over can leave the residual chattering near 5e-8 N, far below
    // anything the 0.5% comparison can see.
    let newton = NewtonSettings {
        absolute_force_tolerance: 1e-7,
        ..contact_newton()
    };
    solve_lu(&mut p, u, newton, inc, &mut obs);
    eprintln!("coulomb mu = {mu}: largest penetration {penetration:.2e} mm (press 0.01 mm)");
    out
}

#[test]
fn block_slid_far_beyond_the_stick_limit_carries_mu_times_the_normal_force() {
    for mu in [0.2, 0.6] {
        let t = Instant::now();
        let rows = slide(mu);
        for r in &rows {
            eprintln!(
                "  slide {:.3} mm: Q / (mu N) = {:.5}, CS / CN / mu = {:.6}, friction energy {:.5e} N mm",
                r.slide, r.force, r.ratio, r.friction_energy
            );
        }
        eprintln!(
            "coulomb mu = {mu}: {} full-slip increments, {:.1} s",
            rows.len(),
            t.elapsed().as_secs_f64()
        );
        let steady: Vec<_> = rows.into_iter().filter(|r| r.slide >= STEADY).collect();
        assert!(
            steady.len() >= 3,
            "steady full slip in only {} increments",
            steady.len()
        );
        // Required: in steady sliding every point slides as far as the top
        // face, so over the steady stretch the return map dissipates the
        // integral of CS ds within 1% (per increment the ratio swings by
        // 2%, with the blocks' shear as the block crosses mesh lines).
        // Without the dissipation the ratio is 0.
        let work: f64 = steady
            .windows(2)
            .map(|w| 0.5 * (w[0].cs + w[1].cs) * (w[1].slide - w[0].slide))
            .sum();
        let (first, last) = (&steady[0], &steady[steady.len() - 1]);
        let ratio = (last.friction_energy - first.friction_energy) / work;
        eprintln!(
            "coulomb mu = {mu}: friction dissipation / integral CS ds = {ratio:.5} over {:.3}..{:.3} mm",
            first.slide, last.slide
        );
        assert!((ratio - 1.0).abs() < 0.01, "dissipation / work = {ratio}");
        for Row {
            slide: s,
            force,
            ratio,
            ..
        } in steady
        {
            // Required: the reaction is mu N within 2% (tilted normals
            // of the deformed surface and the block's tilt move a little of the
            // normal force into y).
            assert!(
                (force - 1.0).abs() < 0.02,
                "slide {s}: Q / (mu N) = {force}"
            );
            // Required: CS/CN = mu within 0.5% (every point slips; only
            // the spread of slip directions lowers |sum t_T| below mu sum p).
            assert!(
                (ratio - 1.0).abs() < 0.005,
                "slide {s}: CS / CN / mu = {ratio}"
            );
        }
    }
}
