//! The energy balance of an SPP run: the driver's work against what the
//! bodies store (strain, interface springs, kinetic energy) and what is
//! dissipated (friction, damping, the time integrator), each computed by
//! its own route: the driver work from the reaction, the strain energy from
//! the hyperelastic energy function, the interface energy from the penalty
//! and adhesive potentials, friction from the return map's slip.
//!
//! Measured on the coarse l_x 1, H_c 2.8, mu 0.4 run (0.2 mm increments):
//! before the snap the balance closes to 0.14% of the driver work (its
//! error is first order in the increment, from the friction law's
//! end-of-increment traction: 2.6e-3 N mm at u = 3 mm, 1.25e-3 with 0.1 mm
//! increments); after the pillars part, the ringing body's strain and
//! kinetic energy go into damping and the integrator's dissipation to
//! 0.01% (bounded at 0.05%). In between, the increments where the snapping tip strikes the
//! other pillar lose 12% of the driver work (0.55 of 4.30 N mm; 10% with
//! 0.1 mm increments): the contact forces at the end of such an increment
//! act over its whole travel, so they do more work than the penalty stores
//! and the friction dissipates - an impact loss of backward Euler with
//! penalty contact, bounded below as a guard.

use spp_solver::spp::record::IncrementRecord;

/// What the driver's work has not gone into (N mm).
fn unaccounted(r: &IncrementRecord) -> f64 {
    r.unaccounted_energy()
}

/// Kinetic energy (N mm) that marks the snap (a quasi-static step's is
/// 1e-7 or less).
const SNAPPING: f64 = 1e-5;

pub fn check_the_balance(r: &[IncrementRecord]) {
    let snap = r
        .iter()
        .position(|x| x.kinetic_energy > SNAPPING)
        .expect("the run snaps");
    let w_snap = r[snap - 1].driver_work;
    let before = r[..snap]
        .iter()
        .map(|x| unaccounted(x).abs())
        .fold(0.0, f64::max);
    eprintln!(
        "energy: driver work {w_snap:.4} N mm at the snap, friction {:.4}, largest imbalance before it {before:.3e} N mm",
        r[snap - 1].friction_energy
    );
    assert!(
        before < 2.5e-3 * w_snap,
        "quasi-static balance off by {before:.3e} N mm of {w_snap:.4}"
    );
    // The issue-level bound: 1% of the work done so far, from 2 mm after
    // first contact (the friction law's first-order error is largest
    // relative to the work at the onset of contact).
    let u0 = r.iter().find(|x| x.n_contact > 0).expect("contact").u;
    for x in r[..snap].iter().filter(|x| x.u > u0 + 2.0) {
        let e = unaccounted(x);
        assert!(
            e.abs() < 1e-2 * x.driver_work,
            "u = {:.3} mm: {e:.3e} N mm unaccounted of {:.4}",
            x.u,
            x.driver_work
        );
    }
    // The ringing after the last contact: nothing enters or leaves.
    let last_contact = r.iter().rposition(|x| x.n_contact > 0).expect("contact");
    let ringing = &r[last_contact + 1..];
    let w = r.last().expect("records").driver_work;
    let drift = unaccounted(ringing.last().expect("a ringing stretch")) - unaccounted(&ringing[0]);
    let strain_released = ringing[0].strain_energy - ringing.last().unwrap().strain_energy;
    eprintln!(
        "energy: ringing releases {strain_released:.4} N mm of strain energy, the balance drifts {drift:.3e}; the snap's impacts lose {:.4} of {w:.4} N mm",
        unaccounted(&ringing[0])
    );
    assert!(
        strain_released > 0.1 * w,
        "the ringing stretch holds energy"
    );
    assert!(
        drift.abs() < 5e-4 * w,
        "ringing balance drifts by {drift:.3e}"
    );
    assert!(
        unaccounted(&ringing[0]) < 0.15 * w,
        "the snap loses more than 15% of the driver work"
    );
}
