//! Resultants of a contact pair: the paper's CN and CS (SPEC 3).
//!
//! A slave point of weight w (pair weight x Gauss weight x current area,
//! mm^2) carrying the traction t = t_N n_m + t_T (MPa) on the slave body
//! exerts the force w t (N) on the slave body and -w t on the master body.
//! Summed over the points of a pair, for a chosen body:
//!
//!   CN-vector = sum (+/-) w t_N n_m,   CS-vector = sum (+/-) w t_T,
//!
//! CN = |CN-vector|, CS = |CS-vector|. With segments, w is the covered part
//! of the point's cell ([`super::segments`]), the area its force is spread
//! over. The contact area is the sum of w over the points with compressive
//! pressure p > 0; because w includes the pair
//! weight, the two halves of a two-half-pass treatment add up (to the mean
//! of the two surfaces' areas), like the forces. Resultants of several pairs
//! add with `+`.

use std::ops::Add;

use super::dual::{norm, scale};
use super::law::ContactState;
use super::{ContactAssembly, ContactPair};

/// Summed contact forces and contact statistics on one body.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactResultants {
    /// Resultant normal contact force on the body (N).
    pub normal_force: [f64; 3],
    /// Resultant tangential (friction) force on the body (N).
    pub tangential_force: [f64; 3],
    /// Contact area, sum of weights of points with p > 0 (mm^2).
    pub area: f64,
    /// Points with p > 0.
    pub active_points: usize,
    /// Active points that stick.
    pub stick_points: usize,
}

impl ContactResultants {
    /// CN, magnitude of the resultant normal force (N).
    pub fn contact_normal_force(&self) -> f64 {
        norm(self.normal_force)
    }
    /// CS, magnitude of the resultant tangential force (N).
    pub fn contact_shear_force(&self) -> f64 {
        norm(self.tangential_force)
    }
    /// Fraction of active points that stick (0 without contact).
    pub fn stick_fraction(&self) -> f64 {
        if self.active_points == 0 {
            0.0
        } else {
            self.stick_points as f64 / self.active_points as f64
        }
    }
}

impl Add for ContactResultants {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        let v = |a: [f64; 3], b: [f64; 3]| [a[0] + b[0], a[1] + b[1], a[2] + b[2]];
        Self {
            normal_force: v(self.normal_force, o.normal_force),
            tangential_force: v(self.tangential_force, o.tangential_force),
            area: self.area + o.area,
            active_points: self.active_points + o.active_points,
            stick_points: self.stick_points + o.stick_points,
        }
    }
}

/// Resultants on `body` of the points of `pair` evaluated into `assembly`.
/// A body that is neither the slave nor the master body gets zero forces
/// (area and counts are those of the pair).
pub fn resultants(pair: &ContactPair, assembly: &ContactAssembly, body: u8) -> ContactResultants {
    let sign = if body == pair.slave_body {
        1.0
    } else if body == pair.master_body {
        -1.0
    } else {
        0.0
    };
    let mut r = ContactResultants::default();
    for res in &assembly.points {
        let o = &res.output;
        let f_n = scale(sign * o.weight * o.normal_traction, o.normal);
        let f_t = scale(sign * o.weight, o.tangential_traction);
        for i in 0..3 {
            r.normal_force[i] += f_n[i];
            r.tangential_force[i] += f_t[i];
        }
        if o.pressure > 0.0 {
            r.area += o.weight;
            r.active_points += 1;
            r.stick_points += usize::from(o.state == ContactState::Stick);
        }
    }
    r
}
