//! Greedy element colouring: elements of one colour share no node, so a
//! colour can be assembled in parallel with plain (unsynchronised) writes.

/// Groups element indices into colours; no two elements of a colour share a
/// node. Greedy in element order, which gives 8 to ~30 colours on hex meshes.
pub fn color_elements(n_nodes: usize, elements: &[[usize; 8]]) -> Vec<Vec<usize>> {
    // node -> colours already used by elements touching it, as a bit mask
    // (falls back to a scan for the rare colour beyond 63).
    let mut used: Vec<u128> = vec![0; n_nodes];
    let mut colors: Vec<Vec<usize>> = Vec::new();
    for (e, conn) in elements.iter().enumerate() {
        let mask = conn.iter().fold(0u128, |m, &n| m | used[n]);
        let c = (!mask).trailing_zeros() as usize;
        assert!(
            c < 128,
            "more than 128 colours: mesh connectivity is unusual"
        );
        if c == colors.len() {
            colors.push(Vec::new());
        }
        colors[c].push(e);
        for &n in conn {
            used[n] |= 1u128 << c;
        }
    }
    colors
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_never_share_nodes() {
        // A 4 x 4 x 1 structured grid of hexes.
        let (nx, ny) = (4usize, 4usize);
        let id = |i: usize, j: usize, k: usize| (k * (ny + 1) + j) * (nx + 1) + i;
        let mut els = Vec::new();
        for j in 0..ny {
            for i in 0..nx {
                els.push([
                    id(i, j, 0),
                    id(i + 1, j, 0),
                    id(i + 1, j + 1, 0),
                    id(i, j + 1, 0),
                    id(i, j, 1),
                    id(i + 1, j, 1),
                    id(i + 1, j + 1, 1),
                    id(i, j + 1, 1),
                ]);
            }
        }
        let colors = color_elements(2 * (nx + 1) * (ny + 1), &els);
        assert_eq!(colors.iter().map(Vec::len).sum::<usize>(), els.len());
        assert_eq!(colors.len(), 4);
        for c in &colors {
            let mut seen = std::collections::HashSet::new();
            for &e in c {
                for &n in &els[e] {
                    assert!(seen.insert(n));
                }
            }
        }
    }
}
