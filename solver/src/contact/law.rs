//! Interface laws at one contact point, for any [`Real`] (f64 or dual).
//!
//! Units: gaps in mm, tractions in MPa (N/mm^2), penalties in MPa/mm
//! (N/mm^3), work of adhesion in N/mm (1 J/m^2 = 1e-3 N/mm).
//!
//! Normal (compression positive), with the Macaulay bracket <y> = max(y, 0):
//!
//!   p = < lambda_N - eps_N g_N >,
//!
//! penalty for lambda_N = 0, augmented Lagrangian (Uzawa) with the stored
//! multiplier lambda_N (updated by the caller to lambda_N <- p after a
//! converged solve). p >= 0 always.
//!
//! Optional adhesion (SPEC 6), an attractive traction a(g) >= 0 subtracted
//! from p: a = sigma_0 for g <= 0, a = sigma_0 (1 - 3 s^2 + 2 s^3) with
//! s = g / delta for 0 < g < delta, a = 0 beyond; C1-smooth, so Newton does
//! not chatter at the edge of the range. With sigma_0 = 2 W / delta the work
//! of separation from g = 0 is integral a dg = W (a Dugdale law of the same
//! range would have sigma_0 = W / delta). The net normal traction on the
//! slave is t_N = p - a (along the master normal n_m).
//!
//! Tangential: Coulomb friction with an anchor (stick point) x_a on the
//! master surface, elastic predictor and return map:
//!
//!   g_T = (I - n n)(x_s - x_a),  t_trial = -eps_T g_T,
//!   limit = mu p + tau_0 (only where p > 0; tau_0 = interfacial shear
//!   strength, SPEC 6), friction is from the COMPRESSIVE p only,
//!   |t_trial| <= limit: stick, t_T = t_trial,
//!   otherwise slip,      t_T = limit t_trial / |t_trial|.
//!
//! The traction exerted ON the slave is t = t_N n_m + t_T.

use super::dual::{norm, scale, Real, V3};

/// Adhesive normal law: work of adhesion and range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Adhesion {
    /// Work of adhesion W (N/mm).
    pub work: f64,
    /// Range delta (mm).
    pub range: f64,
}

/// Parameters of the interface laws.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct InterfaceLaw {
    /// Normal penalty eps_N (MPa/mm).
    pub penalty_normal: f64,
    /// Tangential penalty eps_T (MPa/mm).
    pub penalty_tangential: f64,
    /// Coulomb coefficient mu.
    pub friction_coefficient: f64,
    /// Interfacial shear strength tau_0 (MPa), 0 for pure Coulomb.
    pub shear_strength: f64,
    /// Optional adhesion.
    pub adhesion: Option<Adhesion>,
}

/// State of a contact point.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ContactState {
    /// No compressive pressure (possibly adhesive traction).
    #[default]
    Open,
    /// In contact and sticking to its anchor.
    Stick,
    /// In contact and slipping.
    Slip,
}

/// Compressive pressure p = < lambda_N - eps_N g_N > (MPa).
pub fn compressive_pressure<T: Real>(gap: T, lambda_n: f64, law: &InterfaceLaw) -> T {
    let p = gap * (-law.penalty_normal) + lambda_n;
    if p.val() > 0.0 {
        p
    } else {
        T::cst(0.0)
    }
}

/// Adhesive (attractive) traction a(g) >= 0 (MPa), zero without adhesion.
pub fn adhesive_traction<T: Real>(gap: T, law: &InterfaceLaw) -> T {
    let Some(Adhesion { work, range }) = law.adhesion else {
        return T::cst(0.0);
    };
    let sigma0 = 2.0 * work / range;
    let g = gap.val();
    if g <= 0.0 {
        T::cst(sigma0)
    } else if g < range {
        let s = gap / range;
        (T::cst(1.0) - s * s * 3.0 + s * s * s * 2.0) * sigma0
    } else {
        T::cst(0.0)
    }
}

/// Adhesive potential phi(g) (N/mm, energy per area) with phi' = a and
/// phi = 0 beyond the range: -W at g = 0 (the work of separation), and
/// -W + sigma_0 g below (the traction is constant there). With the penalty
/// energy it is the energy the interface stores at a point.
pub fn adhesive_potential(gap: f64, law: &InterfaceLaw) -> f64 {
    let Some(Adhesion { work, range }) = law.adhesion else {
        return 0.0;
    };
    let sigma0 = 2.0 * work / range;
    if gap <= 0.0 {
        -work + sigma0 * gap
    } else if gap < range {
        // -integral from g to delta of a: with s = g / delta,
        // -sigma0 delta [(1 - s) - (1 - s^3) + (1 - s^4) / 2].
        let s = gap / range;
        -sigma0 * range * (s.powi(3) - s + 0.5 * (1.0 - s.powi(4)))
    } else {
        0.0
    }
}

/// Largest adhesive range (mm): points with a gap below it carry traction.
pub fn adhesive_range(law: &InterfaceLaw) -> f64 {
    law.adhesion.map_or(0.0, |a| a.range)
}

/// Pressure (MPa) over which the interfacial shear strength ramps up from
/// zero: tau0 applies where the surfaces press, and a step from 0 to tau0 at
/// p = 0+ makes every point at the patch edge toggle between a free and a
/// tau0-loaded state (measured: the coarse SPP run with tau0 = 0.008 MPa
/// crawled at 5e-4 mm per increment). 1e-3 MPa is below 2% of the pressures
/// of the verification block and the SPP patches.
pub const SHEAR_STRENGTH_RAMP: f64 = 1e-3;

/// tau0 s(p / p_r) with s(x) = x (2 - x) on [0, 1] and 1 beyond: continuous
/// with a continuous slope, tau0 itself for p >= p_r.
fn shear_strength_at<T: Real>(p: T, law: &InterfaceLaw) -> T {
    let tau0 = law.shear_strength;
    if tau0 == 0.0 || p.val() >= SHEAR_STRENGTH_RAMP {
        return T::cst(tau0);
    }
    let x = p * (1.0 / SHEAR_STRENGTH_RAMP);
    x * (T::cst(2.0) - x) * tau0
}

/// Coulomb return map: the tangential traction on the slave from the
/// tangential gap `g_t` (mm, relative to the anchor) and the compressive
/// pressure `p` (MPa).
pub fn friction_return_map<T: Real>(g_t: V3<T>, p: T, law: &InterfaceLaw) -> (V3<T>, ContactState) {
    let zero = [T::cst(0.0); 3];
    if p.val() <= 0.0 {
        return (zero, ContactState::Open);
    }
    let limit = p * law.friction_coefficient + shear_strength_at(p, law);
    if limit.val() <= 0.0 {
        // Frictionless: everything slides, no tangential stiffness.
        return (zero, ContactState::Slip);
    }
    let trial = scale(T::cst(-law.penalty_tangential), g_t);
    let mag = norm(trial);
    if mag.val() <= limit.val() {
        (trial, ContactState::Stick)
    } else {
        (scale(limit / mag, trial), ContactState::Slip)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::contact::dual::{dot, Dual};

    fn law(mu: f64, tau0: f64) -> InterfaceLaw {
        InterfaceLaw {
            penalty_normal: 100.0,
            penalty_tangential: 50.0,
            friction_coefficient: mu,
            shear_strength: tau0,
            adhesion: None,
        }
    }

    // Slip: |t_T| = mu p (+ tau0) to 1e-12 relative (a few roundings) and
    // t_T is anti-parallel to the trial slip; stick: t = -eps_T g_T exactly.
    #[test]
    fn return_map_sticks_slips_and_honours_the_shear_strength() {
        let l = law(0.4, 0.0);
        let p = compressive_pressure(-0.01, 0.0, &l);
        assert!((p - 1.0).abs() < 1e-15);
        let g_slip = [0.03, -0.02, 0.01];
        let (t, s) = friction_return_map(g_slip, p, &l);
        assert_eq!(s, ContactState::Slip);
        assert!((norm(t) - 0.4 * p).abs() < 1e-12 * 0.4 * p);
        let c = dot(t, g_slip) / (norm(t) * norm(g_slip));
        assert!((c + 1.0).abs() < 1e-12);
        let g_stick = [0.001, 0.002, -0.003];
        let (t, s) = friction_return_map(g_stick, p, &l);
        assert_eq!(s, ContactState::Stick);
        for i in 0..3 {
            assert_eq!(t[i], -50.0 * g_stick[i]);
        }
        let lt = law(0.4, 0.25);
        let (t, s) = friction_return_map(g_slip, p, &lt);
        assert_eq!(s, ContactState::Slip);
        assert!((norm(t) - (0.4 * p + 0.25)).abs() < 1e-12 * (0.4 * p + 0.25));
        // No friction where the surfaces do not press.
        let (t, s) = friction_return_map(g_slip, 0.0, &lt);
        assert_eq!((t, s), ([0.0; 3], ContactState::Open));
        // Uzawa: the multiplier shifts the pressure; p is never negative.
        assert!((compressive_pressure(0.002, 0.5, &l) - 0.3).abs() < 1e-15);
        assert_eq!(compressive_pressure(0.01, 0.5, &l), 0.0);
    }

    // The shear strength ramps in over SHEAR_STRENGTH_RAMP: zero at p = 0+,
    // tau0 from the ramp's end on, continuous with a continuous slope.
    #[test]
    fn shear_strength_ramps_in_continuously_with_the_pressure() {
        let l = law(0.0, 0.25);
        let pr = SHEAR_STRENGTH_RAMP;
        assert_eq!(shear_strength_at(pr, &l), 0.25);
        assert_eq!(shear_strength_at(10.0 * pr, &l), 0.25);
        assert!(shear_strength_at(1e-12, &l) < 1e-8);
        let (below, above) = (shear_strength_at(pr * (1.0 - 1e-9), &l), 0.25);
        assert!((above - below).abs() < 1e-9);
        // Slope 2 tau0 / p_r at 0, 0 at the end of the ramp.
        let h = 1e-9 * pr;
        let s0 = shear_strength_at(h, &l) / h;
        assert!((s0 - 2.0 * 0.25 / pr).abs() < 1e-6 * s0);
        let s1 = (shear_strength_at(pr, &l) - shear_strength_at(pr - h, &l)) / h;
        assert!(s1.abs() < 1e-3 * s0);
    }

    // Simpson's rule is exact for the cubic a(g): work to 1e-14 relative; the
    // dual derivative against the analytic one to 1e-12.
    #[test]
    fn adhesive_law_has_the_prescribed_work_and_is_smooth() {
        let mut l = law(0.4, 0.0);
        l.adhesion = Some(Adhesion {
            work: 5e-5,
            range: 1e-3,
        });
        let (w, d) = (5e-5, 1e-3);
        let n = 10;
        let h = d / n as f64;
        let mut sum = 0.0;
        for k in 0..n {
            let (a, m, b) = (k as f64 * h, (k as f64 + 0.5) * h, (k + 1) as f64 * h);
            let f = |g: f64| adhesive_traction(g, &l);
            sum += h / 6.0 * (f(a) + 4.0 * f(m) + f(b));
        }
        assert!((sum - w).abs() < 1e-14 * w);
        assert_eq!(adhesive_traction(-1e-4, &l), 2.0 * w / d);
        assert_eq!(adhesive_traction(2e-3, &l), 0.0);
        // The potential: -W at contact, its derivative the traction.
        assert!((adhesive_potential(0.0, &l) + w).abs() < 1e-15 * w);
        assert_eq!(adhesive_potential(d, &l), 0.0);
        for g in [-2e-4, 1e-4, 0.5e-3, 0.9e-3] {
            let h = 1e-9;
            let fd = (adhesive_potential(g + h, &l) - adhesive_potential(g - h, &l)) / (2.0 * h);
            let a = adhesive_traction(g, &l);
            assert!((fd - a).abs() < 1e-6 * 2.0 * w / d, "g {g}: {fd} vs {a}");
        }
        let g = Dual::<1>::variable(0.3e-3, 0);
        let a = adhesive_traction(g, &l);
        let s = 0.3;
        let exact = 2.0 * w / d * (-6.0 * s + 6.0 * s * s) / d;
        assert!((a.d[0] - exact).abs() < 1e-12 * exact.abs());
    }
}
