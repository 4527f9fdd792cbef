//! `spp export-inp`: the job of `spp simulate` (same flags) as an
//! Abaqus/CalculiX input deck; see `src/peer/inp.rs` and `docs/peers.md`.

use super::job_args::JobArgs;
use crate::peer::inp::{job_deck, DeckOptions, ElementType, Procedure};
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;

#[derive(Args, Clone, Debug)]
pub struct ExportInpArgs {
    #[command(flatten)]
    pub job: JobArgs,
    /// Element type of every brick.
    #[arg(long, value_enum, default_value_t = ElementType::default())]
    pub element: ElementType,
    /// Quasi-static (*STATIC) or implicit dynamics (*DYNAMIC, with density).
    #[arg(long, value_enum, default_value_t = Procedure::default())]
    pub procedure: Procedure,
    /// Leave out the displacement field (U every increment in the results
    /// file, `.frd` for CalculiX); the printed reactions are always written.
    #[arg(long)]
    pub no_field_output: bool,
    /// The input deck to write (for CalculiX: `ccx -i <name without .inp>`).
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: ExportInpArgs) -> anyhow::Result<()> {
    let options = DeckOptions {
        element: args.element,
        procedure: args.procedure,
        field_output: !args.no_field_output,
    };
    let deck = job_deck(&args.job.params(), &options)?;
    std::fs::write(&args.out, &deck).with_context(|| format!("writing {}", args.out.display()))?;
    println!(
        "wrote {} ({} lines, element {}, {:?})",
        args.out.display(),
        deck.lines().count(),
        args.element.keyword(),
        args.procedure
    );
    Ok(())
}
