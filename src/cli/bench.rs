//! `spp bench-newton`: one Newton iteration on the two-body SPP mesh, timed
//! phase by phase (assembly with tangent, numeric Cholesky factorization,
//! solve), next to faer's own high-level sparse Cholesky of the same matrix,
//! with the process's peak memory. Results feed BENCHMARKS.md.

use super::geometry::GeometryArgs;
use clap::Args;
use spp_solver::element::solid::Formulation;
use spp_solver::linalg::{CscMatrix, LinearSolver, SparseCholesky, SparseLu, SymmetricLu};
use spp_solver::material::NeoHooke;
use spp_solver::mesh::spp_mesh;
use spp_solver::nonlinear::IncrementalSystem;
use spp_solver::problem::{prescribe, Problem};
use std::time::{Duration, Instant};

#[derive(Args)]
pub struct BenchArgs {
    #[command(flatten)]
    pub geometry: GeometryArgs,
    /// Threads for assembly and factorization.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Repetitions of each timed phase (the median is reported).
    #[arg(long, default_value_t = 3)]
    pub repeat: usize,
    /// Also time the LU factorizations that precondition GMRES in the SPP
    /// runs: faer's LU in f64 and f32, and SymmetricLu.
    #[arg(long)]
    pub lu: bool,
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn time<T>(repeat: usize, mut f: impl FnMut() -> T) -> (Duration, T) {
    let mut times = Vec::with_capacity(repeat);
    let mut out = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        out = Some(f());
        times.push(t.elapsed());
    }
    (median(times), out.unwrap())
}

/// Peak resident memory of this process (MiB), from /proc/self/status.
fn peak_memory_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

pub fn run(args: BenchArgs) -> anyhow::Result<()> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(args.threads)
        .build()?;
    faer::set_global_parallelism(if args.threads > 1 {
        faer::Par::rayon(args.threads)
    } else {
        faer::Par::Seq
    });
    pool.install(|| bench(&args))
}

fn bench(args: &BenchArgs) -> anyhow::Result<()> {
    let t = Instant::now();
    let mesh = spp_mesh(&args.geometry.geometry())?;
    let t_mesh = t.elapsed();
    let (n_nodes, n_elements) = (mesh.n_nodes(), mesh.n_elements());
    // Bottom face fixed, top face driven 1 mm in y: one large first iteration.
    let fixed = mesh.node_sets["bottom_fixed"].clone();
    let driven = mesh.node_sets["top_driven"].clone();
    let mut bc: Vec<_> = (0..3).flat_map(|c| prescribe(&fixed, c, 0.0)).collect();
    bc.extend(prescribe(&driven, 0, 0.0));
    bc.extend(prescribe(&driven, 1, 1.0));
    bc.extend(prescribe(&driven, 2, 0.0));
    bc.sort_by_key(|p| p.dof);
    let t = Instant::now();
    let mut problem = Problem::new(mesh, NeoHooke::PDMS, Formulation::MeanDilatation, bc, &[]);
    let t_setup = t.elapsed();
    let n = problem.n_free();
    let u = vec![0.0; n];
    let mut r = vec![0.0; n];
    let mut k = problem.new_tangent();
    let nnz = k.pattern.nnz();
    let (t_assembly, _) = time(args.repeat, || {
        problem.evaluate(1.0, &u, &mut r, Some(&mut k)).unwrap()
    });
    let (t_residual, _) = time(args.repeat, || {
        problem.evaluate(1.0, &u, &mut r, None).unwrap()
    });

    let mut chol = SparseCholesky::new(args.threads);
    let (t_symbolic, _) = time(1, || chol.analyze(&k.pattern).unwrap());
    let (t_factor, _) = time(args.repeat, || chol.factorize(&k).unwrap());
    let mut x = r.clone();
    let (t_solve, _) = time(args.repeat, || {
        x.copy_from_slice(&r);
        chol.solve_in_place(&mut x).unwrap()
    });
    // Check the solve: relative residual of K x = r.
    let mut kx = vec![0.0; n];
    k.mul_vec(&x, &mut kx);
    let rel = kx
        .iter()
        .zip(&r)
        .map(|(a, b)| (a - b).powi(2))
        .sum::<f64>()
        .sqrt()
        / r.iter().map(|v| v * v).sum::<f64>().sqrt();

    // faer's own high-level sparse Cholesky on the same matrix.
    let p = &k.pattern;
    let sym =
        faer::sparse::SymbolicSparseColMatRef::new_checked(n, n, &p.col_ptr, None, &p.row_idx);
    let mat = faer::sparse::SparseColMatRef::new(sym, &k.values);
    let faer_symbolic =
        faer::sparse::linalg::solvers::SymbolicLlt::try_new(sym, faer::Side::Lower)?;
    let (t_faer, _) = time(args.repeat, || {
        faer::sparse::linalg::solvers::Llt::try_new_with_symbolic(
            faer_symbolic.clone(),
            mat,
            faer::Side::Lower,
        )
        .expect("SPD")
    });
    let lu_times = args.lu.then(|| lu_timings(args, &k, &r)).transpose()?;

    let iteration = t_assembly + t_factor + t_solve;
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    println!(
        "mesh s = {} mm: {n_nodes} nodes, {n_elements} elements, {n} free dofs, {nnz} nonzeros; threads {}",
        args.geometry.mesh_size, args.threads
    );
    println!("mesh generation      {:9.1} ms", ms(t_mesh));
    println!(
        "pattern + scatter map {:8.1} ms (once per mesh)",
        ms(t_setup)
    );
    println!(
        "assembly (f + K)     {:9.1} ms  ({:.1}% of the iteration)",
        ms(t_assembly),
        100.0 * t_assembly.as_secs_f64() / iteration.as_secs_f64()
    );
    println!("assembly (f only)    {:9.1} ms", ms(t_residual));
    println!(
        "symbolic Cholesky    {:9.1} ms (once per pattern)",
        ms(t_symbolic)
    );
    println!("numeric LL^T         {:9.1} ms", ms(t_factor));
    println!(
        "solve                {:9.1} ms  (relative residual {rel:.1e})",
        ms(t_solve)
    );
    println!("faer Llt (high-level){:9.1} ms", ms(t_faer));
    if let Some(lu) = &lu_times {
        print_lu(lu);
    }
    println!("one Newton iteration {:9.1} ms", ms(iteration));
    if let Some(mib) = peak_memory_mib() {
        println!("peak memory          {mib:9.0} MiB");
    }
    Ok(())
}

/// The LU timings of [`bench`] (`--lu`): faer's LU (symbolic, symbolic
/// reusing the ordering, numeric f64, numeric f32, f32 solve) and the
/// project's symmetric-structure LU (symbolic, numeric, solve).
struct LuTimes {
    faer: [Duration; 5],
    symmetric: [Duration; 3],
    factor_entries: usize,
    /// Largest difference of the two f32 solutions, relative.
    difference: f64,
}

// The LU: symbolic analysis with a fresh COLAMD ordering, and of a new
// pattern of the same size (as contact makes) reusing that ordering;
// numeric factorization in f64 and in f32 (the GMRES preconditioner of
// the SPP runs) and the f32 solve.
fn lu_timings(args: &BenchArgs, k: &CscMatrix, r: &[f64]) -> anyhow::Result<LuTimes> {
    let mut lu = SparseLu::new(args.threads);
    let (symbolic, _) = time(1, || lu.analyze(&k.pattern).unwrap());
    let (numeric, _) = time(args.repeat, || lu.factorize(k).unwrap());
    let again = std::sync::Arc::new((*k.pattern).clone());
    let (reused, _) = time(1, || lu.analyze(&again).unwrap());
    let mut lu32 = SparseLu::single_precision(args.threads);
    lu32.analyze(&k.pattern)?;
    let (numeric32, _) = time(args.repeat, || lu32.factorize(k).unwrap());
    let mut y = r.to_vec();
    let (solve32, _) = time(args.repeat.max(5), || {
        y.copy_from_slice(r);
        lu32.solve_in_place(&mut y).unwrap()
    });
    let mut sym_lu = SymmetricLu::new(args.threads);
    let (sym_symbolic, _) = time(1, || sym_lu.analyze(&k.pattern).unwrap());
    let (sym_numeric, _) = time(args.repeat, || sym_lu.factorize(k).unwrap());
    let mut z = r.to_vec();
    let (sym_solve, _) = time(args.repeat.max(5), || {
        z.copy_from_slice(r);
        sym_lu.solve_in_place(&mut z).unwrap()
    });
    let diff = z
        .iter()
        .zip(&y)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / y.iter().fold(0.0, |a: f64, v| a.max(v.abs()));
    Ok(LuTimes {
        faer: [symbolic, reused, numeric, numeric32, solve32],
        symmetric: [sym_symbolic, sym_numeric, sym_solve],
        factor_entries: sym_lu.factor_entries(),
        difference: diff,
    })
}

fn print_lu(lu: &LuTimes) {
    let ms = |d: Duration| d.as_secs_f64() * 1e3;
    let [symbolic, reused, numeric, numeric32, solve32] = lu.faer;
    let (sym, entries, diff) = (lu.symmetric, lu.factor_entries, lu.difference);
    println!(
        "symbolic LU          {:9.1} ms (COLAMD; {:.1} ms reusing the ordering)",
        ms(symbolic),
        ms(reused)
    );
    println!("numeric LU           {:9.1} ms", ms(numeric));
    println!(
        "numeric LU in f32    {:9.1} ms (solve {:.2} ms)",
        ms(numeric32),
        ms(solve32)
    );
    println!(
        "symmetric-structure LU (f32, no row exchanges): symbolic {:.1} ms, numeric {:.1} ms, solve {:.2} ms; {entries} factor entries; max difference from the f32 LU's solution {diff:.1e} (relative)",
        ms(sym[0]),
        ms(sym[1]),
        ms(sym[2])
    );
}
