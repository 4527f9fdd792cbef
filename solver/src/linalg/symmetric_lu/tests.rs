//! Tests of [`super::SymmetricLu`].

use super::super::{max_abs_diff, test_tridiagonal, CscMatrix, CscPattern, LinearSolver};
use super::SymmetricLu;
use std::sync::Arc;

/// A 3-D grid (7-point stencil) with unsymmetric values, diagonally
/// dominant: supernodes of many sizes, updates across several levels.
fn grid3(n: usize, skew: f64) -> CscMatrix {
    let id = |i: usize, j: usize, l: usize| i + n * (j + n * l);
    let mut cols = vec![Vec::new(); n * n * n];
    for l in 0..n {
        for j in 0..n {
            for i in 0..n {
                let c = &mut cols[id(i, j, l)];
                c.push(id(i, j, l));
                if i > 0 {
                    c.push(id(i - 1, j, l));
                }
                if i + 1 < n {
                    c.push(id(i + 1, j, l));
                }
                if j > 0 {
                    c.push(id(i, j - 1, l));
                }
                if j + 1 < n {
                    c.push(id(i, j + 1, l));
                }
                if l > 0 {
                    c.push(id(i, j, l - 1));
                }
                if l + 1 < n {
                    c.push(id(i, j, l + 1));
                }
            }
        }
    }
    let pattern = Arc::new(CscPattern::from_columns(cols));
    let mut m = CscMatrix::zeros(pattern.clone());
    for c in 0..pattern.n {
        for k in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
            let r = pattern.row_idx[k];
            m.values[k] = if r == c {
                6.5 + 0.01 * (c % 7) as f64
            } else if r < c {
                -1.0 + skew
            } else {
                -1.0 - skew
            };
        }
    }
    m
}

/// Two n^3 grids (parts 0 and 1, unknowns 0..n^3 and n^3..2n^3) coupled
/// between unknown pairs `couplings` (as contact couples two bodies).
fn two_grids(n: usize, couplings: &[(usize, usize)]) -> CscMatrix {
    let g = grid3(n, 0.3);
    let m = n * n * n;
    let mut cols: Vec<Vec<usize>> = (0..2 * m)
        .map(|c| {
            let (off, c) = (c / m * m, c % m);
            let p = &g.pattern;
            p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]]
                .iter()
                .map(|r| r + off)
                .collect()
        })
        .collect();
    for &(a, b) in couplings {
        cols[a].push(b);
        cols[b].push(a);
    }
    let pattern = Arc::new(CscPattern::from_columns(cols));
    let mut out = CscMatrix::zeros(pattern.clone());
    for c in 0..pattern.n {
        for k in pattern.col_ptr[c]..pattern.col_ptr[c + 1] {
            let r = pattern.row_idx[k];
            let gk = g.pattern.position(r % m, c % m);
            out.values[k] = match gk {
                Some(gk) if r / m == c / m => g.values[gk],
                _ => -0.2 - 0.1 * (r < c) as u8 as f64,
            };
        }
    }
    out
}

#[test]
fn two_parts_factor_on_two_threads_with_a_small_top() {
    let n = 10;
    let m = n * n * n;
    // The top face of grid 0 coupled to the bottom face of grid 1.
    let face: Vec<(usize, usize)> = (0..n * n).map(|i| (m - n * n + i, m + i)).collect();
    let a = two_grids(n, &face);
    let parts: Vec<u8> = (0..2 * m).map(|c| (c >= m) as u8).collect();
    let mut lu = SymmetricLu::with_parts(2, parts.clone());
    let e = relative_error(&mut lu, &a);
    assert!(e < 2e-5, "{e:e}");
    // The separator is grid 1's bottom face (n^2 unknowns): the top holds
    // a dense n^2 block, each group one grid.
    let [ea, eb, top] = lu.group_entries();
    assert!(top <= n * n * n * n, "top {top}");
    assert!(ea.abs_diff(eb) * 4 < ea + eb, "{ea} {eb}");
    // Without the parts the elimination tree joins the grids high up: a
    // larger top.
    let mut plain = SymmetricLu::new(2);
    assert!(relative_error(&mut plain, &a) < 2e-5);
    assert!(
        plain.group_entries()[2] > top,
        "{:?}",
        plain.group_entries()
    );
    // Couplings within the separator keep the order; a coupling to an
    // unknown of grid 1 off it needs a new one.
    assert_eq!(lu.stats.orderings, 1);
    let mut more = face.clone();
    more.push((m - n * n, m + 1));
    assert!(relative_error(&mut lu, &two_grids(n, &more)) < 2e-5);
    assert_eq!((lu.stats.analyses, lu.stats.orderings), (2, 1));
    more.push((m - 1, m + n * n + 3));
    assert!(relative_error(&mut lu, &two_grids(n, &more)) < 2e-5);
    assert_eq!((lu.stats.analyses, lu.stats.orderings), (3, 2));
}

fn relative_error(lu: &mut SymmetricLu, m: &CscMatrix) -> f64 {
    let n = m.pattern.n;
    let x: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
    let mut b = vec![0.0; n];
    m.mul_vec(&x, &mut b);
    lu.factorize(m).unwrap();
    lu.solve_in_place(&mut b).unwrap();
    max_abs_diff(&x, &b) / x.iter().fold(0.0f64, |a, v| a.max(v.abs()))
}

#[test]
fn solves_unsymmetric_systems_to_f32_round_off() {
    let mut lu = SymmetricLu::new(1);
    let e = relative_error(&mut lu, &test_tridiagonal(500, 0.3, 2.5));
    assert!(e < 1e-5, "tridiagonal {e:e}");
    // A 3-D grid large enough for dense blocks wider than BLOCK.
    let m = grid3(18, 0.4);
    let e = relative_error(&mut lu, &m);
    assert!(e < 2e-5, "grid {e:e}");
    assert_eq!(lu.floored_pivots, 0);
    assert_eq!(lu.stats.analyses, 2);
    // Refactoring new values on the same pattern: no new analysis, and
    // two threads give the same accuracy.
    let mut m2 = m.clone();
    m2.values.iter_mut().for_each(|v| *v *= 1.5);
    let mut lu2 = SymmetricLu::new(2);
    let e = relative_error(&mut lu2, &m2);
    assert!(e < 2e-5, "grid x 1.5, 2 threads {e:e}");
    // On two threads the tree is split: two groups of subtrees of about
    // equal size and a few supernodes above them.
    let [a, b, top] = lu2.group_sizes();
    assert!(a > 0 && b > 0 && top < (a + b) / 4, "{a} {b} {top}");
    assert_eq!(lu.group_sizes()[1..], [0, 0]);
    let e = relative_error(&mut lu, &m2);
    assert!(e < 2e-5, "refactored {e:e}");
    assert_eq!(lu.stats.analyses, 2);
}

#[test]
fn the_factors_hold_the_symmetric_structure_only() {
    // L + U on the Cholesky structure: less than twice the entries of
    // the lower factor's bound n^2 / 2 on a dense-ish grid, and far
    // fewer than a dense matrix.
    let m = grid3(12, 0.2);
    let mut lu = SymmetricLu::new(1);
    lu.factorize(&m).unwrap();
    let n = m.pattern.n;
    assert!(
        lu.factor_entries() < n * n / 4,
        "{} of {}",
        lu.factor_entries(),
        n * n
    );
}

#[test]
fn zero_pivots_are_floored_and_counted() {
    // [[0, 1], [1, 0]]: elimination without row exchanges meets a zero
    // pivot in either order; the floor (1e-6 of the column's largest
    // entry) replaces it, and the solve stays finite.
    let pattern = Arc::new(CscPattern::from_columns(vec![vec![0, 1], vec![0, 1]]));
    let mut m = CscMatrix::zeros(pattern);
    m.values = vec![0.0, 1.0, 1.0, 0.0];
    let mut lu = SymmetricLu::new(1);
    lu.factorize(&m).unwrap();
    assert_eq!(lu.floored_pivots, 1);
    let mut b = vec![1.0, 2.0];
    lu.solve_in_place(&mut b).unwrap();
    // The factors are those of [[1e-6, 1], [1, 0]] (x = (2, 1 - 2e-6)),
    // whose second pivot -1e6 magnifies f32 round-off in x[0]: 5%.
    assert!(
        (b[0] - 2.0).abs() < 0.1 && (b[1] - 1.0).abs() < 1e-4,
        "{b:?}"
    );
}
