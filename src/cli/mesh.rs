//! `spp mesh`: the two-body SPP mesh, its counts and quality, as a VTU file.

use super::geometry::GeometryArgs;
use anyhow::Context;
use clap::Args;
use spp_solver::mesh::{quality, spp_mesh};
use std::io::BufWriter;
use std::path::PathBuf;

#[derive(Args)]
pub struct MeshArgs {
    #[command(flatten)]
    pub geometry: GeometryArgs,
    /// Write the mesh as a VTK XML unstructured grid (ParaView opens it).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

pub fn run(args: MeshArgs) -> anyhow::Result<()> {
    let geometry = args.geometry.geometry();
    let mesh = spp_mesh(&geometry)?;
    let q = quality(&mesh);
    println!(
        "nodes {}  elements {}  dofs {}",
        mesh.n_nodes(),
        mesh.n_elements(),
        mesh.n_dofs()
    );
    println!(
        "quality: min scaled Jacobian {:.3}, max aspect ratio {:.2}, min Gauss-point Jacobian {:.3e}, inverted {}",
        q.min_scaled_jacobian, q.max_aspect_ratio, q.min_gauss_jacobian, q.n_inverted
    );
    for (name, faces) in &mesh.face_sets {
        println!("face set {name}: {} faces", faces.len());
    }
    if let Some(path) = args.out {
        let file =
            std::fs::File::create(&path).with_context(|| format!("creating {}", path.display()))?;
        crate::vtu::write_vtu(BufWriter::new(file), &mesh, &[])
            .with_context(|| format!("writing {}", path.display()))?;
        println!("wrote {}", path.display());
    }
    Ok(())
}
