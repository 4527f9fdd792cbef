//! Extrusion of a cross-section into one body of hexahedra, and the rigid
//! placements (translation, rotation, mirror) that put bodies in the model.
//!
//! Levels z (mm): `substrate_z` increasing from the far face of the block to
//! the junction plane (its last value), then `pillar_z` increasing from the
//! junction (its first value, equal) to the pillar tip. Substrate layers use
//! every section node; pillar layers only the nodes of the disc quads, with
//! the junction layer shared, so pillar and substrate share their nodes
//! there. Quad (q0 q1 q2 q3) counter-clockwise from +z between levels k and
//! k+1 gives the hex (q@k, q@k+1) with a positive Jacobian.
//!
//! Face sets written (renamed by the callers): `far` (zeta- faces of the
//! lowest substrate layer), `inner` (junction faces of substrate quads
//! outside the disc), `tip` (top faces of the last pillar layer), `lateral`
//! (side faces on the disc boundary), `base` (bottom faces of the first
//! pillar layer, written only when there is no substrate).

use super::section::Section;
use super::{Face, Mesh, HEX_FACES};
use std::collections::{BTreeMap, HashMap, HashSet};

/// Hex face (index into `HEX_FACES`) over the 2-D quad edge q_k -> q_k+1.
const EDGE_FACE: [u8; 4] = [2, 3, 4, 5];

/// Makes the face of `element` with local number `local`.
pub(crate) fn face(mesh: &Mesh, element: usize, local: u8) -> Face {
    let e = &mesh.elements[element];
    Face {
        element,
        local,
        nodes: HEX_FACES[local as usize].map(|a| e[a]),
    }
}

/// Extrudes `sec` into body 0; see the module docs for the levels and sets.
pub(crate) fn extrude(sec: &Section, substrate_z: &[f64], pillar_z: &[f64]) -> Mesh {
    assert!(!substrate_z.is_empty() && !pillar_z.is_empty());
    assert_eq!(substrate_z.last(), pillar_z.first());
    let n2 = sec.nodes.len();
    let ns = substrate_z.len();
    let mut disc_id = vec![usize::MAX; n2];
    let mut disc_nodes = Vec::new();
    for (q, quad) in sec.quads.iter().enumerate() {
        if sec.in_disc[q] {
            for &a in quad {
                if disc_id[a] == usize::MAX {
                    disc_id[a] = disc_nodes.len();
                    disc_nodes.push(a);
                }
            }
        }
    }
    let mut mesh = Mesh::default();
    for &z in substrate_z {
        mesh.nodes.extend(sec.nodes.iter().map(|p| [p[0], p[1], z]));
    }
    for &z in &pillar_z[1..] {
        mesh.nodes.extend(
            disc_nodes
                .iter()
                .map(|&a| [sec.nodes[a][0], sec.nodes[a][1], z]),
        );
    }
    // Global node of 2-D node `a` at level k (k counted over both lists).
    let node = |a: usize, k: usize| -> usize {
        if k < ns {
            k * n2 + a
        } else {
            ns * n2 + (k - ns) * disc_nodes.len() + disc_id[a]
        }
    };
    let mut sets: BTreeMap<&str, Vec<(usize, u8)>> = BTreeMap::new();
    let hex = |q: &[usize; 4], k: usize| -> [usize; 8] {
        [
            node(q[0], k),
            node(q[1], k),
            node(q[2], k),
            node(q[3], k),
            node(q[0], k + 1),
            node(q[1], k + 1),
            node(q[2], k + 1),
            node(q[3], k + 1),
        ]
    };
    for k in 0..ns - 1 {
        for (q, quad) in sec.quads.iter().enumerate() {
            let e = mesh.elements.len();
            mesh.elements.push(hex(quad, k));
            if k == 0 {
                sets.entry("far").or_default().push((e, 0));
            }
            if k == ns - 2 && !sec.in_disc[q] {
                sets.entry("inner").or_default().push((e, 1));
            }
        }
    }
    let boundary = disc_boundary_edges(sec);
    let np = pillar_z.len() - 1;
    for j in 0..np {
        let k = ns - 1 + j;
        for (q, quad) in sec.quads.iter().enumerate() {
            if !sec.in_disc[q] {
                continue;
            }
            let e = mesh.elements.len();
            mesh.elements.push(hex(quad, k));
            if j == 0 && ns == 1 {
                sets.entry("base").or_default().push((e, 0));
            }
            if j == np - 1 {
                sets.entry("tip").or_default().push((e, 1));
            }
            for (edge, &local) in EDGE_FACE.iter().enumerate() {
                if boundary.contains(&(q, edge)) {
                    sets.entry("lateral").or_default().push((e, local));
                }
            }
        }
    }
    mesh.element_body = vec![0; mesh.elements.len()];
    for (name, list) in sets {
        let faces = list.iter().map(|&(e, l)| face(&mesh, e, l)).collect();
        mesh.face_sets.insert(name.to_string(), faces);
    }
    mesh
}

/// (quad, local edge) of disc quads whose edge no other disc quad shares.
fn disc_boundary_edges(sec: &Section) -> HashSet<(usize, usize)> {
    let mut count: HashMap<(usize, usize), usize> = HashMap::new();
    let key = |a: usize, b: usize| (a.min(b), a.max(b));
    let disc = (0..sec.quads.len()).filter(|&q| sec.in_disc[q]);
    for q in disc.clone() {
        let v = sec.quads[q];
        for k in 0..4 {
            *count.entry(key(v[k], v[(k + 1) % 4])).or_default() += 1;
        }
    }
    let mut out = HashSet::new();
    for q in disc {
        let v = sec.quads[q];
        for k in 0..4 {
            if count[&key(v[k], v[(k + 1) % 4])] == 1 {
                out.insert((q, k));
            }
        }
    }
    out
}

impl Mesh {
    /// Maps every node by `f`. If `f` reverses orientation (a mirror), the
    /// element nodes are reordered (bottom and top quads swapped) so every
    /// Jacobian stays positive, and the faces are renumbered to match.
    pub fn transform(&mut self, f: impl Fn([f64; 3]) -> [f64; 3], reverses_orientation: bool) {
        for p in &mut self.nodes {
            *p = f(*p);
        }
        if !reverses_orientation {
            return;
        }
        for e in &mut self.elements {
            *e = [e[4], e[5], e[6], e[7], e[0], e[1], e[2], e[3]];
        }
        let mut sets = std::mem::take(&mut self.face_sets);
        for faces in sets.values_mut() {
            for fc in faces.iter_mut() {
                let local = match fc.local {
                    0 => 1,
                    1 => 0,
                    l => l,
                };
                *fc = face(self, fc.element, local);
            }
        }
        self.face_sets = sets;
    }

    /// Appends `other` (nodes, elements and sets renumbered after ours). A set
    /// name present in both is merged.
    pub fn append(&mut self, other: Mesh) {
        let (dn, de) = (self.nodes.len(), self.elements.len());
        self.nodes.extend(other.nodes);
        self.elements
            .extend(other.elements.iter().map(|e| e.map(|a| a + dn)));
        self.element_body.extend(other.element_body);
        for (name, set) in other.node_sets {
            let v = self.node_sets.entry(name).or_default();
            v.extend(set.iter().map(|a| a + dn));
            v.sort_unstable();
            v.dedup();
        }
        for (name, faces) in other.face_sets {
            self.face_sets
                .entry(name)
                .or_default()
                .extend(faces.iter().map(|f| Face {
                    element: f.element + de,
                    local: f.local,
                    nodes: f.nodes.map(|a| a + dn),
                }));
        }
    }

    /// Renames face sets by `(from, to)` pairs and drops face sets not named.
    pub(crate) fn rename_face_sets(&mut self, names: &[(&str, &str)]) {
        let old = std::mem::take(&mut self.face_sets);
        for (from, to) in names {
            if let Some(f) = old.get(*from) {
                self.face_sets.insert(to.to_string(), f.clone());
            }
        }
    }

    /// Sets a node set with the nodes of each face set, same name.
    pub fn node_sets_from_face_sets(&mut self) {
        let names: Vec<String> = self.face_sets.keys().cloned().collect();
        for name in names {
            let nodes = self.face_set_nodes(&name);
            self.node_sets.insert(name, nodes);
        }
    }
}
