//! The workflow's fitting and decision logic against a cheap analytic
//! surrogate of the SPP forces. This tests the optimizer, the
//! interpolation, the G scaling and the verdict rule, NOT the physics: the
//! surrogate only has the same structure (forces proportional to G at
//! fixed W / G and tau0 / G, adhesion relatively stronger at small l_x and
//! pulling the substrates together, tip contact pushing them apart at
//! l_z = 1).

use super::model::{Effect, ForceModel, ModelPoint, Request, SimCurve};
use super::synth::{synthesize, SynthSpec};
use super::{observe, run, Settings};

/// Forces of the surrogate at driver displacement u (mm) for a request.
fn forces(q: &Request, u: f64) -> (f64, f64) {
    let c = q.config;
    let p = q.point;
    let g = p.shear_modulus;
    let s = (u - 0.1).max(0.0);
    // mu sets where the rise bends over (as A does), not the initial slope:
    // G and mu are then separable, as in the simulations.
    let (l_s, l_n) = (1.0 + 4.0 * p.mu, 3.0 - 2.0 * p.mu);
    let size = c.lx * c.hc / 2.8;
    let mut shear = g * size * 0.35 * l_s * (s / l_s).tanh();
    let mut normal = g * size * 0.3 * l_n * (s / l_n).tanh();
    let w = p.adhesion_work / g;
    let contact = (s / 0.4).tanh();
    shear += g * 0.05 * w * (1.1 - c.lx) * (s / 2.5).tanh();
    normal -= g * 0.02 * w * contact;
    let t = p.shear_strength / g;
    shear += g * 20.0 * t * c.lx * contact;
    if p.tip_contact && c.lz() > 0.9 {
        normal += g * 0.2 * size * (s / 1.5).tanh();
    }
    (shear, normal)
}

struct Surrogate {
    calls: usize,
}

impl ForceModel for Surrogate {
    fn evaluate(&mut self, r: &[Request]) -> anyhow::Result<Vec<SimCurve>> {
        self.calls += r.len();
        Ok(r.iter()
            .map(|q| {
                let u: Vec<f64> = (0..=(q.u_max / 0.2).ceil() as usize)
                    .map(|i| (0.2 * i as f64).min(q.u_max))
                    .collect();
                let (shear, normal) = u.iter().map(|&v| forces(q, v)).unzip();
                SimCurve { u, shear, normal }
            })
            .collect())
    }
}

fn workflow(hidden: ModelPoint, configurations: Vec<(f64, f64)>, seed: u64) -> super::Report {
    let spec = SynthSpec {
        configurations,
        point: hidden,
        u_max: 5.0,
        noise: 0.02,
        seed,
        origin_range: (0.5, 2.0),
        sample_step: 0.01,
        pillar_height: 4.8,
        imperfections: Default::default(),
    };
    let runs = synthesize(&spec, &mut Surrogate { calls: 0 }).unwrap();
    let obs: Vec<_> = runs
        .iter()
        .map(|r| {
            let text = r.to_text();
            let back = crate::measured::MeasuredRun::parse(&r.name, &text).unwrap();
            observe(&back, 0.2, 0.6).unwrap()
        })
        .collect();
    let (mut cal, mut conf) = (Surrogate { calls: 0 }, Surrogate { calls: 0 });
    let report = run(&obs, &Settings::default(), &mut cal, &mut conf).unwrap();
    eprintln!(
        "surrogate: verdict {}, gap {:.4} -> {:.4}, parameters {:?}, ranking {:?}, {} + {} runs",
        report.verdict,
        report.gap_before,
        report.gap_after,
        report.parameters,
        report
            .ranking
            .iter()
            .map(|c| (c.effect, c.delta_bic, c.gap))
            .collect::<Vec<_>>(),
        cal.calls,
        conf.calls
    );
    report
}

/// Whether the 95% interval of `name` admits `truth`.
fn admits(r: &super::Report, name: &str, truth: f64) -> bool {
    let p = &r.parameters[name];
    let i = p.interval.unwrap_or_else(|| panic!("{name}: no interval"));
    eprintln!("{name} {} in {i:?}: truth {truth}", p.value);
    p.identifiable && i.admits(truth)
}

fn paper_configurations() -> Vec<(f64, f64)> {
    vec![
        (1.0, 2.8),
        (1.0, 1.8),
        (0.75, 2.8),
        (0.75, 1.8),
        (0.5, 2.8),
        (0.5, 1.8),
    ]
}

// Null data: no effect named, mu within 0.03 of 0.4, G within 5% (the
// rise-fit slopes of 2% noise data), and no candidate's calibrated gap
// above the baseline's (p = 0 is on every candidate's surface).
#[test]
fn surrogate_null_data_name_no_effect() {
    let r = workflow(ModelPoint::baseline(0.4, 0.65), paper_configurations(), 11);
    assert_eq!(r.verdict, "none");
    assert!((r.parameters["mu"].value - 0.4).abs() < 0.03);
    assert!((r.parameters["shear_modulus"].value / 0.65 - 1.0).abs() < 0.05);
    assert!(admits(&r, "mu", 0.4) && admits(&r, "shear_modulus", 0.65));
    assert!(r.gap_after <= r.gap_before + 1e-12);
    for c in r.ranking.iter().filter(|c| c.applicable) {
        assert!(
            c.gap <= r.calibrated_gap + 1e-9,
            "{c:?} vs {}",
            r.calibrated_gap
        );
    }
}

// Hidden adhesion (W = 1 J/m^2 at G = 0.7): the baseline needs mu rising
// as l_x falls; the verdict is adhesion with mu and W recovered, and the
// gap at least halved.
#[test]
fn surrogate_hidden_adhesion_is_named_and_recovered() {
    let hidden = ModelPoint::baseline(0.4, 0.7).with(Effect::Adhesion, 1.0);
    let r = workflow(hidden, paper_configurations(), 12);
    let trend = &r.locate.signatures[0];
    assert!(trend.present, "{}", trend.text);
    assert_eq!(r.verdict, "adhesion");
    assert!((r.parameters["mu"].value - 0.4).abs() < 0.05);
    assert!((r.parameters["adhesion_work"].value / 1.0 - 1.0).abs() < 0.3);
    assert!((r.parameters["shear_modulus"].value / 0.7 - 1.0).abs() < 0.05);
    assert!(admits(&r, "mu", 0.4) && admits(&r, "shear_modulus", 0.7));
    assert!(admits(&r, "adhesion_work", 1.0));
    assert!(r.gap_after < 0.5 * r.gap_before);
}

// Hidden tip contact at l_z = 1: located there, and named.
#[test]
fn surrogate_hidden_tip_contact_is_located_at_lz_1() {
    let hidden = ModelPoint::baseline(0.4, 0.65).with(Effect::TipSubstrateContact, 1.0);
    let r = workflow(hidden, vec![(1.0, 4.8), (1.0, 2.8), (0.75, 2.8)], 13);
    assert!(
        r.locate.largest_configuration == "run-01.txt",
        "{:?}",
        r.locate
    );
    assert_eq!(r.verdict, "tip_substrate_contact");
}

// Two predictions covering different points are compared on the points
// both predict: the same count for both, fewer than either alone.
#[test]
fn common_misfits_count_the_same_points() {
    use super::surface::{common_misfits, misfits, Prediction};
    let spec = SynthSpec {
        configurations: vec![(1.0, 2.8)],
        point: ModelPoint::baseline(0.4, 0.65),
        u_max: 3.0,
        noise: 0.02,
        seed: 5,
        origin_range: (0.5, 1.0),
        sample_step: 0.01,
        pillar_height: 4.8,
        imperfections: Default::default(),
    };
    let runs = synthesize(&spec, &mut Surrogate { calls: 0 }).unwrap();
    let obs = vec![observe(&runs[0], 0.2, 0.6).unwrap()];
    let o = &obs[0];
    let exact = |v: &Vec<Option<f64>>| v.iter().map(|x| x.map(|f| f + 0.001)).collect::<Vec<_>>();
    let a: Prediction = vec![(exact(&o.curve.shear), exact(&o.curve.normal))];
    let mut b = a.clone();
    let n_grid = o.grid.len();
    for i in n_grid / 2..n_grid {
        b[0].0[i] = None;
        b[0].1[i] = None;
    }
    let (ma, mb) = common_misfits(&obs, &a, &b);
    let (fa, fb) = (misfits(&obs, &a)[0], misfits(&obs, &b)[0]);
    assert_eq!(ma.n, mb.n);
    assert_eq!(ma.n, fb.n);
    assert!(fa.n > fb.n);
    assert!((ma.sse - mb.sse).abs() <= 1e-12 * ma.sse.max(1e-30));
}

// The bound `POST /v1/discrepancy` checks against the sweep limit holds
// on the runs that cost the most: a named effect completed on all its
// values (hidden adhesion) and tip contact at l_z = 1, where every
// candidate is simulated.
#[test]
fn a_workflow_runs_at_most_the_bound_of_simulations() {
    let bound = super::request::max_jobs_per_configuration(&Settings::default());
    for (hidden, configurations) in [
        (
            ModelPoint::baseline(0.4, 0.7).with(Effect::Adhesion, 1.0),
            paper_configurations(),
        ),
        (
            ModelPoint::baseline(0.4, 0.65).with(Effect::TipSubstrateContact, 1.0),
            vec![(1.0, 4.8), (0.75, 4.8)],
        ),
    ] {
        let n = configurations.len();
        let spec = SynthSpec {
            configurations,
            point: hidden,
            u_max: 5.0,
            noise: 0.02,
            seed: 12,
            origin_range: (0.5, 2.0),
            sample_step: 0.01,
            pillar_height: 4.8,
            imperfections: Default::default(),
        };
        let runs = synthesize(&spec, &mut Surrogate { calls: 0 }).unwrap();
        let obs: Vec<_> = runs.iter().map(|r| observe(r, 0.2, 0.6).unwrap()).collect();
        let (mut cal, mut conf) = (Surrogate { calls: 0 }, Surrogate { calls: 0 });
        run(&obs, &Settings::default(), &mut cal, &mut conf).unwrap();
        let used = cal.calls + conf.calls;
        eprintln!(
            "{n} configurations: {used} simulations, bound {}",
            n * bound
        );
        assert!(used <= n * bound, "{used} > {n} x {bound}");
    }
}
