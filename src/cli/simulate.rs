//! `spp simulate`: one SPP run with a progress line per increment on stderr
//! and a summary at the end.

use super::geometry::GeometryArgs;
use clap::Args;
use spp_solver::contact::law::Adhesion;
use spp_solver::nonlinear::Control;
use spp_solver::spp::{run_spp, LinearSolverChoice, SppParams};
use std::path::PathBuf;
use std::time::Instant;

#[derive(Args, Clone, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub geometry: GeometryArgs,
    /// Coulomb friction coefficient.
    #[arg(long, default_value_t = 0.4)]
    pub mu: f64,
    /// Shear modulus G (MPa).
    #[arg(long, default_value_t = 0.65)]
    pub shear_modulus: f64,
    /// Bulk modulus over shear modulus, K/G.
    #[arg(long, default_value_t = 100.0)]
    pub bulk_ratio: f64,
    /// Largest driver displacement (mm); default 2|y0| + 2L (the run stops by itself after separation).
    #[arg(long)]
    pub u_max: Option<f64>,
    /// Driving speed (mm/s).
    #[arg(long, default_value_t = 0.2)]
    pub speed: f64,
    /// Threads for assembly and factorization.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Work of adhesion W (J/m^2); enables adhesion.
    #[arg(long)]
    pub adhesion_work: Option<f64>,
    /// Range of adhesion delta (mm).
    #[arg(long, default_value_t = 0.05)]
    pub adhesion_range: f64,
    /// Interfacial shear strength tau0 (MPa).
    #[arg(long, default_value_t = 0.0)]
    pub shear_strength: f64,
    /// Contact between each pillar tip and the opposite substrate.
    #[arg(long)]
    pub tip_contact: bool,
    /// Linear solver: lagged-lu (default), lagged-cholesky or lu.
    #[arg(long, default_value = "lagged-lu", value_parser = parse_linear_solver)]
    pub linear_solver: LinearSolverChoice,
    /// Result file (HDF5).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

impl SimulateArgs {
    pub fn params(&self) -> SppParams {
        SppParams {
            geometry: self.geometry.geometry(),
            shear_modulus: self.shear_modulus,
            bulk_ratio: self.bulk_ratio,
            friction_coefficient: self.mu,
            u_max: self.u_max,
            speed: self.speed,
            threads: self.threads,
            linear_solver: self.linear_solver,
            tip_contact: self.tip_contact,
            shear_strength: self.shear_strength,
            // 1 J/m^2 = 1e-3 N/mm.
            adhesion: self.adhesion_work.map(|w| Adhesion {
                work: 1e-3 * w,
                range: self.adhesion_range,
            }),
            ..SppParams::default()
        }
    }
}

fn parse_linear_solver(s: &str) -> Result<LinearSolverChoice, String> {
    match s {
        "lu" => Ok(LinearSolverChoice::Lu),
        "lagged-lu" => Ok(LinearSolverChoice::LaggedLu),
        "lagged-cholesky" => Ok(LinearSolverChoice::LaggedCholesky),
        _ => Err(format!(
            "unknown linear solver {s:?}: use lagged-lu, lagged-cholesky or lu"
        )),
    }
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let params = args.params();
    let start = Instant::now();
    let run = run_spp(&params, |rec, _, report| {
        eprintln!(
            "inc {:4}  u {:7.4} mm  Fs {:+.5e} N  Fn {:+.5e} N  CN {:.4e}  CS/CN {:.3}  contact {:4}  stick {:.2}  iters {:2}  cut {}  [asm {:.2}s fac {:.2}s sol {:.2}s]",
            report.increment,
            rec.u,
            rec.shear_force(),
            rec.normal_force(),
            rec.contact_normal_force,
            rec.cs_over_cn(),
            rec.n_contact,
            rec.stick_fraction,
            report.iterations,
            report.cutbacks,
            report.timings.assembly.as_secs_f64(),
            report.timings.factorization.as_secs_f64(),
            report.timings.solve.as_secs_f64()
        );
        Control::Continue
    })?;
    let s = &run.summary;
    println!(
        "peak shear force   {:.6e} N at u = {:.4} mm",
        s.peak_shear_force, s.u_at_peak_shear
    );
    println!(
        "peak normal force  {:.6e} N at u = {:.4} mm",
        s.peak_normal_force, s.u_at_peak_normal
    );
    println!(
        "increments {}  Newton iterations {}  separated {}  final u {:.4} mm",
        s.increments, s.newton_iterations, s.separated, s.final_u
    );
    println!(
        "max penetration {:.3e} mm  max kinetic energy {:.3e} N mm  pattern rebuilds {}",
        s.max_penetration, s.max_kinetic_energy, s.pattern_rebuilds
    );
    println!(
        "factorizations {}  GMRES iterations {}",
        s.factorizations, s.gmres_iterations
    );
    println!("wall time {:.1} s", start.elapsed().as_secs_f64());
    if args.out.is_some() {
        anyhow::bail!("--out: the HDF5 result file is not wired in yet");
    }
    Ok(())
}
