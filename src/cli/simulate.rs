//! `spp simulate`: one SPP run with a progress line per increment on stderr
//! (a progress bar with u, the increment and an ETA on a terminal), the
//! HDF5 result file, and a summary at the end.

use super::job_args::JobArgs;
use super::progress::Progress;
use crate::params::JobParams;
use crate::simulation::{run_simulation, Output};
use clap::Args;
use spp_solver::nonlinear::Control;
use spp_solver::spp::SppSummary;
use std::path::PathBuf;
use std::time::Instant;

/// The job flags (see `JobArgs`) and how to run and store the solve.
#[derive(Args, Clone, Debug)]
pub struct SimulateArgs {
    #[command(flatten)]
    pub job: JobArgs,
    /// Solver threads; by default 2 (1 on a one-core machine): on 2 cores a
    /// single run to separation (s = 0.5) takes 0.61 of the wall time of one
    /// thread (BENCHMARKS.md); more threads are not measured. Results differ
    /// between thread counts in the last digits, since the assembly sums in
    /// another order (a coarse run's peaks agree to 7 digits), and are
    /// identical run to run for a given count. The service's pool runs each
    /// job on one thread and as many jobs as it has cores.
    #[arg(long, default_value_t = default_threads())]
    pub threads: usize,
    /// Result file (HDF5, schema spp-result/2; see docs/results.md).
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

/// Two solver threads, or one where the machine has one core.
fn default_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(2))
}

impl SimulateArgs {
    pub fn params(&self) -> JobParams {
        self.job.params()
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
    // Positions in micrometres of travel; the run usually stops at
    // separation, before u_max, so the ETA is an upper bound.
    let u_max = params.to_spp(args.threads).u_max();
    let progress = Progress::new((1e3 * u_max).round() as u64, "um");
    let s = run_simulation(&params, output, args.threads, |rec, report| {
        n += 1;
        if verbose {
            for f in &report.failures {
                progress.line(&format!("    cut back: {f}"));
            }
            for k in &report.kept_states {
                progress.line(&format!("    kept: {k}"));
            }
            let t = &report.timings;
            progress.line(&format!(
                "    step {:.3e}  active-set passes {} (pending {})  assembly {:.2}s  factor {:.2}s  solve {:.2}s  residuals {:?}",
                report.step,
                report.active_set_passes,
                report.active_set_pending,
                t.assembly.as_secs_f64(),
                t.factorization.as_secs_f64(),
                t.solve.as_secs_f64(),
                report.residual_history.iter().map(|r| format!("{r:.1e}")).collect::<Vec<_>>()
            ));
        }
        if progress.is_bar() {
            progress.set(
                (1e3 * rec.u).round() as u64,
                format!(
                    "inc {n} u {:.4} mm Fs {:+.3e} N Fn {:+.3e} N",
                    rec.u,
                    rec.shear_force(),
                    rec.normal_force()
                ),
            );
            return Control::Continue;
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
    });
    progress.finish();
    let s = match s {
        Ok(s) => s,
        Err(e) => {
            if verbose {
                print_failed_attempts(&e);
            }
            return Err(e);
        }
    };
    print_summary(&s);
    println!("wall time {:.1} s", start.elapsed().as_secs_f64());
    if let Some(p) = &args.out {
        println!("wrote {}", p.display());
    }
    Ok(())
}

/// The run's figures on stdout.
fn print_summary(s: &SppSummary) {
    println!(
        "peak shear force   {:.6e} N at u = {:.4} mm",
        s.peak_shear_force, s.u_at_peak_shear
    );
    println!(
        "peak normal force  {:.6e} N at u = {:.4} mm",
        s.peak_normal_force, s.u_at_peak_normal
    );
    println!("mesh {} nodes  {} equations", s.nodes, s.free_dofs);
    println!(
        "increments {}  Newton iterations {} (+ {} in failed attempts)  separated {}  final u {:.4} mm",
        s.increments, s.newton_iterations, s.failed_newton_iterations, s.separated, s.final_u
    );
    println!(
        "max penetration {:.3e} mm  max kinetic energy {:.3e} N mm  pattern rebuilds {}",
        s.max_penetration, s.max_kinetic_energy, s.pattern_rebuilds
    );
    println!(
        "driver work {:.4e} N mm  friction {:.4e}  damping {:.4e}  integrator {:.4e}  unaccounted {:.4e} N mm",
        s.driver_work, s.friction_energy, s.damping_energy, s.integrator_energy, s.unaccounted_energy
    );
    println!(
        "factorizations {}  GMRES iterations {}  LU analyses {} ({} new orderings)  floored pivots {}",
        s.factorizations, s.gmres_iterations, s.lu_analyses, s.lu_orderings, s.floored_pivots
    );
}

/// The attempts of the increment a failed run could not pass (the driver
/// reports attempts only with an accepted increment).
fn print_failed_attempts(e: &anyhow::Error) {
    use spp_solver::nonlinear::SolveError;
    use spp_solver::spp::SppError;
    if let Some(SppError::Solve(SolveError::NoConvergence { attempts, .. })) = e.downcast_ref() {
        for a in attempts {
            eprintln!("    failed: {a}");
        }
    }
}
