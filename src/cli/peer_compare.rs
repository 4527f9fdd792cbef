//! `spp peer-compare`: spp's result file against CalculiX's `.dat` of the
//! deck `spp export-inp` wrote for the same job; prints the markdown table
//! of `src/peer/compare.rs`, optionally an SVG of both curves.

use crate::peer::compare::{compare, markdown, Curve, Timing};
use crate::peer::dat::{parse_dat, peer_history};
use crate::plot::{line_plot, Series, PALETTE};
use crate::results::reader::read_history;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Clone, Debug)]
pub struct PeerCompareArgs {
    /// spp's result file (`spp simulate --out`).
    #[arg(long)]
    pub spp: PathBuf,
    /// CalculiX's printed output of the exported deck (`<job>.dat`).
    #[arg(long)]
    pub dat: PathBuf,
    /// Title of the table.
    #[arg(long, default_value = "spp against CalculiX")]
    pub title: String,
    /// spp's wall time (s).
    #[arg(long)]
    pub spp_seconds: Option<f64>,
    /// CalculiX's wall time (s).
    #[arg(long)]
    pub peer_seconds: Option<f64>,
    /// spp's CPU time, user + system (s).
    #[arg(long)]
    pub spp_cpu_seconds: Option<f64>,
    /// CalculiX's CPU time, user + system (s).
    #[arg(long)]
    pub peer_cpu_seconds: Option<f64>,
    /// Load averages when spp started.
    #[arg(long, default_value = "")]
    pub spp_load: String,
    /// Load averages when CalculiX started.
    #[arg(long, default_value = "")]
    pub peer_load: String,
    /// Also write both force curves against u as an SVG plot.
    #[arg(long)]
    pub svg: Option<PathBuf>,
}

pub fn run(args: PeerCompareArgs) -> anyhow::Result<()> {
    let h = read_history(&args.spp)?;
    let column = |name: &str| {
        h.column(name)
            .with_context(|| format!("{} has no history column {name}", args.spp.display()))
    };
    let spp = Curve::new(
        column("u")?,
        column("shear_force")?,
        column("normal_force")?,
    );
    let text = std::fs::read_to_string(&args.dat)
        .with_context(|| format!("reading {}", args.dat.display()))?;
    let blocks = parse_dat(&text).with_context(|| format!("reading {}", args.dat.display()))?;
    let p = peer_history(&blocks, "TOP_DRIVEN", "BOTTOM_FIXED", "DRIVER")
        .with_context(|| format!("reading {}", args.dat.display()))?;
    let peer = Curve::new(&p.u, &p.shear_force, &p.normal_force);
    let c = compare(&spp, &peer);
    let timing = |seconds, cpu_seconds, load: &str| Timing {
        seconds,
        cpu_seconds,
        load: load.to_string(),
    };
    print!(
        "{}",
        markdown(
            &args.title,
            &c,
            &timing(args.spp_seconds, args.spp_cpu_seconds, &args.spp_load),
            &timing(args.peer_seconds, args.peer_cpu_seconds, &args.peer_load),
            "CalculiX",
        )
    );
    if let Some(path) = &args.svg {
        let series = [
            (&spp, "spp F_s", 0, false, true),
            (&peer, "CalculiX F_s", 1, false, true),
            (&spp, "spp F_n", 0, true, false),
            (&peer, "CalculiX F_n", 1, true, false),
        ]
        .map(|(curve, label, color, dashed, shear)| Series {
            label: label.into(),
            x: &curve.u,
            y: if shear {
                &curve.shear_force
            } else {
                &curve.normal_force
            },
            color: PALETTE[color],
            dashed,
        });
        let svg = line_plot(
            &args.title,
            "driver displacement u (mm)",
            "force (N)",
            &series,
        );
        std::fs::write(path, svg).with_context(|| format!("writing {}", path.display()))?;
    }
    Ok(())
}
