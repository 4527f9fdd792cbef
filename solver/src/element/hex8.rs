//! The 8-node trilinear hexahedron: shape functions, their natural-coordinate
//! gradients and the 2x2x2 Gauss rule.
//!
//! N_a(xi, eta, zeta) = (1 + xi_a xi)(1 + eta_a eta)(1 + zeta_a zeta) / 8 with
//! the node order of [`crate::mesh`].

/// Natural coordinates of the eight nodes.
pub const NODE_XI: [[f64; 3]; 8] = [
    [-1.0, -1.0, -1.0],
    [1.0, -1.0, -1.0],
    [1.0, 1.0, -1.0],
    [-1.0, 1.0, -1.0],
    [-1.0, -1.0, 1.0],
    [1.0, -1.0, 1.0],
    [1.0, 1.0, 1.0],
    [-1.0, 1.0, 1.0],
];

/// Shape function values at `xi`.
pub fn shape(xi: [f64; 3]) -> [f64; 8] {
    let mut n = [0.0; 8];
    for (a, na) in n.iter_mut().enumerate() {
        let c = NODE_XI[a];
        *na = 0.125 * (1.0 + c[0] * xi[0]) * (1.0 + c[1] * xi[1]) * (1.0 + c[2] * xi[2]);
    }
    n
}

/// Gradients dN_a/dxi_j at `xi`.
pub fn shape_gradients(xi: [f64; 3]) -> [[f64; 3]; 8] {
    let mut g = [[0.0; 3]; 8];
    for (a, ga) in g.iter_mut().enumerate() {
        let c = NODE_XI[a];
        let f = [1.0 + c[0] * xi[0], 1.0 + c[1] * xi[1], 1.0 + c[2] * xi[2]];
        ga[0] = 0.125 * c[0] * f[1] * f[2];
        ga[1] = 0.125 * c[1] * f[0] * f[2];
        ga[2] = 0.125 * c[2] * f[0] * f[1];
    }
    g
}

/// Points and weights of the 2x2x2 Gauss-Legendre rule (weights all 1).
pub fn gauss_2x2x2() -> [([f64; 3], f64); 8] {
    let g = 1.0 / 3.0_f64.sqrt();
    let mut out = [([0.0; 3], 1.0); 8];
    for (q, o) in out.iter_mut().enumerate() {
        // Same sign pattern as the nodes, so Gauss point q lies nearest node q.
        let c = NODE_XI[q];
        o.0 = [g * c[0], g * c[1], g * c[2]];
    }
    out
}

/// The Jacobian matrix dx/dxi (row i = component x_i, column j = d/dxi_j) of
/// the map from natural coordinates to the coordinates `x` of the nodes.
pub fn jacobian(x: &[[f64; 3]; 8], dn_dxi: &[[f64; 3]; 8]) -> [[f64; 3]; 3] {
    let mut j = [[0.0; 3]; 3];
    for a in 0..8 {
        for (i, row) in j.iter_mut().enumerate() {
            for (k, v) in row.iter_mut().enumerate() {
                *v += x[a][i] * dn_dxi[a][k];
            }
        }
    }
    j
}

/// Determinant of a 3x3 matrix.
pub fn det3(m: &[[f64; 3]; 3]) -> f64 {
    m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1])
        - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
        + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn partition_of_unity_and_gradients_sum_to_zero() {
        let xi = [0.3, -0.7, 0.1];
        let n = shape(xi);
        assert!((n.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        let g = shape_gradients(xi);
        for j in 0..3 {
            assert!(g.iter().map(|ga| ga[j]).sum::<f64>().abs() < 1e-15);
        }
    }

    #[test]
    fn gradients_match_finite_differences() {
        let xi = [0.2, 0.4, -0.6];
        let g = shape_gradients(xi);
        let h = 1e-6;
        for j in 0..3 {
            let mut p = xi;
            let mut m = xi;
            p[j] += h;
            m[j] -= h;
            let (np, nm) = (shape(p), shape(m));
            for a in 0..8 {
                let fd = (np[a] - nm[a]) / (2.0 * h);
                assert!((fd - g[a][j]).abs() < 1e-9);
            }
        }
    }

    #[test]
    fn gauss_rule_integrates_the_unit_cube_volume() {
        // A 2 x 3 x 4 box has volume 24.
        let x: [[f64; 3]; 8] =
            NODE_XI.map(|c| [1.0 + c[0], 1.5 * (1.0 + c[1]), 2.0 * (1.0 + c[2])]);
        let vol: f64 = gauss_2x2x2()
            .iter()
            .map(|(xi, w)| w * det3(&jacobian(&x, &shape_gradients(*xi))))
            .sum();
        assert!((vol - 24.0).abs() < 1e-12);
    }
}
