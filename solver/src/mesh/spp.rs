//! The single-pillar-pair (SPP) geometry and its two-body hex mesh
//! (`SPEC.md` sections 1 and 2). Units: mm.
//!
//! Bottom body (body 0): substrate block z in [-T, 0] (T = 9), 15 x 15,
//! centred on its pillar axis x = -dx/2, y = 0; pillar of radius R standing
//! on z = 0 up to z = L. Top body (body 1): the mirror image z -> g - z with
//! g = 2L - H_c, so its block is z in [g, g + T] and its pillar hangs down to
//! z = L - H_c; its axis is at x = +dx/2, y = y0. Here dx = 2R (1 - l_x).
//!
//! Discretisation with mesh size s: an O-grid disc with n = max(2,
//! round(pi R / (2 s))) core divisions (arc spacing pi R / (2n) on the
//! circle) and m = max(1, round(w / s)) ring divisions (w the mean ring
//! width); substrate rings out to the square of half-width a = min(2R,
//! n h_max / 2) (n is raised if that leaves a < 1.3 R), then Cartesian bands
//! graded to at most h_max at the block edges; substrate layers graded in z
//! from s at the junction to at most DEPTH_ELEMENT_FACTOR h_max; pillar
//! layers uniform, about s.

use super::body::extrude;
use super::grading::{graded, uniform};

/// Substrate layers grow in depth from s to this multiple of the largest
/// in-plane substrate element. Deep in the block the strains are small and
/// smooth; at s = 0.5 this halves the layers (31,584 to 19,488 dofs) and
/// moves the force at u = 3 mm by +0.2% (BENCHMARKS.md).
pub const DEPTH_ELEMENT_FACTOR: f64 = 3.0;
use super::section::{substrate_section, SubstrateLayout, CORE_BULGE, CORE_HALF_WIDTH};
use super::Mesh;

/// Dimensions of the SPP model (mm). `Default` is the paper's geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SppGeometry {
    /// Pillar radius R.
    pub radius: f64,
    /// Pillar height L.
    pub pillar_height: f64,
    /// Height of contact H_c (vertical overlap of the pillars).
    pub height_of_contact: f64,
    /// Lateral overlap l_x = 1 - dx / (2R).
    pub lateral_overlap: f64,
    /// Starting y of the top pillar axis; `None`: just apart,
    /// y0 = -(sqrt(4R^2 - dx^2) + 0.1).
    pub initial_offset_y: Option<f64>,
    /// Substrate block extent in x.
    pub substrate_width: f64,
    /// Substrate block extent in y.
    pub substrate_length: f64,
    /// Substrate block thickness T (z).
    pub substrate_thickness: f64,
    /// Element size s in the pillars and next to them.
    pub mesh_size: f64,
    /// Largest substrate element, reached at the block edges.
    pub max_substrate_element: f64,
}

impl Default for SppGeometry {
    fn default() -> Self {
        SppGeometry {
            radius: 1.5,
            pillar_height: 4.8,
            height_of_contact: 2.8,
            lateral_overlap: 1.0,
            initial_offset_y: None,
            substrate_width: 15.0,
            substrate_length: 15.0,
            substrate_thickness: 9.0,
            mesh_size: 0.3,
            max_substrate_element: 1.0,
        }
    }
}

/// Why a geometry cannot be meshed. Every variant carries the numbers.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum MeshError {
    #[error(
        "the pillars never touch: height of contact {height_of_contact} mm and lateral \
         overlap {lateral_overlap} must both be positive; nothing to simulate"
    )]
    NoContact {
        height_of_contact: f64,
        lateral_overlap: f64,
    },
    #[error(
        "height of contact {height_of_contact} mm exceeds the pillar height \
         {pillar_height} mm: the pillars would pierce the substrates"
    )]
    PillarsPierceSubstrates {
        height_of_contact: f64,
        pillar_height: f64,
    },
    #[error("lateral overlap {lateral_overlap} exceeds 1 (the axes would cross over)")]
    LateralOverlapTooLarge { lateral_overlap: f64 },
    #[error("mesh size {mesh_size} mm must be positive")]
    NonPositiveMeshSize { mesh_size: f64 },
    #[error(
        "mesh size {mesh_size} mm is too large for at least 2 elements across the \
         pillar of radius {radius} mm (need s <= R)"
    )]
    MeshSizeTooLarge { mesh_size: f64, radius: f64 },
    #[error("{name} = {value} mm must be positive and finite")]
    InvalidDimension { name: &'static str, value: f64 },
    #[error(
        "substrate {width} x {length} mm is too small for the pillar mesh: each side \
         must be at least {min_side} mm"
    )]
    SubstrateTooSmall {
        width: f64,
        length: f64,
        min_side: f64,
    },
    #[error(
        "initial offset y0 = {offset_y} mm puts the pillar axes {distance} mm apart, \
         less than 2R = {diameter} mm: the pillars would start interpenetrating"
    )]
    InitialOverlap {
        offset_y: f64,
        distance: f64,
        diameter: f64,
    },
}

/// Element counts and sizes chosen for a geometry.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SppDiscretisation {
    /// Core divisions n per side (4n elements around the circle).
    pub n_core: usize,
    /// Radial divisions m of the pillar ring.
    pub n_ring: usize,
    /// Half-width a of the square ending the substrate rings (mm).
    pub square_half: f64,
    /// Uniform layers along the pillar.
    pub n_pillar_layers: usize,
}

impl SppGeometry {
    /// Lateral offset dx = 2R (1 - l_x) of the pillar axes (mm).
    pub fn lateral_offset(&self) -> f64 {
        2.0 * self.radius * (1.0 - self.lateral_overlap)
    }

    /// Starting y of the top pillar axis (mm).
    pub fn initial_offset(&self) -> f64 {
        let dx = self.lateral_offset();
        self.initial_offset_y
            .unwrap_or_else(|| -((4.0 * self.radius * self.radius - dx * dx).max(0.0).sqrt() + 0.1))
    }

    /// z of the top block face, g = 2L - H_c (mm).
    pub fn top_substrate_z(&self) -> f64 {
        2.0 * self.pillar_height - self.height_of_contact
    }

    /// Checks one body (pillar on substrate) and returns its discretisation.
    pub fn body_discretisation(&self) -> Result<SppDiscretisation, MeshError> {
        let dims = [
            ("radius", self.radius),
            ("pillar_height", self.pillar_height),
            ("substrate_width", self.substrate_width),
            ("substrate_length", self.substrate_length),
            ("substrate_thickness", self.substrate_thickness),
            ("max_substrate_element", self.max_substrate_element),
        ];
        for (name, value) in dims {
            if !(value > 0.0 && value.is_finite()) {
                return Err(MeshError::InvalidDimension { name, value });
            }
        }
        let (r, s, h_max) = (self.radius, self.mesh_size, self.max_substrate_element);
        if s.is_nan() || s <= 0.0 {
            return Err(MeshError::NonPositiveMeshSize { mesh_size: s });
        }
        if s > r {
            return Err(MeshError::MeshSizeTooLarge {
                mesh_size: s,
                radius: r,
            });
        }
        let mut n_core = ((std::f64::consts::PI * r / (2.0 * s)).round() as usize).max(2);
        if (n_core as f64) * h_max / 2.0 < 1.3 * r {
            n_core = (2.6 * r / h_max).ceil() as usize;
        }
        let square_half = (2.0 * r).min(n_core as f64 * h_max / 2.0);
        let b = CORE_HALF_WIDTH * r;
        let mid = r - b * (1.0 - CORE_BULGE + CORE_BULGE * std::f64::consts::SQRT_2);
        let diagonal = r - b * std::f64::consts::SQRT_2;
        let n_ring = ((0.5 * (mid + diagonal) / s).round() as usize).max(1);
        let min_side = 2.0 * (square_half + s);
        if self.substrate_width < min_side || self.substrate_length < min_side {
            return Err(MeshError::SubstrateTooSmall {
                width: self.substrate_width,
                length: self.substrate_length,
                min_side,
            });
        }
        Ok(SppDiscretisation {
            n_core,
            n_ring,
            square_half,
            n_pillar_layers: ((self.pillar_height / s).round() as usize).max(1),
        })
    }

    /// Checks the whole SPP configuration (`SPEC.md` section 1).
    pub fn validate(&self) -> Result<SppDiscretisation, MeshError> {
        let (hc, lx) = (self.height_of_contact, self.lateral_overlap);
        if hc.is_nan() || hc <= 0.0 || lx.is_nan() || lx <= 0.0 {
            return Err(MeshError::NoContact {
                height_of_contact: hc,
                lateral_overlap: lx,
            });
        }
        if hc > self.pillar_height {
            return Err(MeshError::PillarsPierceSubstrates {
                height_of_contact: hc,
                pillar_height: self.pillar_height,
            });
        }
        if lx > 1.0 {
            return Err(MeshError::LateralOverlapTooLarge {
                lateral_overlap: lx,
            });
        }
        let disc = self.body_discretisation()?;
        let (dx, y0) = (self.lateral_offset(), self.initial_offset());
        let distance = (dx * dx + y0 * y0).sqrt();
        if distance < 2.0 * self.radius {
            return Err(MeshError::InitialOverlap {
                offset_y: y0,
                distance,
                diameter: 2.0 * self.radius,
            });
        }
        Ok(disc)
    }
}

/// One body: pillar axis on x = y = 0, block z in [-T, 0], pillar up to L.
/// Face sets `bottom_fixed`, `substrate0_inner`, `pillar0_tip`,
/// `pillar0_lateral` (node sets of the same names), all elements body 0.
pub(crate) fn spp_body(geom: &SppGeometry) -> Result<Mesh, MeshError> {
    let d = geom.body_discretisation()?;
    let s = geom.mesh_size;
    let layout = SubstrateLayout {
        radius: geom.radius,
        n_core: d.n_core,
        n_ring: d.n_ring,
        first_ring: s,
        square_half: d.square_half,
        half_x: 0.5 * geom.substrate_width,
        half_y: 0.5 * geom.substrate_length,
        h_max: geom.max_substrate_element,
    };
    let section = substrate_section(&layout);
    let depth = graded(
        geom.substrate_thickness,
        s,
        DEPTH_ELEMENT_FACTOR * geom.max_substrate_element,
    );
    let substrate_z: Vec<f64> = depth.iter().rev().map(|z| -z).collect();
    let pillar_z = uniform(geom.pillar_height, d.n_pillar_layers);
    let mut mesh = extrude(&section, &substrate_z, &pillar_z);
    mesh.rename_face_sets(&[
        ("far", "bottom_fixed"),
        ("inner", "substrate0_inner"),
        ("tip", "pillar0_tip"),
        ("lateral", "pillar0_lateral"),
    ]);
    mesh.node_sets_from_face_sets();
    Ok(mesh)
}

/// The two-body SPP mesh, see the module docs for the placement and sets.
pub fn spp_mesh(geom: &SppGeometry) -> Result<Mesh, MeshError> {
    geom.validate()?;
    let (dx, y0, g) = (
        geom.lateral_offset(),
        geom.initial_offset(),
        geom.top_substrate_z(),
    );
    let mut bottom = spp_body(geom)?;
    let mut top = bottom.clone();
    bottom.transform(|p| [p[0] - 0.5 * dx, p[1], p[2]], false);
    top.transform(|p| [p[0] + 0.5 * dx, p[1] + y0, g - p[2]], true);
    top.element_body.iter_mut().for_each(|b| *b = 1);
    let rename = |name: &str| match name {
        "bottom_fixed" => "top_driven".to_string(),
        other => other.replace('0', "1"),
    };
    top.face_sets = std::mem::take(&mut top.face_sets)
        .into_iter()
        .map(|(k, v)| (rename(&k), v))
        .collect();
    top.node_sets = std::mem::take(&mut top.node_sets)
        .into_iter()
        .map(|(k, v)| (rename(&k), v))
        .collect();
    bottom.append(top);
    Ok(bottom)
}

#[cfg(test)]
#[path = "spp_tests.rs"]
mod tests;
