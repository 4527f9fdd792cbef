//! `spp simulate`: one SPP run with a progress line per increment on stderr,
//! the HDF5 result file, and a summary at the end.

use crate::params::JobParams;
use crate::simulation::{run_simulation, Output};
use clap::Args;
use spp_solver::nonlinear::Control;
use std::path::PathBuf;
use std::time::Instant;

/// The flags are the sweep-spec parameters with dashes (see `JobParams`).
#[derive(Args, Clone, Debug)]
pub struct SimulateArgs {
    /// Lateral overlap l_x = 1 - dx/(2R), in (0, 1].
    #[arg(long, default_value_t = 1.0)]
    pub lx: f64,
    /// Height of contact H_c (mm), in (0, L].
    #[arg(long, default_value_t = 2.8)]
    pub hc: f64,
    /// Coulomb friction coefficient.
    #[arg(long, default_value_t = 0.4)]
    pub mu: f64,
    /// Shear modulus G (MPa).
    #[arg(long, default_value_t = 0.65)]
    pub shear_modulus: f64,
    /// Bulk modulus over shear modulus, K/G.
    #[arg(long, default_value_t = 100.0)]
    pub bulk_ratio: f64,
    /// Element size s in and near the pillars (mm).
    #[arg(long, default_value_t = 0.5)]
    pub mesh_size: f64,
    /// Largest substrate element, reached at the block edges (mm).
    #[arg(long, default_value_t = 1.0)]
    pub substrate_element: f64,
    /// Pillar height L (mm).
    #[arg(long, default_value_t = 4.8)]
    pub pillar_height: f64,
    /// Largest driver displacement (mm); default 2|y0| + 2L (the run stops by itself after separation).
    #[arg(long)]
    pub u_max: Option<f64>,
    /// Driving speed (mm/s).
    #[arg(long, default_value_t = 0.2)]
    pub speed: f64,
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
    /// Finish at the onset of the snap (the quasi-static part only).
    #[arg(long)]
    pub stop_at_snap: bool,
    /// Solver threads.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Result file (HDF5, schema spp-result/1; see docs/results.md).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Store the displacement field every N increments (and the last).
    #[arg(long, default_value_t = 10)]
    pub frame_stride: usize,
    /// Also print, per increment, the failed attempts before it converged,
    /// the active-set passes and the time split.
    #[arg(long)]
    pub verbose: bool,
}

impl SimulateArgs {
    pub fn params(&self) -> JobParams {
        JobParams {
            lx: self.lx,
            hc: self.hc,
            mu: self.mu,
            shear_modulus: self.shear_modulus,
            bulk_ratio: self.bulk_ratio,
            mesh_size: self.mesh_size,
            substrate_element: self.substrate_element,
            pillar_height: self.pillar_height,
            u_max: self.u_max,
            speed: self.speed,
            adhesion_work: self.adhesion_work,
            adhesion_range: self.adhesion_range,
            shear_strength: self.shear_strength,
            tip_contact: self.tip_contact,
            stop_at_snap: self.stop_at_snap,
        }
    }
}

pub fn run(args: SimulateArgs) -> anyhow::Result<()> {
    let params = args.params();
    let start = Instant::now();
    let output = args.out.as_deref().map(|path| Output {
        path,
        frame_stride: args.frame_stride,
    });
    let mut n = 0;
    let verbose = args.verbose;
    let s = run_simulation(&params, output, args.threads, |rec, report| {
        n += 1;
        if verbose {
            for f in &report.failures {
                eprintln!("    cut back: {f}");
            }
            let t = &report.timings;
            eprintln!(
                "    step {:.3e}  active-set passes {} (pending {})  assembly {:.2}s  factor {:.2}s  solve {:.2}s  residuals {:?}",
                report.step,
                report.active_set_passes,
                report.active_set_pending,
                t.assembly.as_secs_f64(),
                t.factorization.as_secs_f64(),
                t.solve.as_secs_f64(),
                report.residual_history.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>()
            );
        }
        eprintln!(
            "inc {n:4}  u {:7.4} mm  Fs {:+.5e} N  Fn {:+.5e} N  CN {:.4e}  CS/CN {:.3}  contact {:4}  stick {:.2}  iters {:2}  t {:6.1}s",
            rec.u,
            rec.shear_force(),
            rec.normal_force(),
            rec.contact_normal_force,
            rec.cs_over_cn(),
            rec.n_contact,
            rec.stick_fraction,
            rec.newton_iterations,
            start.elapsed().as_secs_f64()
        );
        Control::Continue
    })?;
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
    if let Some(p) = &args.out {
        println!("wrote {}", p.display());
    }
    Ok(())
}
