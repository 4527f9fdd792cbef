//! Forward-mode automatic differentiation: the dual number `Dual<N>`.
//!
//! A `Dual<N>` carries a value `v` and its gradient `d = dv/dq` with respect
//! to `N` independent variables q. Every arithmetic operation applies the
//! chain rule exactly, so a contact kernel written once in `Dual<24>` (the 24
//! nodal coordinates of a slave and a master facet) returns its residual and
//! its exact 24 x 24 Jacobian together. Units are those of the quantities
//! carried (mm, N, MPa); the type itself is unit-free.
//!
//! The [`Real`] trait abstracts over `f64` and `Dual<N>` so that facet geometry
//! is written once and evaluated in plain `f64` (search, Newton projection) or
//! in dual numbers (kernels). [`V3`] and the functions below are 3-vector
//! helpers for any [`Real`].

use std::ops::{Add, Div, Mul, Neg, Sub};

/// A number with its gradient with respect to `N` variables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Dual<const N: usize> {
    /// Value.
    pub v: f64,
    /// Gradient dv/dq_j.
    pub d: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A constant (zero gradient).
    pub fn constant(v: f64) -> Self {
        Self { v, d: [0.0; N] }
    }
    /// The independent variable number `j` with value `v` (gradient e_j).
    pub fn variable(v: f64, j: usize) -> Self {
        let mut d = [0.0; N];
        d[j] = 1.0;
        Self { v, d }
    }
    /// Chain rule for a scalar function f with f(v) = `fv`, f'(v) = `dfv`.
    fn chain(self, fv: f64, dfv: f64) -> Self {
        let mut d = self.d;
        d.iter_mut().for_each(|x| *x *= dfv);
        Self { v: fv, d }
    }
}

/// Operations shared by `f64` and [`Dual`], enough for facet geometry and the
/// interface laws.
pub trait Real:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + Mul<f64, Output = Self>
    + Div<f64, Output = Self>
{
    /// A constant of this type.
    fn cst(v: f64) -> Self;
    /// The value (drops the derivatives).
    fn val(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
}

impl Real for f64 {
    fn cst(v: f64) -> Self {
        v
    }
    fn val(self) -> f64 {
        self
    }
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
}

impl<const N: usize> Real for Dual<N> {
    fn cst(v: f64) -> Self {
        Self::constant(v)
    }
    fn val(self) -> f64 {
        self.v
    }
    fn sqrt(self) -> Self {
        let s = self.v.sqrt();
        self.chain(s, 0.5 / s)
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    fn add(mut self, o: Self) -> Self {
        self.v += o.v;
        self.d.iter_mut().zip(o.d).for_each(|(a, b)| *a += b);
        self
    }
}
impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    fn sub(mut self, o: Self) -> Self {
        self.v -= o.v;
        self.d.iter_mut().zip(o.d).for_each(|(a, b)| *a -= b);
        self
    }
}
impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    // Product rule: d(ab) = a' b + a b'.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn mul(self, o: Self) -> Self {
        let mut d = self.d;
        d.iter_mut()
            .zip(o.d)
            .for_each(|(a, b)| *a = *a * o.v + self.v * b);
        Self { v: self.v * o.v, d }
    }
}
impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    // Quotient rule: d(a/b) = (a' - (a/b) b') / b.
    #[allow(clippy::suspicious_arithmetic_impl)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.v;
        let v = self.v * inv;
        let mut d = self.d;
        d.iter_mut()
            .zip(o.d)
            .for_each(|(a, b)| *a = (*a - v * b) * inv);
        Self { v, d }
    }
}
impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    fn neg(self) -> Self {
        self.chain(-self.v, -1.0)
    }
}
impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    fn add(mut self, o: f64) -> Self {
        self.v += o;
        self
    }
}
impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    fn sub(mut self, o: f64) -> Self {
        self.v -= o;
        self
    }
}
impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    fn mul(self, o: f64) -> Self {
        self.chain(self.v * o, o)
    }
}
impl<const N: usize> Div<f64> for Dual<N> {
    type Output = Self;
    fn div(self, o: f64) -> Self {
        self.chain(self.v / o, 1.0 / o)
    }
}
impl<const N: usize> Mul<Dual<N>> for f64 {
    type Output = Dual<N>;
    fn mul(self, o: Dual<N>) -> Dual<N> {
        o * self
    }
}
impl<const N: usize> Add<Dual<N>> for f64 {
    type Output = Dual<N>;
    fn add(self, o: Dual<N>) -> Dual<N> {
        o + self
    }
}
impl<const N: usize> Sub<Dual<N>> for f64 {
    type Output = Dual<N>;
    fn sub(self, o: Dual<N>) -> Dual<N> {
        -o + self
    }
}

/// A 3-vector of reals.
pub type V3<T> = [T; 3];

/// Lift an `f64` vector to any [`Real`] (constant).
pub fn lift<T: Real>(a: [f64; 3]) -> V3<T> {
    a.map(T::cst)
}
/// Values of a vector.
pub fn vals<T: Real>(a: V3<T>) -> [f64; 3] {
    a.map(T::val)
}
pub fn add<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
pub fn sub<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
/// s a for a scalar s of the same type.
pub fn scale<T: Real>(s: T, a: V3<T>) -> V3<T> {
    [s * a[0], s * a[1], s * a[2]]
}
pub fn dot<T: Real>(a: V3<T>, b: V3<T>) -> T {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
pub fn cross<T: Real>(a: V3<T>, b: V3<T>) -> V3<T> {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
pub fn norm<T: Real>(a: V3<T>) -> T {
    dot(a, a).sqrt()
}
/// (I - n n) a, the part of `a` orthogonal to the unit vector `n`.
pub fn tangential_part<T: Real>(n: V3<T>, a: V3<T>) -> V3<T> {
    sub(a, scale(dot(n, a), n))
}

#[cfg(test)]
mod tests {
    use super::*;

    // Derivatives are exact up to rounding: tolerance 1e-14 relative.
    #[test]
    fn dual_derivatives_match_analytic_ones() {
        let x = Dual::<2>::variable(1.3, 0);
        let y = Dual::<2>::variable(-0.7, 1);
        // f = x y / (1 + x^2) + sqrt(x^2 + y^2) - 3 y
        let f = x * y / (1.0 + x * x) + (x * x + y * y).sqrt() - 3.0 * y;
        let (xv, yv) = (1.3_f64, -0.7_f64);
        let r = (xv * xv + yv * yv).sqrt();
        let fx = yv * (1.0 - xv * xv) / (1.0 + xv * xv).powi(2) + xv / r;
        let fy = xv / (1.0 + xv * xv) + yv / r - 3.0;
        let fv = xv * yv / (1.0 + xv * xv) + r - 3.0 * yv;
        assert!((f.v - fv).abs() < 1e-14);
        assert!((f.d[0] - fx).abs() < 1e-14 * fx.abs().max(1.0));
        assert!((f.d[1] - fy).abs() < 1e-14 * fy.abs().max(1.0));
        // Negation, subtraction from a scalar, division by a scalar.
        let g = (2.0 - x) / 4.0 + (-y);
        assert_eq!(g.d, [-0.25, -1.0]);
    }

    // Unit normal of a cross product: compare with central differences,
    // h = 1e-6, truncation ~h^2: tolerance 1e-8.
    #[test]
    fn unit_cross_product_gradient_matches_finite_differences() {
        let a0 = [0.3, 1.1, -0.2];
        let b0 = [-0.5, 0.4, 0.9];
        let unit = |a: [f64; 3], b: [f64; 3]| {
            let c = cross(a, b);
            scale(1.0 / norm(c), c)
        };
        let a: V3<Dual<6>> = [0, 1, 2].map(|i| Dual::variable(a0[i], i));
        let b: V3<Dual<6>> = [0, 1, 2].map(|i| Dual::variable(b0[i], 3 + i));
        let c = cross(a, b);
        let n = scale(Dual::cst(1.0) / norm(c), c);
        let h = 1e-6;
        for j in 0..6 {
            let (mut ap, mut am, mut bp, mut bm) = (a0, a0, b0, b0);
            if j < 3 {
                ap[j] += h;
                am[j] -= h;
            } else {
                bp[j - 3] += h;
                bm[j - 3] -= h;
            }
            let (np, nm) = (unit(ap, bp), unit(am, bm));
            for i in 0..3 {
                let fd = (np[i] - nm[i]) / (2.0 * h);
                assert!((fd - n[i].d[j]).abs() < 1e-8, "{i} {j}");
            }
        }
    }
}
