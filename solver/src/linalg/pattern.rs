//! Compressed-column sparsity patterns with sorted row indices.

/// A square n x n pattern, row indices sorted within each column.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CscPattern {
    pub n: usize,
    pub col_ptr: Vec<usize>,
    /// Row indices as faer's symbolic view takes them.
    pub row_idx: Vec<usize>,
    /// The same row indices in 32 bits, for the matrix-vector product
    /// (a third less memory traffic per entry than 64-bit indices).
    rows32: Vec<u32>,
}

impl CscPattern {
    fn new(n: usize, col_ptr: Vec<usize>, row_idx: Vec<usize>) -> Self {
        let rows32 = row_idx
            .iter()
            .map(|&r| u32::try_from(r).expect("fewer than 2^32 equations"))
            .collect();
        CscPattern {
            n,
            col_ptr,
            row_idx,
            rows32,
        }
    }

    /// Row indices in 32 bits (the same as `row_idx`).
    pub(crate) fn rows32(&self) -> &[u32] {
        &self.rows32
    }

    /// Builds a pattern from per-column row lists (sorted and deduplicated here).
    pub fn from_columns(columns: Vec<Vec<usize>>) -> Self {
        let n = columns.len();
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for mut rows in columns {
            rows.sort_unstable();
            rows.dedup();
            debug_assert!(rows.last().is_none_or(|&r| r < n));
            row_idx.extend_from_slice(&rows);
            col_ptr.push(row_idx.len());
        }
        CscPattern::new(n, col_ptr, row_idx)
    }

    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Index into the value array of entry (row, col), if present.
    #[inline]
    pub fn position(&self, row: usize, col: usize) -> Option<usize> {
        let (a, b) = (self.col_ptr[col], self.col_ptr[col + 1]);
        self.row_idx[a..b].binary_search(&row).ok().map(|k| a + k)
    }
}

impl CscPattern {
    /// The union of this pattern with extra entries `(row, col)`; returns the
    /// new pattern and, for each entry of `self`, its index in the union.
    pub fn union_with(&self, extra: &mut Vec<(usize, usize)>) -> (CscPattern, Vec<usize>) {
        extra.sort_unstable_by_key(|&(r, c)| (c, r));
        extra.dedup();
        let mut col_ptr = Vec::with_capacity(self.n + 1);
        let mut row_idx = Vec::with_capacity(self.nnz() + extra.len());
        let mut map = vec![0usize; self.nnz()];
        col_ptr.push(0);
        let mut e = 0;
        for c in 0..self.n {
            let (mut k, end) = (self.col_ptr[c], self.col_ptr[c + 1]);
            loop {
                let extra_row = (e < extra.len() && extra[e].1 == c).then(|| extra[e].0);
                match (k < end, extra_row) {
                    (false, None) => break,
                    (true, Some(r)) if r == self.row_idx[k] => {
                        e += 1;
                    }
                    (true, Some(r)) if r < self.row_idx[k] => {
                        row_idx.push(r);
                        e += 1;
                    }
                    (true, _) => {
                        map[k] = row_idx.len();
                        row_idx.push(self.row_idx[k]);
                        k += 1;
                    }
                    (false, Some(r)) => {
                        row_idx.push(r);
                        e += 1;
                    }
                }
            }
            col_ptr.push(row_idx.len());
        }
        (CscPattern::new(self.n, col_ptr, row_idx), map)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn union_merges_sorted_and_maps_old_entries() {
        let p = CscPattern::from_columns(vec![vec![0, 2], vec![1], vec![0, 2]]);
        let mut extra = vec![(1, 0), (2, 0), (0, 1), (2, 1), (1, 1)];
        let (u, map) = p.union_with(&mut extra);
        assert_eq!(u.col_ptr, vec![0, 3, 6, 8]);
        assert_eq!(u.row_idx, vec![0, 1, 2, 0, 1, 2, 0, 2]);
        for c in 0..3 {
            for k in p.col_ptr[c]..p.col_ptr[c + 1] {
                assert_eq!(u.row_idx[map[k]], p.row_idx[k]);
                assert_eq!(u.position(p.row_idx[k], c), Some(map[k]));
            }
        }
    }
}
