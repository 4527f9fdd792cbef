//! An SPP job as an Abaqus/CalculiX input deck (`.inp`): pure string
//! generation from the job's mesh (`spp_solver::mesh::spp_mesh`) and its
//! parameters, within the keyword subset that CalculiX 2.20 and
//! Abaqus/Standard both read.
//!
//! What the deck holds (numbers 1-based: node n of spp is node n + 1 in the
//! deck, element e is element e + 1):
//! - the exact mesh: `*NODE`, one `*ELEMENT` block per body (element sets
//!   `BODY0` bottom, `BODY1` top, `EALL` both); spp's hex8 node order is the
//!   C3D8 order, so connectivity is written unchanged;
//! - node sets `BOTTOM_FIXED`, `TOP_DRIVEN` and `DRIVER` (one node of the
//!   driven face, whose printed u_y is the driver displacement u);
//! - element-face surfaces `PILLAR0`, `PILLAR1` (lateral + tip faces), and
//!   with tip contact `TIP0`, `TIP1`, `SUBSTRATE0`, `SUBSTRATE1`; spp's
//!   local face k is the C3D8 face label S(k+1) (tested below);
//! - material: `*HYPERELASTIC, NEO HOOKE` with C10 = G/2, D1 = 2/K, which is
//!   spp's W = G/2 (I1bar - 3) + K/2 (J - 1)^2; `*DENSITY` only for dynamics;
//! - contact: one `*CONTACT PAIR, TYPE=SURFACE TO SURFACE` between the
//!   pillars (slave `PILLAR0`, master `PILLAR1`: spp's two half passes with
//!   weight 1/2 sum to one full pass), a linear pressure-overclosure penalty
//!   equal to spp's normal penalty eps = 20 E / s (MPa/mm), Coulomb
//!   `*FRICTION` mu with stick slope = spp's tangential penalty (also eps);
//!   with tip contact, each tip against the opposite substrate face;
//! - the step: `*STEP, NLGEOM` with automatic increments; bottom face fixed,
//!   top face u_x = u_z = 0 and u_y ramped from 0 to u_max by `*AMPLITUDE`
//!   `DRIVE`; quasi-static (`*STATIC`, step time 1) or implicit dynamics
//!   (`*DYNAMIC`, step time u_max / v, the density of the job);
//! - output: `*NODE PRINT, TOTALS=ONLY` of RF for `TOP_DRIVEN` and
//!   `BOTTOM_FIXED` and U of `DRIVER`, every increment, in the `.dat` file
//!   (read back by [`super::dat`]); optionally U to the results file, also
//!   every increment (CalculiX applies the last output FREQUENCY it reads
//!   to all output requests, so a sparser field output would thin out the
//!   printed reaction history too).
//!
//! Not exportable (no standard keyword reproduces them): adhesion and the
//! interfacial shear strength tau0; [`job_deck`] refuses such jobs.

use crate::params::JobParams;
use crate::text;
use spp_solver::mesh::{spp_mesh, Face, Mesh, MeshError};
use spp_solver::spp::setup::interface_law;
use spp_solver::spp::SppParams;
use std::fmt::{self, Write};

/// Hex8 face node lists of the C3D8 element for the face labels S1..S6, in
/// the manuals' 1-based numbering: S1 = 1-2-3-4 (zeta = -1),
/// S2 = 5-8-7-6 (zeta = +1), S3 = 1-5-6-2 (eta = -1), S4 = 2-6-7-3
/// (xi = +1), S5 = 3-7-8-4 (eta = +1), S6 = 4-8-5-1 (xi = -1).
pub const C3D8_FACES: [[usize; 4]; 6] = [
    [1, 2, 3, 4],
    [5, 8, 7, 6],
    [1, 5, 6, 2],
    [2, 6, 7, 3],
    [3, 7, 8, 4],
    [4, 8, 5, 1],
];

/// The C3D8 face label of spp's local face `local` (an index into
/// `spp_solver::mesh::HEX_FACES`): S1..S6 in the same order.
pub fn face_label(local: u8) -> &'static str {
    ["S1", "S2", "S3", "S4", "S5", "S6"][local as usize]
}

/// The element type written for every brick.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "UPPERCASE")]
pub enum ElementType {
    /// Fully integrated trilinear brick (CalculiX: plain 2x2x2 Gauss, locks
    /// volumetrically at K/G = 100; Abaqus: selectively reduced).
    #[value(name = "C3D8")]
    C3d8,
    /// Incompatible-mode brick: no shear locking in bending, and much less
    /// volumetric locking than C3D8 (see docs/peers.md for the check).
    #[default]
    #[value(name = "C3D8I")]
    C3d8i,
    /// One-point brick with hourglass control.
    #[value(name = "C3D8R")]
    C3d8r,
}

impl ElementType {
    pub fn keyword(self) -> &'static str {
        match self {
            ElementType::C3d8 => "C3D8",
            ElementType::C3d8i => "C3D8I",
            ElementType::C3d8r => "C3D8R",
        }
    }
}

/// The analysis procedure of the step.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default, clap::ValueEnum, serde::Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Procedure {
    /// `*STATIC`: quasi-static, step time 1 (u = t u_max).
    #[default]
    Static,
    /// `*DYNAMIC`: implicit dynamics with the job's density and speed, step
    /// time u_max / v, as spp passes the snap.
    Dynamic,
}

/// Choices that are the peer code's and not the job's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DeckOptions {
    pub element: ElementType,
    pub procedure: Procedure,
    /// Also write U to the results file (`.frd` / `.fil`), every increment.
    pub field_output: bool,
}

impl Default for DeckOptions {
    fn default() -> Self {
        DeckOptions {
            element: ElementType::default(),
            procedure: Procedure::default(),
            field_output: true,
        }
    }
}

/// Why a job cannot be written as a deck.
#[derive(Debug, thiserror::Error)]
pub enum ExportError {
    #[error("invalid parameters: {0}")]
    Params(String),
    #[error("invalid configuration: {0}")]
    Mesh(#[from] MeshError),
    #[error(
        "{feature} has no standard Abaqus/CalculiX keyword (it needs a user \
         subroutine); the deck would be a different problem, so it is not written"
    )]
    NotExportable { feature: &'static str },
}

/// The job's mesh and solver parameters for its deck: validates the
/// parameters and refuses what has no standard keyword.
pub fn job_model(params: &JobParams) -> Result<(Mesh, SppParams), ExportError> {
    if let Err(errors) = params.validate() {
        let text: Vec<String> = errors.iter().map(ToString::to_string).collect();
        return Err(ExportError::Params(text.join("; ")));
    }
    if params.adhesion_work.is_some_and(|w| w > 0.0) {
        return Err(ExportError::NotExportable {
            feature: "adhesion (adhesion_work > 0)",
        });
    }
    if params.shear_strength > 0.0 {
        return Err(ExportError::NotExportable {
            feature: "the interfacial shear strength (shear_strength > 0)",
        });
    }
    let spp = params.to_spp(1);
    let mesh = spp_mesh(&spp.geometry)?;
    Ok((mesh, spp))
}

/// Writes the deck of `params` on `mesh` (from [`job_model`]) to `out`,
/// as it goes: a streamed download holds only what `out` buffers.
pub fn write_job_deck<W: Write>(
    out: &mut W,
    params: &JobParams,
    mesh: &Mesh,
    spp: &SppParams,
    options: &DeckOptions,
) -> fmt::Result {
    let heading = format!(
        "spp job lx={} hc={} mu={} mesh_size={}",
        params.lx, params.hc, params.mu, params.mesh_size
    );
    // The job's parameters as comment lines after the heading (input lines
    // stay far below the manuals' 256 characters).
    let json = params.to_json();
    let fields: Vec<&str> = json
        .trim_matches(|c| c == '{' || c == '}')
        .split(',')
        .collect();
    let comment = text::build(|c| {
        for chunk in fields.chunks(4) {
            writeln!(c, "** params: {}", chunk.join(", "))?;
        }
        Ok(())
    });
    write_deck(out, mesh, spp, options, &heading, &comment)
}

/// The deck of one job: validates the parameters, builds the job's mesh and
/// writes it with the job's material, contact, loading and `options`.
pub fn job_deck(params: &JobParams, options: &DeckOptions) -> Result<String, ExportError> {
    let (mesh, spp) = job_model(params)?;
    Ok(text::build(|o| {
        o.reserve(80 * (mesh.n_nodes() + mesh.n_elements()) + 4096);
        write_job_deck(o, params, &mesh, &spp, options)
    }))
}

/// Writes `ids` (0-based) as 1-based data lines of at most 8 entries.
fn id_lines<W: Write>(out: &mut W, ids: impl IntoIterator<Item = usize>) -> fmt::Result {
    let ids: Vec<usize> = ids.into_iter().collect();
    for chunk in ids.chunks(8) {
        let line: Vec<String> = chunk.iter().map(|i| (i + 1).to_string()).collect();
        writeln!(out, "{}", line.join(", "))?;
    }
    Ok(())
}

fn surface<W: Write>(out: &mut W, name: &str, faces: &[Face]) -> fmt::Result {
    writeln!(out, "*SURFACE, NAME={name}, TYPE=ELEMENT")?;
    for f in faces {
        writeln!(out, "{}, {}", f.element + 1, face_label(f.local))?;
    }
    Ok(())
}

fn face_set<'a>(mesh: &'a Mesh, name: &str) -> &'a [Face] {
    mesh.face_sets
        .get(name)
        .map_or(&[], |faces| faces.as_slice())
}

fn node_set<'a>(mesh: &'a Mesh, name: &str) -> &'a [usize] {
    mesh.node_sets
        .get(name)
        .map_or(&[], |nodes| nodes.as_slice())
}

fn interaction<W: Write>(
    out: &mut W,
    name: &str,
    penalty_normal: f64,
    mu: f64,
    stick_slope: f64,
) -> fmt::Result {
    writeln!(out, "*SURFACE INTERACTION, NAME={name}")?;
    writeln!(out, "*SURFACE BEHAVIOR, PRESSURE-OVERCLOSURE=LINEAR")?;
    writeln!(out, "{penalty_normal:.6e}")?;
    // CalculiX needs mu > 0 on *FRICTION; mu = 0 is frictionless: no card.
    if mu > 0.0 {
        writeln!(out, "*FRICTION")?;
        writeln!(out, "{mu:.6e}, {stick_slope:.6e}")?;
    }
    Ok(())
}

/// `*NODE` (set `NALL`) and one `*ELEMENT` block of type `element` per body
/// id present (`ELSET=BODY<id>`), numbers 1-based.
pub fn write_mesh<W: Write>(o: &mut W, mesh: &Mesh, element: ElementType) -> fmt::Result {
    writeln!(o, "*NODE, NSET=NALL")?;
    for (i, p) in mesh.nodes.iter().enumerate() {
        writeln!(o, "{}, {:.12}, {:.12}, {:.12}", i + 1, p[0], p[1], p[2])?;
    }
    let bodies: std::collections::BTreeSet<u8> = mesh.element_body.iter().copied().collect();
    for body in bodies {
        writeln!(o, "*ELEMENT, TYPE={}, ELSET=BODY{body}", element.keyword())?;
        for (e, conn) in mesh.elements.iter().enumerate() {
            if mesh.element_body[e] == body {
                let nodes: Vec<String> = conn.iter().map(|n| (n + 1).to_string()).collect();
                writeln!(o, "{}, {}", e + 1, nodes.join(", "))?;
            }
        }
    }
    Ok(())
}

/// Writes `ids` (0-based) as the 1-based data lines of `*NSET, NSET=name`.
pub fn write_node_set<W: Write>(o: &mut W, name: &str, ids: &[usize]) -> fmt::Result {
    writeln!(o, "*NSET, NSET={name}")?;
    id_lines(o, ids.iter().copied())
}

/// The deck for `mesh` (an SPP mesh with its named sets) under `spp`.
/// The deck for `mesh` (an SPP mesh with its named sets) under `spp`, the
/// comment lines `comment` after the heading.
fn write_deck<W: Write>(
    o: &mut W,
    mesh: &Mesh,
    spp: &SppParams,
    options: &DeckOptions,
    heading: &str,
    comment: &str,
) -> fmt::Result {
    header(o, mesh, spp, heading, comment)?;
    write_mesh(o, mesh, options.element)?;
    writeln!(o, "*ELSET, ELSET=EALL")?;
    writeln!(o, "BODY0, BODY1")?;
    sets(o, mesh, spp)?;
    material(o, spp, options)?;
    contact(o, spp)?;
    step(o, spp, options)
}

/// `*HEADING` and the comment lines that say what the deck is.
fn header<W: Write>(
    o: &mut W,
    mesh: &Mesh,
    spp: &SppParams,
    heading: &str,
    comment: &str,
) -> fmt::Result {
    let g = &spp.geometry;
    writeln!(o, "*HEADING")?;
    writeln!(o, "{heading}")?;
    o.write_str(comment)?;
    writeln!(
        o,
        "** Written by spp {} (spp export-inp). Units: mm, N, MPa, s, t.",
        env!("CARGO_PKG_VERSION")
    )?;
    writeln!(
        o,
        "** l_x = {}, H_c = {} mm, L = {} mm, R = {} mm, s = {} mm, substrate element <= {} mm, y0 = {:.6} mm",
        g.lateral_overlap,
        g.height_of_contact,
        g.pillar_height,
        g.radius,
        g.mesh_size,
        g.max_substrate_element,
        g.initial_offset()
    )?;
    writeln!(
        o,
        "** {} nodes, {} elements; deck numbers = spp numbers + 1",
        mesh.n_nodes(),
        mesh.n_elements()
    )
}

/// The node sets of the boundary conditions and the contact surfaces.
fn sets<W: Write>(o: &mut W, mesh: &Mesh, spp: &SppParams) -> fmt::Result {
    let driven = node_set(mesh, "top_driven");
    for (name, nodes) in [
        ("BOTTOM_FIXED", node_set(mesh, "bottom_fixed")),
        ("TOP_DRIVEN", driven),
        ("DRIVER", &driven[..driven.len().min(1)]),
    ] {
        write_node_set(o, name, nodes)?;
    }
    let pillar = |i: u8| -> Vec<Face> {
        [format!("pillar{i}_lateral"), format!("pillar{i}_tip")]
            .iter()
            .flat_map(|n| face_set(mesh, n).iter().copied())
            .collect()
    };
    surface(o, "PILLAR0", &pillar(0))?;
    surface(o, "PILLAR1", &pillar(1))?;
    if spp.tip_contact {
        for i in 0..=1 {
            surface(
                o,
                &format!("TIP{i}"),
                face_set(mesh, &format!("pillar{i}_tip")),
            )?;
            surface(
                o,
                &format!("SUBSTRATE{i}"),
                face_set(mesh, &format!("substrate{i}_inner")),
            )?;
        }
    }
    Ok(())
}

/// The neo-Hookean material (with its density for dynamics) on every
/// element.
fn material<W: Write>(o: &mut W, spp: &SppParams, options: &DeckOptions) -> fmt::Result {
    let (c10, d1) = (
        0.5 * spp.shear_modulus,
        2.0 / (spp.bulk_ratio * spp.shear_modulus),
    );
    writeln!(
        o,
        "** Compressible neo-Hooke: C10 = G/2, D1 = 2/K (G = {} MPa, K = {} G)",
        spp.shear_modulus, spp.bulk_ratio
    )?;
    writeln!(o, "*MATERIAL, NAME=PDMS")?;
    writeln!(o, "*HYPERELASTIC, NEO HOOKE")?;
    writeln!(o, "{c10:.9e}, {d1:.9e}")?;
    if options.procedure == Procedure::Dynamic {
        writeln!(o, "*DENSITY")?;
        writeln!(o, "{:.6e}", spp.density)?;
    }
    writeln!(o, "*SOLID SECTION, ELSET=EALL, MATERIAL=PDMS")
}

/// The interactions and contact pairs: the pillars, and with tip contact
/// each tip against the opposite substrate.
fn contact<W: Write>(o: &mut W, spp: &SppParams) -> fmt::Result {
    let law = interface_law(spp);
    writeln!(
        o,
        "** Penalty = spp's {} E / s = {:.6e} MPa/mm (normal and stick slope); Coulomb mu = {}",
        spp.penalty_factor, law.penalty_normal, law.friction_coefficient
    )?;
    interaction(
        o,
        "PILLARS",
        law.penalty_normal,
        law.friction_coefficient,
        law.penalty_tangential,
    )?;
    writeln!(
        o,
        "*CONTACT PAIR, INTERACTION=PILLARS, TYPE=SURFACE TO SURFACE"
    )?;
    writeln!(o, "PILLAR0, PILLAR1")?;
    if spp.tip_contact {
        interaction(
            o,
            "TIPS",
            law.penalty_normal,
            law.friction_coefficient,
            law.penalty_tangential,
        )?;
        writeln!(
            o,
            "*CONTACT PAIR, INTERACTION=TIPS, TYPE=SURFACE TO SURFACE"
        )?;
        writeln!(o, "TIP0, SUBSTRATE1")?;
        writeln!(
            o,
            "*CONTACT PAIR, INTERACTION=TIPS, TYPE=SURFACE TO SURFACE"
        )?;
        writeln!(o, "TIP1, SUBSTRATE0")?;
    }
    Ok(())
}

/// The loading and the step: the driver's ramp, the increments, the
/// printed reactions and driver displacement.
fn step<W: Write>(o: &mut W, spp: &SppParams, options: &DeckOptions) -> fmt::Result {
    let u_max = spp.u_max();
    let period = match options.procedure {
        Procedure::Static => 1.0,
        Procedure::Dynamic => u_max / spp.speed,
    };
    // spp's increments: start at half the largest, at most max_increment mm.
    let dt_max = (spp.max_increment / u_max).min(1.0) * period;
    let dt0 = 0.5 * dt_max;
    let dt_min = 1e-7 * period;
    writeln!(o, "*AMPLITUDE, NAME=DRIVE")?;
    writeln!(o, "0., 0., {period:.9e}, 1.")?;
    writeln!(o, "*BOUNDARY")?;
    writeln!(o, "BOTTOM_FIXED, 1, 3")?;
    writeln!(o, "TOP_DRIVEN, 1, 1")?;
    writeln!(o, "TOP_DRIVEN, 3, 3")?;
    writeln!(
        o,
        "** Driver: u_y of TOP_DRIVEN from 0 to u_max = {u_max} mm over the step"
    )?;
    writeln!(o, "*STEP, NLGEOM, INC=100000")?;
    match options.procedure {
        Procedure::Static => writeln!(o, "*STATIC")?,
        Procedure::Dynamic => writeln!(o, "*DYNAMIC")?,
    }
    writeln!(o, "{dt0:.9e}, {period:.9e}, {dt_min:.9e}, {dt_max:.9e}")?;
    writeln!(o, "*BOUNDARY, AMPLITUDE=DRIVE")?;
    writeln!(o, "TOP_DRIVEN, 2, 2, {u_max:.9e}")?;
    for set in ["TOP_DRIVEN", "BOTTOM_FIXED"] {
        writeln!(o, "*NODE PRINT, NSET={set}, FREQUENCY=1, TOTALS=ONLY")?;
        writeln!(o, "RF")?;
    }
    writeln!(o, "*NODE PRINT, NSET=DRIVER, FREQUENCY=1")?;
    writeln!(o, "U")?;
    if options.field_output {
        writeln!(o, "*NODE FILE, FREQUENCY=1")?;
        writeln!(o, "U")?;
    }
    writeln!(o, "*END STEP")
}

#[cfg(test)]
#[path = "inp_tests.rs"]
mod tests;
