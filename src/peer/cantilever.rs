//! The element check of `docs/peers.md`: spp's volumetric-locking
//! verification problem (SPEC 7; `solver/tests/verification/locking.rs`)
//! solved by spp and, from the same mesh, by the peer code with each brick
//! type, all against Timoshenko's beam.
//!
//! A cylinder R = 1 mm, L = 12 mm (O-grid, 16 elements around, 48 along),
//! clamped at its base, compressible neo-Hooke G = 0.65 MPa, K = 100 G
//! (nu = 0.495), a small shear force F in x on the tip (deflection ~1e-4 L,
//! so the finite-strain answer is linear), spread over the tip nodes by
//! their lumped areas. Measured: the area average of u_x over the tip.
//! Reference: F L^3 / (3 E I) + F L / (kappa G A), kappa = 6 (1 + nu) /
//! (7 + 6 nu), with the meshed section's A and I (flat polygon, exact), so
//! only the element's behaviour is measured.

use super::dat::DatBlock;
use super::inp::{write_mesh, write_node_set, ElementType};
use crate::text;
use spp_solver::element::solid::Formulation;
use spp_solver::linalg::SparseCholesky;
use spp_solver::material::NeoHooke;
use spp_solver::mesh::{cylinder, face_normal_and_area, Mesh};
use spp_solver::nonlinear::{
    solve_incrementally, Control, IncrementReport, IncrementSettings, NewtonSettings, SolveError,
};
use spp_solver::problem::{prescribe, Problem};
use std::fmt::{self, Write};

pub const RADIUS: f64 = 1.0;
pub const LENGTH: f64 = 12.0;

/// The problem: mesh, material, tip force and the tip nodes' area weights.
#[derive(Clone, Debug)]
pub struct Cantilever {
    pub mesh: Mesh,
    pub material: NeoHooke,
    /// Total tip force in x (N).
    pub force: f64,
    /// (node, lumped tip area) of every tip node (mm^2).
    pub tip_weights: Vec<(usize, f64)>,
}

impl Cantilever {
    /// The verification cantilever at K/G = `bulk_ratio`.
    pub fn new(bulk_ratio: f64) -> Cantilever {
        let material = NeoHooke::new(0.65, bulk_ratio);
        let mesh = cylinder(RADIUS, LENGTH, 4, 2, 48);
        let force = 1e-4 * 3.0 * material.youngs_modulus() * std::f64::consts::PI / 4.0
            * RADIUS.powi(4)
            / LENGTH.powi(2);
        let mut w = std::collections::BTreeMap::new();
        for f in &mesh.face_sets["tip"] {
            let (_, area) = face_normal_and_area(f, &mesh.nodes);
            for &n in &f.nodes {
                *w.entry(n).or_insert(0.0) += 0.25 * area;
            }
        }
        Cantilever {
            mesh,
            material,
            force,
            tip_weights: w.into_iter().collect(),
        }
    }

    /// Area A and I = int x^2 dA of the meshed section (the base faces,
    /// flat: two triangles each, integrated exactly).
    pub fn section(&self) -> (f64, f64) {
        let (mut a, mut i) = (0.0, 0.0);
        for f in &self.mesh.face_sets["base"] {
            let p = f.nodes.map(|n| self.mesh.nodes[n]);
            for t in [[p[0], p[1], p[2]], [p[0], p[2], p[3]]] {
                let area = 0.5
                    * ((t[1][0] - t[0][0]) * (t[2][1] - t[0][1])
                        - (t[2][0] - t[0][0]) * (t[1][1] - t[0][1]))
                        .abs();
                let (x1, x2, x3) = (t[0][0], t[1][0], t[2][0]);
                a += area;
                i += area / 6.0 * (x1 * x1 + x2 * x2 + x3 * x3 + x1 * x2 + x2 * x3 + x3 * x1);
            }
        }
        (a, i)
    }

    /// Timoshenko's tip deflection (mm).
    pub fn timoshenko(&self) -> f64 {
        let m = &self.material;
        let (e, nu, g) = (m.youngs_modulus(), m.poisson_ratio(), m.shear_modulus);
        let kappa = 6.0 * (1.0 + nu) / (7.0 + 6.0 * nu);
        let (a, i) = self.section();
        self.force * LENGTH.powi(3) / (3.0 * e * i) + self.force * LENGTH / (kappa * g * a)
    }

    fn tip_area(&self) -> f64 {
        self.tip_weights.iter().map(|(_, a)| a).sum()
    }

    /// Area-averaged tip u_x from per-node values.
    fn average(&self, ux: impl Fn(usize) -> Option<f64>) -> Option<f64> {
        let mut sum = 0.0;
        for &(n, a) in &self.tip_weights {
            sum += a * ux(n)?;
        }
        Some(sum / self.tip_area())
    }

    /// spp's tip deflection with `formulation` (one load step, LDL^T).
    pub fn spp_tip_deflection(&self, formulation: Formulation) -> Result<f64, SolveError> {
        let total = self.tip_area();
        let loads: Vec<(usize, f64)> = self
            .tip_weights
            .iter()
            .map(|&(n, a)| (3 * n, self.force * a / total))
            .collect();
        let mut bc: Vec<_> = (0..3)
            .flat_map(|c| prescribe(&self.mesh.node_sets["base"], c, 0.0))
            .collect();
        bc.sort_by_key(|p| p.dof);
        let mut p = Problem::new(self.mesh.clone(), self.material, formulation, bc, &loads);
        let n = p.dofs().n_free();
        let newton = NewtonSettings {
            force_tolerance: 1e-7,
            ..NewtonSettings::default()
        };
        let increments = IncrementSettings {
            initial_step: 1.0,
            ..Default::default()
        };
        let mut obs = |_: &Problem<NeoHooke>, _: &[f64], _: &IncrementReport| Control::Continue;
        let mut ldlt = SparseCholesky::new(1);
        solve_incrementally(
            &mut p,
            &mut ldlt,
            vec![0.0; n],
            &newton,
            &increments,
            &mut obs,
        )?;
        let u = p.displacement();
        Ok(self
            .average(|node| Some(u[3 * node]))
            .expect("every node has u"))
    }

    /// The deck: mesh, `BASE` clamped, the tip loads as `*CLOAD`, U of
    /// `TIP` printed, one `*STATIC` increment with NLGEOM.
    pub fn deck(&self, element: ElementType) -> String {
        text::build(|o| self.write_deck(o, element))
    }

    fn write_deck(&self, o: &mut String, element: ElementType) -> fmt::Result {
        let (c10, d1) = (
            0.5 * self.material.shear_modulus,
            2.0 / self.material.bulk_modulus,
        );
        writeln!(o, "*HEADING")?;
        writeln!(
            o,
            "spp locking check: clamped cylinder R = {RADIUS}, L = {LENGTH} mm, tip shear {:.6e} N",
            self.force
        )?;
        write_mesh(o, &self.mesh, element)?;
        write_node_set(o, "BASE", &self.mesh.node_sets["base"])?;
        let tip: Vec<usize> = self.tip_weights.iter().map(|&(n, _)| n).collect();
        write_node_set(o, "TIP", &tip)?;
        writeln!(o, "*MATERIAL, NAME=PDMS")?;
        writeln!(o, "*HYPERELASTIC, NEO HOOKE")?;
        writeln!(o, "{c10:.9e}, {d1:.9e}")?;
        writeln!(o, "*SOLID SECTION, ELSET=BODY0, MATERIAL=PDMS")?;
        writeln!(o, "*BOUNDARY")?;
        writeln!(o, "BASE, 1, 3")?;
        writeln!(o, "*STEP, NLGEOM")?;
        writeln!(o, "*STATIC")?;
        writeln!(o, "1., 1., 1e-3, 1.")?;
        writeln!(o, "*CLOAD")?;
        let total = self.tip_area();
        for &(n, a) in &self.tip_weights {
            writeln!(o, "{}, 1, {:.12e}", n + 1, self.force * a / total)?;
        }
        writeln!(o, "*NODE PRINT, NSET=TIP")?;
        writeln!(o, "U")?;
        writeln!(o, "*END STEP")
    }

    /// The peer's area-averaged tip u_x from its last printed `TIP` block.
    pub fn peer_tip_deflection(&self, blocks: &[DatBlock]) -> Option<f64> {
        let b = blocks
            .iter()
            .rev()
            .find(|b| b.what == "displacements" && b.set == "TIP")?;
        let ux = |node: usize| {
            b.rows
                .iter()
                .find(|r| r.len() == 4 && r[0] as usize == node + 1)
                .map(|r| r[1])
        };
        self.average(ux)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::peer::dat::parse_dat;

    #[test]
    fn section_is_the_meshed_circle_and_the_deck_loads_f() {
        let c = Cantilever::new(100.0);
        let (a, i) = c.section();
        // An O-grid polygon inscribed in the circle: slightly less than
        // pi R^2 and pi R^4 / 4 (16 chords around: about 2.6% less area).
        let pi = std::f64::consts::PI;
        assert!(a < pi && a > 0.97 * pi, "{a}");
        assert!(i < pi / 4.0 && i > 0.94 * pi / 4.0, "{i}");
        let deck = c.deck(ElementType::C3d8i);
        let total: f64 = deck
            .split("*CLOAD\n")
            .nth(1)
            .unwrap()
            .lines()
            .take_while(|l| !l.starts_with('*'))
            .map(|l| l.split(',').nth(2).unwrap().trim().parse::<f64>().unwrap())
            .sum();
        assert!((total / c.force - 1.0).abs() < 1e-9);
        assert!(deck.contains("*ELEMENT, TYPE=C3D8I, ELSET=BODY0"));
    }

    #[test]
    fn peer_deflection_is_the_area_average_of_the_printed_tip_block() {
        let c = Cantilever::new(100.0);
        // Every tip node printed with u_x = 2e-3: the average is 2e-3.
        let mut dat =
            String::from(" displacements (vx,vy,vz) for set TIP and time  0.1000000E+01\n\n");
        for &(n, _) in &c.tip_weights {
            dat.push_str(&format!("  {}  2.0E-03  0.0E+00  0.0E+00\n", n + 1));
        }
        let blocks = parse_dat(&dat).unwrap();
        let d = c.peer_tip_deflection(&blocks).unwrap();
        assert!((d - 2e-3).abs() < 1e-15);
    }
}
