//! Fill-reducing orders for [`super::SymmetricLu`]: METIS's nested
//! dissection of a (sub)graph, AMD of a subgraph, and the order for two
//! parts coupled by few entries (two bodies in contact) built from them.

use super::super::{CscPattern, LinearSolverError};
use std::sync::Mutex;

/// Serializes the calls into METIS (see `dissection_of_subgraph`).
static METIS_CALLS: Mutex<()> = Mutex::new(());

/// Whether unknown c of part 1 is coupled to part 0 (`parts[i]` 0 or 1).
pub(super) fn on_separator(p: &CscPattern, parts: &[u8], c: usize) -> bool {
    parts[c] == 1
        && p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]]
            .iter()
            .any(|&r| parts[r] == 0)
}

/// The class of every unknown for `two_part_order`: its part, or 2 on the
/// separator (the unknowns of part 1 coupled to part 0).
pub(super) fn classes(p: &CscPattern, parts: &[u8]) -> Vec<u8> {
    (0..p.n)
        .map(|c| {
            if on_separator(p, parts, c) {
                2
            } else {
                parts[c]
            }
        })
        .collect()
}

/// A fill-reducing order for unknowns in two parts coupled by few entries
/// (two bodies in contact), by `classes`: nested dissection (METIS) within
/// part 0, then within part 1 without the separator, then AMD within the
/// separator. Parts 0 and 1 without the separator are then independent
/// subtrees of the elimination tree, which `Structure::analyze` gives one
/// thread each.
pub(super) fn two_part_order(
    p: &CscPattern,
    class: &[u8],
) -> Result<Vec<usize>, LinearSolverError> {
    let n = p.n;
    let mut fwd = Vec::with_capacity(n);
    for g in 0..3u8 {
        let members: Vec<usize> = (0..n).filter(|&c| class[c] == g).collect();
        if g < 2 {
            fwd.extend(dissection_of_subgraph(p, &members)?);
        } else {
            fwd.extend(amd_of_subgraph(p, &members)?);
        }
    }
    Ok(fwd)
}

/// The pattern of the subgraph `members` (ascending) induces, in local
/// indices (which ascend with the global ones, so columns stay sorted),
/// without its diagonal when `diagonal` is false.
fn induced(p: &CscPattern, members: &[usize], diagonal: bool) -> (Vec<usize>, Vec<usize>) {
    let mut local = vec![usize::MAX; p.n];
    for (i, &c) in members.iter().enumerate() {
        local[c] = i;
    }
    let mut col_ptr = vec![0];
    let mut row_idx = Vec::new();
    for (i, &c) in members.iter().enumerate() {
        row_idx.extend(
            p.row_idx[p.col_ptr[c]..p.col_ptr[c + 1]]
                .iter()
                .map(|&r| local[r])
                .filter(|&r| r != usize::MAX && (diagonal || r != i)),
        );
        col_ptr.push(row_idx.len());
    }
    (col_ptr, row_idx)
}

/// `members` (ascending) in METIS's nested-dissection order of the subgraph
/// they induce.
pub(super) fn dissection_of_subgraph(
    p: &CscPattern,
    members: &[usize],
) -> Result<Vec<usize>, LinearSolverError> {
    let m = members.len();
    if m == 0 {
        return Ok(Vec::new());
    }
    let (col_ptr, row_idx) = induced(p, members, false);
    // METIS indexes in 32 bits.
    if row_idx.len() >= metis_sys::idx_t::MAX as usize {
        return Err(LinearSolverError::IndexRange {
            n: p.n,
            entries: row_idx.len(),
        });
    }
    let to_idx = |v: &[usize]| -> Vec<metis_sys::idx_t> {
        v.iter().map(|&x| x as metis_sys::idx_t).collect()
    };
    let (mut xadj, mut adjncy) = (to_idx(&col_ptr), to_idx(&row_idx));
    let mut nvtxs = m as metis_sys::idx_t;
    let (mut perm, mut iperm) = (vec![0; m], vec![0; m]);
    // One METIS call at a time in the process: METIS (GKlib) replaces the
    // SIGABRT and SIGTERM handlers for the length of a call and puts the
    // saved ones back at its end, so two calls that overlap (two solves in
    // the service's worker pool) could leave its handler installed, and a
    // later SIGTERM would jump into a finished call's stack.
    let _serial = METIS_CALLS.lock().unwrap_or_else(|e| e.into_inner());
    // SAFETY: xadj (m + 1 entries) and adjncy (xadj[m] entries, all in
    // 0..m, no self loops) are a valid CSR graph; perm and iperm hold m
    // entries; null vertex weights and options select METIS's defaults.
    let status = unsafe {
        metis_sys::METIS_NodeND(
            &mut nvtxs,
            xadj.as_mut_ptr(),
            adjncy.as_mut_ptr(),
            std::ptr::null_mut(),
            std::ptr::null_mut(),
            perm.as_mut_ptr(),
            iperm.as_mut_ptr(),
        )
    };
    if status != metis_sys::rstatus_et_METIS_OK {
        return Err(LinearSolverError::Metis {
            n: p.n,
            status: status as i32,
        });
    }
    Ok(perm.iter().map(|&i| members[i as usize]).collect())
}

/// `members` (ascending) in AMD order of the subgraph they induce.
fn amd_of_subgraph(p: &CscPattern, members: &[usize]) -> Result<Vec<usize>, LinearSolverError> {
    use faer::dyn_stack::{MemBuffer, MemStack};
    use faer::sparse::linalg::amd;
    let m = members.len();
    if m == 0 {
        return Ok(Vec::new());
    }
    let oom = LinearSolverError::OutOfMemory { n: p.n };
    let (col_ptr, row_idx) = induced(p, members, true);
    let sub = faer::sparse::SymbolicSparseColMatRef::new_checked(m, m, &col_ptr, None, &row_idx);
    let (mut perm, mut inv) = (vec![0usize; m], vec![0usize; m]);
    let mut mem =
        MemBuffer::try_new(amd::order_scratch::<usize>(m, row_idx.len())).map_err(|_| oom)?;
    amd::order(
        &mut perm,
        &mut inv,
        sub,
        Default::default(),
        MemStack::new(&mut mem),
    )
    .map_err(|_| oom)?;
    Ok(perm.iter().map(|&i| members[i]).collect())
}
