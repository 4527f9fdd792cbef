//! ASCII VTK XML UnstructuredGrid (`.vtu`) output of a hex mesh, for ParaView.
//!
//! Points are the reference coordinates (mm), cells VTK_HEXAHEDRON (type 12,
//! the node order of `spp_solver::mesh`), cell data `body` (0 = bottom,
//! 1 = top), and any number of point vector fields (e.g. `displacement` in
//! mm, which ParaView's "Warp By Vector" applies to the geometry).

use spp_solver::mesh::Mesh;
use std::io::{self, Write};

/// VTK cell type of the trilinear hexahedron.
const VTK_HEXAHEDRON: u8 = 12;

/// Writes `mesh` with optional point vector fields `(name, values)`, one
/// value per node. Fails with `InvalidInput` if a field has the wrong length.
pub fn write_vtu<W: Write>(
    w: W,
    mesh: &Mesh,
    point_vectors: &[(&str, &[[f64; 3]])],
) -> io::Result<()> {
    for (name, values) in point_vectors {
        if values.len() != mesh.n_nodes() {
            return Err(io::Error::new(
                io::ErrorKind::InvalidInput,
                format!(
                    "point field {name} has {} values for {} nodes",
                    values.len(),
                    mesh.n_nodes()
                ),
            ));
        }
    }
    let mut w = io::BufWriter::new(w);
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64">"#
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    writeln!(
        w,
        r#"    <Piece NumberOfPoints="{}" NumberOfCells="{}">"#,
        mesh.n_nodes(),
        mesh.n_elements()
    )?;
    if !point_vectors.is_empty() {
        writeln!(w, r#"      <PointData Vectors="{}">"#, point_vectors[0].0)?;
        for (name, values) in point_vectors {
            vectors(&mut w, name, values)?;
        }
        writeln!(w, "      </PointData>")?;
    }
    writeln!(w, r#"      <CellData Scalars="body">"#)?;
    writeln!(
        w,
        r#"        <DataArray type="UInt8" Name="body" format="ascii">"#
    )?;
    for chunk in mesh.element_body.chunks(32) {
        let line: Vec<String> = chunk.iter().map(|b| b.to_string()).collect();
        writeln!(w, "          {}", line.join(" "))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </CellData>")?;
    writeln!(w, "      <Points>")?;
    vectors(&mut w, "Points", &mesh.nodes)?;
    writeln!(w, "      </Points>")?;
    writeln!(w, "      <Cells>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int64" Name="connectivity" format="ascii">"#
    )?;
    for e in &mesh.elements {
        let line: Vec<String> = e.iter().map(|a| a.to_string()).collect();
        writeln!(w, "          {}", line.join(" "))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        r#"        <DataArray type="Int64" Name="offsets" format="ascii">"#
    )?;
    for chunk in (1..=mesh.n_elements()).collect::<Vec<_>>().chunks(16) {
        let line: Vec<String> = chunk.iter().map(|k| (8 * k).to_string()).collect();
        writeln!(w, "          {}", line.join(" "))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(
        w,
        r#"        <DataArray type="UInt8" Name="types" format="ascii">"#
    )?;
    for chunk in mesh.elements.chunks(32) {
        let line = vec![VTK_HEXAHEDRON.to_string(); chunk.len()];
        writeln!(w, "          {}", line.join(" "))?;
    }
    writeln!(w, "        </DataArray>")?;
    writeln!(w, "      </Cells>")?;
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")?;
    w.flush()
}

/// One Float64 array of 3-vectors, one vector a line; `{:e}` round-trips f64.
fn vectors<W: Write>(w: &mut W, name: &str, values: &[[f64; 3]]) -> io::Result<()> {
    writeln!(
        w,
        r#"        <DataArray type="Float64" Name="{name}" NumberOfComponents="3" format="ascii">"#
    )?;
    for v in values {
        writeln!(w, "          {:e} {:e} {:e}", v[0], v[1], v[2])?;
    }
    writeln!(w, "        </DataArray>")
}

#[cfg(test)]
mod tests {
    use super::*;
    use spp_solver::mesh::block;

    #[test]
    fn vtu_counts_match_the_mesh() {
        let mesh = block([0.0; 3], [1.0, 2.0, 3.0], [1, 2, 3]);
        let u: Vec<[f64; 3]> = mesh.nodes.iter().map(|p| [0.0, 0.1 * p[2], 0.0]).collect();
        let mut out = Vec::new();
        write_vtu(&mut out, &mesh, &[("displacement", &u)]).unwrap();
        let xml = String::from_utf8(out).unwrap();
        assert!(xml.contains(r#"<Piece NumberOfPoints="24" NumberOfCells="6">"#));
        assert!(xml.contains(r#"Name="displacement""#));
        let section = |name: &str| -> Vec<String> {
            let start = xml.find(&format!(r#"Name="{name}""#)).unwrap();
            let body = &xml[start..];
            let (open, close) = (
                body.find('>').unwrap() + 1,
                body.find("</DataArray>").unwrap(),
            );
            body[open..close]
                .split_whitespace()
                .map(String::from)
                .collect()
        };
        assert_eq!(section("Points").len(), 3 * 24);
        assert_eq!(section("displacement").len(), 3 * 24);
        assert_eq!(section("connectivity").len(), 8 * 6);
        assert_eq!(section("offsets").last().unwrap(), "48");
        assert_eq!(section("types"), vec!["12"; 6]);
        assert_eq!(section("body"), vec!["0"; 6]);
        // Coordinates round-trip exactly through the `{:e}` format.
        let pts: Vec<f64> = section("Points")
            .iter()
            .map(|s| s.parse().unwrap())
            .collect();
        assert_eq!(pts[3 * 23..], mesh.nodes[23]);
        assert!(write_vtu(Vec::new(), &mesh, &[("bad", &u[..3])]).is_err());
    }
}
