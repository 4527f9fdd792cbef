//! The parameters of one simulation job, as users write them in sweep specs
//! and as `spp simulate` takes them (names with underscores, same units:
//! mm, MPa, mm/s, J/m^2), with the validity ranges of SPEC section 1.

use serde::{Deserialize, Serialize};
use spp_solver::contact::law::Adhesion;
use spp_solver::mesh::SppGeometry;
use spp_solver::spp::{SppParams, MAX_INCREMENT};
use utoipa::ToSchema;

/// One job's physical and numerical parameters, every one optional (the
/// defaults shown), each within its range (else 422 `invalid_params`).
/// Unknown fields are rejected.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize, ToSchema)]
#[serde(deny_unknown_fields, default)]
#[schema(default)]
pub struct JobParams {
    /// Lateral overlap l_x = 1 - dx/(2R), in (0, 1].
    pub lx: f64,
    /// Height of contact H_c (mm), in (0, pillar_height].
    pub hc: f64,
    /// Coulomb friction coefficient, in [0, 2].
    pub mu: f64,
    /// Shear modulus G (MPa), in [0.001, 1000].
    pub shear_modulus: f64,
    /// K / G, in [2, 10000].
    pub bulk_ratio: f64,
    /// Element size s (mm) in and near the pillars, in [0.1, 1].
    pub mesh_size: f64,
    /// Largest substrate element, reached at the block edges (mm), in
    /// [mesh_size, 3].
    pub substrate_element: f64,
    /// Pillar height L (mm), in [1, 20].
    pub pillar_height: f64,
    /// Driver travel (mm), in [0.001, 50]; null = automatic (the run stops
    /// after separation).
    pub u_max: Option<f64>,
    /// Driving speed (mm/s), in [0.001, 100].
    pub speed: f64,
    /// Work of adhesion W (J/m^2), in [0, 10]; null or 0 = no adhesion.
    pub adhesion_work: Option<f64>,
    /// Range of adhesion delta (mm), in [0.001, 1].
    pub adhesion_range: f64,
    /// Interfacial shear strength tau0 (MPa), in [0, 10].
    pub shear_strength: f64,
    /// Contact of each pillar tip with the opposite substrate.
    pub tip_contact: bool,
    /// Finish at the first increment inside the snap (kinetic energy above
    /// [`SNAP_KINETIC_ENERGY`] while the shear force has fallen below
    /// [`SNAP_DROP`] of its peak, a peak above [`SNAP_MIN_PEAK`] G R^2),
    /// before the slow dynamic snap runs its course: for
    /// runs that only need the quasi-static part (the discrepancy workflow,
    /// `spp synth`). Omitted from the JSON when false, so the content hashes
    /// of jobs without it are those of earlier versions.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub stop_at_snap: bool,
    /// Largest increment of driver travel (mm), in [0.001, 1]: halve it to
    /// check that a result does not depend on the increments (the snap is
    /// passed with far smaller ones in any case). Omitted from the JSON at
    /// its default, so the content hashes of jobs that leave it are those
    /// of earlier versions.
    #[serde(skip_serializing_if = "is_default_increment")]
    pub max_increment: f64,
}

fn is_default_increment(v: &f64) -> bool {
    *v == MAX_INCREMENT
}

/// Kinetic energy (N mm) of a dynamic event: quasi-static increments stay
/// below 1e-7 (measured, coarse mesh, l_x = 1), a snap reaches about 0.2.
pub const SNAP_KINETIC_ENERGY: f64 = 1e-6;
/// The snap has begun once the shear force is below this fraction of its
/// peak in a dynamic increment (about 8 increments into the snap at
/// l_x = 0.5, H_c = 2.8: measured). Not closer to 1: dynamic events with
/// the force a little below its running peak also occur mid-curve
/// (measured with a variant of the adhesion law that acts only after
/// first contact, l_x = 0.75, H_c = 2.8, mu = 0.4, W = 1.5 J/m^2: at
/// u = 1.50 mm, F_s at 0.998 of its peak, after which the force rises on).
pub const SNAP_DROP: f64 = 0.95;
/// ... of a peak above this multiple of G R^2 (adhesive jump-in at first
/// contact is dynamic too, at forces near zero: measured, W = 1 J/m^2,
/// l_x = 0.5).
pub const SNAP_MIN_PEAK: f64 = 0.02;

/// Whether the snap has begun at an increment (see `JobParams::stop_at_snap`):
/// kinetic energy (N mm), shear force and its peak so far (N), force scale
/// G R^2 (N).
pub fn snap_begun(kinetic_energy: f64, shear: f64, peak_shear: f64, force_scale: f64) -> bool {
    kinetic_energy > SNAP_KINETIC_ENERGY
        && peak_shear > SNAP_MIN_PEAK * force_scale
        && shear < SNAP_DROP * peak_shear
}

impl Default for JobParams {
    fn default() -> Self {
        JobParams {
            lx: 1.0,
            hc: 2.8,
            mu: 0.4,
            shear_modulus: 0.65,
            bulk_ratio: 100.0,
            mesh_size: 0.5,
            substrate_element: 1.0,
            pillar_height: 4.8,
            u_max: None,
            speed: 0.2,
            adhesion_work: None,
            adhesion_range: 0.05,
            shear_strength: 0.0,
            tip_contact: false,
            stop_at_snap: false,
            max_increment: MAX_INCREMENT,
        }
    }
}

/// Lower ends of the ranges that would otherwise be open at 0: values
/// next to 0 pass a `> 0` check and then break the solve (measured, coarse
/// mesh: `speed: 5e-324` and `u_max: 1e-300` make the time u / v or the
/// step infinite, residual NaN; `shear_modulus: 1e-300` and
/// `adhesion_range: 1e-300` stall the line search), while these minimums
/// solve. They lie far below any experiment: 1 um/s, 1 um of travel, 1 kPa
/// (the softest gels), 1 um of adhesion range.
pub const MIN_SPEED: f64 = 1e-3;
pub const MIN_TRAVEL: f64 = 1e-3;
pub const MIN_SHEAR_MODULUS: f64 = 1e-3;
pub const MIN_ADHESION_RANGE: f64 = 1e-3;

/// A field outside its allowed range.
#[derive(Clone, Debug, PartialEq, Serialize, thiserror::Error)]
#[error("{field} = {value} is outside the allowed range {allowed}")]
pub struct FieldError {
    pub field: &'static str,
    pub value: f64,
    pub allowed: String,
}

fn check(
    field: &'static str,
    value: f64,
    ok: bool,
    allowed: impl Into<String>,
) -> Result<(), FieldError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(FieldError {
            field,
            value,
            allowed: allowed.into(),
        })
    }
}

impl JobParams {
    /// Checks every field against SPEC section 1 and the solver's limits;
    /// returns all offending fields.
    pub fn validate(&self) -> Result<(), Vec<FieldError>> {
        let l = self.pillar_height;
        let checks = [
            check("pillar_height", l, (1.0..=20.0).contains(&l), "[1, 20] mm"),
            check("lx", self.lx, self.lx > 0.0 && self.lx <= 1.0, "(0, 1] (l_x <= 0: the pillars never touch)"),
            check("hc", self.hc, self.hc > 0.0 && self.hc <= l, format!("(0, {l}] mm = (0, pillar_height] (H_c <= 0: the pillars never touch; H_c > L: they would pierce the substrates)")),
            check("mu", self.mu, (0.0..=2.0).contains(&self.mu), "[0, 2]"),
            check("shear_modulus", self.shear_modulus, (MIN_SHEAR_MODULUS..=1e3).contains(&self.shear_modulus), "[0.001, 1000] MPa"),
            check("bulk_ratio", self.bulk_ratio, (2.0..=1e4).contains(&self.bulk_ratio), "[2, 10000]"),
            check("mesh_size", self.mesh_size, (0.1..=1.0).contains(&self.mesh_size), "[0.1, 1] mm"),
            check("substrate_element", self.substrate_element, (self.mesh_size..=3.0).contains(&self.substrate_element), "[mesh_size, 3] mm"),
            check("u_max", self.u_max.unwrap_or(1.0), self.u_max.is_none_or(|u| (MIN_TRAVEL..=50.0).contains(&u)), "[0.001, 50] mm or null (automatic)"),
            check("speed", self.speed, (MIN_SPEED..=100.0).contains(&self.speed), "[0.001, 100] mm/s"),
            check("adhesion_work", self.adhesion_work.unwrap_or(0.0), self.adhesion_work.is_none_or(|w| (0.0..=10.0).contains(&w)), "[0, 10] J/m^2 or null"),
            check("adhesion_range", self.adhesion_range, (MIN_ADHESION_RANGE..=1.0).contains(&self.adhesion_range), "[0.001, 1] mm"),
            check("shear_strength", self.shear_strength, (0.0..=10.0).contains(&self.shear_strength), "[0, 10] MPa"),
            check("max_increment", self.max_increment, (MIN_TRAVEL..=1.0).contains(&self.max_increment), "[0.001, 1] mm"),
        ];
        let errors: Vec<FieldError> = checks.into_iter().filter_map(Result::err).collect();
        if errors.is_empty() {
            Ok(())
        } else {
            Err(errors)
        }
    }

    /// The same job with every `-0.0` written as `0.0`: equal values give
    /// equal JSON and so equal content hashes (`mu: -0.0` reuses the
    /// result of `mu: 0`).
    pub fn normalized(mut self) -> JobParams {
        // x + 0.0 is x for every x but -0.0, which becomes +0.0 (IEEE 754).
        let zero = |x: &mut f64| *x += 0.0;
        for x in [
            &mut self.lx,
            &mut self.hc,
            &mut self.mu,
            &mut self.shear_modulus,
            &mut self.bulk_ratio,
            &mut self.mesh_size,
            &mut self.substrate_element,
            &mut self.pillar_height,
            &mut self.speed,
            &mut self.adhesion_range,
            &mut self.shear_strength,
        ] {
            zero(x);
        }
        for x in [&mut self.u_max, &mut self.adhesion_work]
            .into_iter()
            .flatten()
        {
            zero(x);
        }
        self
    }

    /// The solver's parameters for this job with `threads` solver threads.
    pub fn to_spp(&self, threads: usize) -> SppParams {
        SppParams {
            geometry: SppGeometry {
                lateral_overlap: self.lx,
                height_of_contact: self.hc,
                mesh_size: self.mesh_size,
                max_substrate_element: self.substrate_element,
                pillar_height: self.pillar_height,
                ..SppGeometry::default()
            },
            shear_modulus: self.shear_modulus,
            bulk_ratio: self.bulk_ratio,
            friction_coefficient: self.mu,
            u_max: self.u_max,
            speed: self.speed,
            tip_contact: self.tip_contact,
            shear_strength: self.shear_strength,
            // 1 J/m^2 = 1e-3 N/mm.
            adhesion: self.adhesion_work.filter(|&w| w > 0.0).map(|w| Adhesion {
                work: 1e-3 * w,
                range: self.adhesion_range,
            }),
            max_increment: self.max_increment,
            threads,
            ..SppParams::default()
        }
    }

    /// Canonical JSON (field order fixed), for content hashes and files.
    pub fn to_json(&self) -> String {
        serde_json::to_string(self).expect("parameters serialize")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // The snap has begun in a dynamic increment whose shear force has
    // fallen 5% below a real peak: not while quasi-static, not in a dynamic
    // event near the peak (mid-curve events), not in an adhesive jump-in
    // at first contact (forces near zero). G R^2 = 1.4625 N.
    #[test]
    fn snap_begins_in_a_dynamic_increment_well_below_the_peak() {
        let scale = 0.65 * 1.5 * 1.5;
        assert!(!snap_begun(2.3e-7, 0.37, 0.4004, scale));
        assert!(snap_begun(3.2e-3, 0.37, 0.4004, scale));
        assert!(!snap_begun(3.5e-6, 0.2288, 0.2292, scale));
        assert!(!snap_begun(2.7e-4, -4e-4, 8e-7, scale));
    }

    #[test]
    fn defaults_are_valid_and_bad_fields_are_named_with_their_range() {
        assert!(JobParams::default().validate().is_ok());
        let bad = JobParams {
            hc: 5.0,
            lx: 0.0,
            ..JobParams::default()
        };
        let errs = bad.validate().unwrap_err();
        let fields: Vec<_> = errs.iter().map(|e| e.field).collect();
        assert_eq!(fields, vec!["lx", "hc"]);
        assert!(errs[1]
            .to_string()
            .contains("hc = 5 is outside the allowed range (0, 4.8]"));
    }

    #[test]
    fn values_next_to_zero_are_refused_at_their_minimum() {
        let tiny = JobParams {
            speed: 5e-324,
            u_max: Some(1e-300),
            shear_modulus: 1e-300,
            adhesion_range: 1e-300,
            ..JobParams::default()
        };
        let errs = tiny.validate().unwrap_err();
        let fields: Vec<_> = errs.iter().map(|e| e.field).collect();
        assert_eq!(
            fields,
            ["shear_modulus", "u_max", "speed", "adhesion_range"]
        );
        let least = JobParams {
            speed: MIN_SPEED,
            u_max: Some(MIN_TRAVEL),
            shear_modulus: MIN_SHEAR_MODULUS,
            adhesion_range: MIN_ADHESION_RANGE,
            ..JobParams::default()
        };
        assert!(least.validate().is_ok());
    }

    #[test]
    fn negative_zero_is_written_as_zero() {
        let p = JobParams {
            mu: -0.0,
            shear_strength: -0.0,
            adhesion_work: Some(-0.0),
            ..JobParams::default()
        };
        let zero = JobParams {
            mu: 0.0,
            shear_strength: 0.0,
            adhesion_work: Some(0.0),
            ..JobParams::default()
        };
        assert_ne!(p.to_json(), zero.to_json(), "serde keeps the sign");
        assert_eq!(p.normalized().to_json(), zero.to_json());
    }

    // The default increment leaves the JSON (and so the content hash) as
    // it was without the field; another one is written, reaches the
    // solver, and is refused outside its range.
    #[test]
    fn max_increment_is_written_only_when_it_is_not_the_default() {
        let default = JobParams::default();
        assert!(!default.to_json().contains("max_increment"));
        let halved = JobParams {
            max_increment: 0.1,
            ..JobParams::default()
        };
        assert!(halved.to_json().contains(r#""max_increment":0.1"#));
        assert_eq!(halved.to_spp(1).max_increment, 0.1);
        let back: JobParams = serde_json::from_str(&halved.to_json()).unwrap();
        assert_eq!(back, halved);
        for bad in [0.0, 1e-4, 1.5] {
            let p = JobParams {
                max_increment: bad,
                ..JobParams::default()
            };
            let errs = p.validate().unwrap_err();
            assert_eq!(errs[0].field, "max_increment", "{bad}");
        }
    }

    #[test]
    fn unknown_fields_are_rejected_and_missing_ones_default() {
        let p: JobParams = serde_json::from_str(r#"{"lx": 0.5, "hc": 1.8}"#).unwrap();
        assert_eq!((p.lx, p.hc, p.mu), (0.5, 1.8, 0.4));
        let e = serde_json::from_str::<JobParams>(r#"{"lx": 0.5, "friction": 0.3}"#).unwrap_err();
        assert!(e.to_string().contains("unknown field `friction`"), "{e}");
    }
}
