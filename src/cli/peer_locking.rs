//! `spp peer-locking`: the element check of `docs/peers.md`. spp's locking
//! verification cantilever (`src/peer/cantilever.rs`) solved by spp (mean
//! dilatation and plain hex8) and by CalculiX with C3D8, C3D8I and C3D8R on
//! the same mesh; prints each tip deflection against Timoshenko.

use crate::peer::cantilever::Cantilever;
use crate::peer::dat::parse_dat;
use crate::peer::inp::ElementType;
use anyhow::Context;
use clap::Args;
use spp_solver::element::solid::Formulation;
use std::path::PathBuf;
use std::process::Command;

#[derive(Args, Clone, Debug)]
pub struct PeerLockingArgs {
    /// Folder for the decks and CalculiX's files.
    #[arg(long)]
    pub dir: PathBuf,
    /// The CalculiX executable.
    #[arg(long, default_value = "ccx")]
    pub ccx: String,
    /// K / G.
    #[arg(long, default_value_t = 100.0)]
    pub bulk_ratio: f64,
}

pub fn run(args: PeerLockingArgs) -> anyhow::Result<()> {
    let c = Cantilever::new(args.bulk_ratio);
    let reference = c.timoshenko();
    std::fs::create_dir_all(&args.dir)
        .with_context(|| format!("creating {}", args.dir.display()))?;
    println!(
        "Clamped cylinder R = 1 mm, L = 12 mm, {} hex8 (16 around, 48 along), G = 0.65 MPa, K/G = {}, tip shear {:.4e} N; Timoshenko {:.5e} mm\n",
        c.mesh.n_elements(),
        args.bulk_ratio,
        c.force,
        reference
    );
    println!("| code, element | tip deflection (mm) | against Timoshenko |");
    println!("|---|---|---|");
    let row = |name: &str, d: f64| {
        println!(
            "| {name} | {d:.5e} | {:+.1}% |",
            100.0 * (d - reference) / reference
        );
    };
    row(
        "spp, mean-dilatation hex8 (the SPP runs)",
        c.spp_tip_deflection(Formulation::MeanDilatation)?,
    );
    row(
        "spp, plain displacement hex8",
        c.spp_tip_deflection(Formulation::Displacement)?,
    );
    for element in [ElementType::C3d8, ElementType::C3d8i, ElementType::C3d8r] {
        let name = format!("cantilever-{}", element.keyword());
        let inp = args.dir.join(format!("{name}.inp"));
        std::fs::write(&inp, c.deck(element))
            .with_context(|| format!("writing {}", inp.display()))?;
        let log = std::fs::File::create(args.dir.join(format!("{name}.log")))?;
        let status = Command::new(&args.ccx)
            .arg("-i")
            .arg(&name)
            .current_dir(&args.dir)
            .env("OMP_NUM_THREADS", "2")
            .env("CCX_NPROC_EQUATION_SOLVER", "2")
            .stdout(log.try_clone()?)
            .stderr(log)
            .status()
            .with_context(|| format!("running {}", args.ccx))?;
        let dat = args.dir.join(format!("{name}.dat"));
        let text = std::fs::read_to_string(&dat).unwrap_or_default();
        let blocks = parse_dat(&text).with_context(|| format!("reading {}", dat.display()))?;
        match c.peer_tip_deflection(&blocks) {
            Some(d) => row(&format!("CalculiX, {}", element.keyword()), d),
            None => println!(
                "| CalculiX, {} | no result ({status}; see {name}.log) | |",
                element.keyword()
            ),
        }
    }
    Ok(())
}
