//! `spp discrepancy --measured DIR --out DIR` and `spp synth --out DIR`:
//! the discrepancy workflow and its synthetic data, with their
//! simulations run as sweeps through the queue and an in-process worker
//! pool on a data directory (like `spp serve`, without HTTP).

use super::progress::Progress;
use crate::config::Settings;
use crate::discrepancy::request::check_model_geometry;
use crate::discrepancy::synth::{synthesize, Imperfections, SynthSpec};
use crate::discrepancy::{observe, report, run as run_workflow, ModelPoint, Settings as Workflow};
use crate::local_service::LocalService;
use crate::measured::read_folder;
use anyhow::Context;
use clap::Args;
use std::path::PathBuf;
use std::time::Instant;

/// Where and how the simulations run.
#[derive(Args, Clone, Debug)]
pub struct ServiceArgs {
    /// Data directory of the queue and results (shared with `spp serve`,
    /// which must not be running on it); identical jobs are reused.
    #[arg(long, default_value = "./spp-data")]
    pub data_dir: PathBuf,
    /// Jobs at once, one solver thread each.
    #[arg(long, default_value_t = 2)]
    pub cores: usize,
    /// Element size in the pillars for the simulations (mm).
    #[arg(long, default_value_t = 0.75)]
    pub mesh_size: f64,
    /// Largest substrate element (mm).
    #[arg(long, default_value_t = 2.0)]
    pub substrate_element: f64,
}

#[derive(Args, Clone, Debug)]
pub struct DiscrepancyArgs {
    /// Folder of tribometer files (SPEC 8).
    #[arg(long)]
    pub measured: PathBuf,
    /// Folder for report.json, report.md and the SVG plots.
    #[arg(long)]
    pub out: PathBuf,
    #[command(flatten)]
    pub service: ServiceArgs,
    /// Element size of the confirmation runs (mm); default: --mesh-size.
    #[arg(long)]
    pub final_mesh_size: Option<f64>,
    /// Largest substrate element of the confirmation runs (mm); default:
    /// --substrate-element.
    #[arg(long)]
    pub final_substrate_element: Option<f64>,
    /// Comparison grid step (mm of aligned displacement).
    #[arg(long, default_value_t = 0.2)]
    pub grid_step: f64,
}

#[derive(Args, Clone, Debug)]
pub struct SynthArgs {
    /// Folder for the files (run-01.txt, ...).
    #[arg(long)]
    pub out: PathBuf,
    /// Configurations as l_x:H_c pairs, comma separated.
    #[arg(long, default_value = "1:2.8,0.75:2.8,0.5:2.8,1:1.8,0.75:1.8,0.5:1.8")]
    pub configs: String,
    #[arg(long, default_value_t = 0.4)]
    pub mu: f64,
    /// Shear modulus G (MPa).
    #[arg(long, default_value_t = 0.65)]
    pub shear_modulus: f64,
    /// Work of adhesion W (J/m^2), 0 = none.
    #[arg(long, default_value_t = 0.0)]
    pub adhesion_work: f64,
    /// Range of adhesion (mm); the workflow's candidate uses 0.05.
    #[arg(long, default_value_t = crate::discrepancy::model::ADHESION_RANGE)]
    pub adhesion_range: f64,
    /// Interfacial shear strength tau0 (MPa).
    #[arg(long, default_value_t = 0.0)]
    pub shear_strength: f64,
    /// Tip-substrate contact on.
    #[arg(long)]
    pub tip_contact: bool,
    /// Noise standard deviation as a fraction of each run's peak |force|.
    #[arg(long, default_value_t = 0.02)]
    pub noise: f64,
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Driver travel of the simulations (mm); they also stop at the snap.
    #[arg(long, default_value_t = 5.0)]
    pub u_max: f64,
    /// Displacement between samples (mm).
    #[arg(long, default_value_t = 0.01)]
    pub sample_step: f64,
    /// The unknown origin is drawn from [origin_min, origin_max] (mm).
    #[arg(long, default_value_t = 0.5)]
    pub origin_min: f64,
    #[arg(long, default_value_t = 2.0)]
    pub origin_max: f64,
    /// Load-cell drift: a linear trend, this fraction of each run's peak
    /// |force| per mm of logged displacement.
    #[arg(long, default_value_t = 0.0)]
    pub drift: f64,
    /// Stick-slip near the shear peak: a sawtooth of this peak-to-peak
    /// fraction of each run's peak |force|.
    #[arg(long, default_value_t = 0.0)]
    pub stick_slip: f64,
    /// Period of the stick-slip sawtooth (mm).
    #[arg(long, default_value_t = 0.2)]
    pub stick_slip_period: f64,
    /// The sawtooth acts within this distance of the shear peak (mm).
    #[arg(long, default_value_t = 0.5)]
    pub stick_slip_window: f64,
    /// Each run's true l_x differs from the stated one by up to this
    /// (uniform); the header states the nominal value.
    #[arg(long, default_value_t = 0.0)]
    pub lx_error: f64,
    /// Uneven sampling: each sample moves by up to +-jitter/2 of the sample
    /// step, in [0, 1).
    #[arg(long, default_value_t = 0.0)]
    pub sample_jitter: f64,
    #[command(flatten)]
    pub service: ServiceArgs,
}

/// Parses `1:2.8,0.75:2.8` into (l_x, H_c) pairs.
pub fn parse_configs(s: &str) -> anyhow::Result<Vec<(f64, f64)>> {
    s.split(',')
        .map(|pair| {
            let (a, b) = pair
                .split_once(':')
                .with_context(|| format!("configuration `{pair}` is not l_x:H_c"))?;
            let lx: f64 = a
                .trim()
                .parse()
                .with_context(|| format!("l_x `{a}` is not a number"))?;
            let hc: f64 = b
                .trim()
                .parse()
                .with_context(|| format!("H_c `{b}` is not a number"))?;
            Ok((lx, hc))
        })
        .collect()
}

fn settings(s: &ServiceArgs) -> Settings {
    Settings {
        data_dir: s.data_dir.clone(),
        cores: s.cores,
        ..Settings::default()
    }
}

fn runtime() -> anyhow::Result<tokio::runtime::Runtime> {
    Ok(tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()?)
}

pub fn run_discrepancy(args: DiscrepancyArgs) -> anyhow::Result<()> {
    let t = Instant::now();
    let runs = read_folder(&args.measured)?;
    for r in &runs {
        check_model_geometry(&r.name, &r.configuration()?)?;
    }
    let margin = 0.6;
    let obs = runs
        .iter()
        .map(|r| observe(r, args.grid_step, margin))
        .collect::<Result<Vec<_>, _>>()?;
    eprintln!(
        "spp discrepancy: {} measured runs in {}",
        obs.len(),
        args.measured.display()
    );
    let s = args.service.clone();
    let final_mesh = (
        args.final_mesh_size.unwrap_or(s.mesh_size),
        args.final_substrate_element.unwrap_or(s.substrate_element),
    );
    let report = runtime()?.block_on(async move {
        let svc = LocalService::start(settings(&s)).await?;
        let mut cal = svc.model((s.mesh_size, s.substrate_element), "discrepancy");
        let mut conf = svc.model(final_mesh, "discrepancy-confirm");
        // On a terminal a bar with the stage and an ETA; in a log, a line
        // per stage and the batches' counts every 10 s.
        let progress = Progress::new(100, "%");
        cal.verbose = !progress.is_bar();
        conf.verbose = !progress.is_bar();
        let bar = progress.clone();
        cal.progress = Some(Box::new(move |f, stage| {
            if bar.is_bar() {
                bar.set((100.0 * f).round() as u64, stage.to_string());
            } else {
                eprintln!("[{:3.0}%] {stage}", 100.0 * f)
            }
        }));
        let out = tokio::task::spawn_blocking(move || {
            let r = run_workflow(&obs, &Workflow::default(), &mut cal, &mut conf);
            let counts = (cal.jobs + conf.jobs, cal.reused + conf.reused);
            (r, counts)
        })
        .await;
        progress.finish();
        let failed = !matches!(&out, Ok((Ok(_), _)));
        svc.stop(failed).await;
        let (r, counts) = out?;
        eprintln!("simulations: {} jobs, {} reused", counts.0, counts.1);
        r
    })?;
    report::write(&args.out, &report)?;
    println!(
        "verdict: {}; gap {:.4} -> {:.4}; report in {} ({:.0} s)",
        report.verdict,
        report.gap_before,
        report.gap_after,
        args.out.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The tribometer imperfections of `args`, each within its range.
fn imperfections(args: &SynthArgs) -> anyhow::Result<Imperfections> {
    anyhow::ensure!(args.drift.is_finite(), "--drift must be a number");
    anyhow::ensure!(
        args.stick_slip >= 0.0 && args.stick_slip_period > 0.0 && args.stick_slip_window >= 0.0,
        "--stick-slip must be >= 0, --stick-slip-period > 0 and --stick-slip-window >= 0"
    );
    anyhow::ensure!(
        (0.0..0.5).contains(&args.lx_error) && (0.0..1.0).contains(&args.sample_jitter),
        "--lx-error must be in [0, 0.5) and --sample-jitter in [0, 1)"
    );
    Ok(Imperfections {
        drift: args.drift,
        stick_slip: args.stick_slip,
        stick_slip_period: args.stick_slip_period,
        stick_slip_window: args.stick_slip_window,
        lx_error: args.lx_error,
        sample_jitter: args.sample_jitter,
    })
}

pub fn run_synth(args: SynthArgs) -> anyhow::Result<()> {
    let t = Instant::now();
    let configurations = parse_configs(&args.configs)?;
    anyhow::ensure!(
        args.noise >= 0.0 && args.sample_step > 0.0 && args.origin_max >= args.origin_min,
        "--noise must be >= 0, --sample-step > 0 and --origin-max >= --origin-min"
    );
    let imperfections = imperfections(&args)?;
    let mut point = ModelPoint::baseline(args.mu, args.shear_modulus);
    point.adhesion_work = args.adhesion_work;
    point.adhesion_range = args.adhesion_range;
    point.shear_strength = args.shear_strength;
    point.tip_contact = args.tip_contact;
    let spec = SynthSpec {
        configurations,
        point,
        u_max: args.u_max,
        noise: args.noise,
        seed: args.seed,
        origin_range: (args.origin_min, args.origin_max),
        sample_step: args.sample_step,
        pillar_height: 4.8,
        imperfections,
    };
    let s = args.service.clone();
    let runs = runtime()?.block_on(async move {
        let svc = LocalService::start(settings(&s)).await?;
        let mut model = svc.model((s.mesh_size, s.substrate_element), "synth");
        model.verbose = true;
        let out = tokio::task::spawn_blocking(move || synthesize(&spec, &mut model)).await;
        svc.stop(!matches!(&out, Ok(Ok(_)))).await;
        out?
    })?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    for r in &runs {
        let path = args.out.join(&r.name);
        std::fs::write(&path, r.to_text())
            .with_context(|| format!("writing {}", path.display()))?;
    }
    println!(
        "wrote {} files to {} ({:.0} s)",
        runs.len(),
        args.out.display(),
        t.elapsed().as_secs_f64()
    );
    Ok(())
}
