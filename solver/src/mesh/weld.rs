//! Merging coincident nodes with a spatial hash.
//!
//! Points closer than `tol` (mm; the generators use 1e-9 times the model
//! size) are the same node. Points are binned into cubes of edge `tol * 4`,
//! and each point is compared with the points in the 27 neighbouring bins, so
//! the cost is linear in the number of points.

use std::collections::HashMap;

type Key = [i64; 3];

fn key(p: [f64; 3], cell: f64) -> Key {
    [
        (p[0] / cell).floor() as i64,
        (p[1] / cell).floor() as i64,
        (p[2] / cell).floor() as i64,
    ]
}

fn dist2(a: [f64; 3], b: [f64; 3]) -> f64 {
    (a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)
}

/// Welds coincident points: returns the unique points (first occurrence
/// kept, in order) and, for every input point, its index among them.
pub(crate) fn weld(points: &[[f64; 3]], tol: f64) -> (Vec<[f64; 3]>, Vec<usize>) {
    let cell = 4.0 * tol;
    let mut bins: HashMap<Key, Vec<usize>> = HashMap::new();
    let mut unique: Vec<[f64; 3]> = Vec::new();
    let mut map = Vec::with_capacity(points.len());
    for &p in points {
        let k = key(p, cell);
        let mut found = None;
        'search: for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    if let Some(list) = bins.get(&[k[0] + dx, k[1] + dy, k[2] + dz]) {
                        for &u in list {
                            if dist2(unique[u], p) <= tol * tol {
                                found = Some(u);
                                break 'search;
                            }
                        }
                    }
                }
            }
        }
        let id = found.unwrap_or_else(|| {
            unique.push(p);
            bins.entry(k).or_default().push(unique.len() - 1);
            unique.len() - 1
        });
        map.push(id);
    }
    (unique, map)
}

/// Number of points that coincide (within `tol`) with an earlier point.
pub fn count_coincident(points: &[[f64; 3]], tol: f64) -> usize {
    points.len() - weld(points, tol).0.len()
}

/// Largest absolute coordinate, the length scale for weld tolerances.
pub(crate) fn model_size(points: &[[f64; 3]]) -> f64 {
    points
        .iter()
        .flat_map(|p| p.iter())
        .fold(1.0_f64, |m, v| m.max(v.abs()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mesh_weld_merges_points_within_tolerance_only() {
        let p = [
            [0.0, 0.0, 0.0],
            [1.0, 0.0, 0.0],
            [1e-12, -1e-12, 0.0],
            [1.0 + 5e-10, 0.0, 0.0],
            [0.0, 0.0, 3e-9],
        ];
        let (u, map) = weld(&p, 1e-9);
        assert_eq!(u.len(), 3);
        assert_eq!(map, vec![0, 1, 0, 1, 2]);
        assert_eq!(count_coincident(&p, 1e-9), 2);
    }
}
