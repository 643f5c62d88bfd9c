//! Numerical linearisation of the nonlinear model about a trim, in the
//! classical small-perturbation coordinates (Etkin & Reid, *Dynamics of
//! Flight*, ch. 4–5): longitudinal (u, w, q, θ, h) and lateral (v, p, r, φ),
//! with central finite differences of the full nonlinear derivatives.
//! Eigenvalues give the short-period, phugoid, Dutch-roll, roll and spiral
//! modes that validation compares with simulated responses.

use super::model::{Controls, Model, StateVec, euler_from_dcm, ned_from_body, quat_from_euler};
use nalgebra::{Complex, DMatrix, Vector3};

/// Perturbation coordinates: [u, v, w, p, q, r, φ, θ, ψ, north, east, down] (SI).
pub type Coords = [f64; 12];

/// The classical coordinates of a state.
pub fn coords_of(x: &StateVec) -> Coords {
    let (phi, theta, psi) = euler_from_dcm(&ned_from_body(&[x[6], x[7], x[8], x[9]]));
    [
        x[3], x[4], x[5], x[10], x[11], x[12], phi, theta, psi, x[0], x[1], x[2],
    ]
}

/// The state with classical coordinates `c` (spool states from `base`).
pub fn state_of(c: &Coords, base: &StateVec) -> StateVec {
    let mut x = *base;
    let q = quat_from_euler(c[6], c[7], c[8]);
    x[0] = c[9];
    x[1] = c[10];
    x[2] = c[11];
    x[3] = c[0];
    x[4] = c[1];
    x[5] = c[2];
    for k in 0..4 {
        x[6 + k] = q[k];
    }
    x[10] = c[3];
    x[11] = c[4];
    x[12] = c[5];
    x
}

/// Time derivative of the classical coordinates (Euler-angle kinematics).
pub fn coords_rate(model: &Model, t: f64, c: &Coords, base: &StateVec, u: &Controls) -> Coords {
    let x = state_of(c, base);
    let dx = model.derivatives(t, &x, u, None, None);
    let (phi, theta) = (c[6], c[7]);
    let (p, q, r) = (c[3], c[4], c[5]);
    let phi_dot = p + (q * phi.sin() + r * phi.cos()) * theta.tan();
    let theta_dot = q * phi.cos() - r * phi.sin();
    let psi_dot = (q * phi.sin() + r * phi.cos()) / theta.cos();
    [
        dx[3], dx[4], dx[5], dx[10], dx[11], dx[12], phi_dot, theta_dot, psi_dot, dx[0], dx[1],
        dx[2],
    ]
}

/// Longitudinal coordinates indices: u, w, q, θ, down.
pub const LONGITUDINAL: [usize; 5] = [0, 2, 4, 7, 11];
/// Lateral-directional coordinate indices: v, p, r, φ.
pub const LATERAL: [usize; 4] = [1, 3, 5, 6];

/// The Jacobian ∂ċ/∂c restricted to `indices`, by central differences.
pub fn jacobian(model: &Model, x0: &StateVec, u: &Controls, indices: &[usize]) -> DMatrix<f64> {
    let c0 = coords_of(x0);
    let n = indices.len();
    let mut a = DMatrix::zeros(n, n);
    for (j, &cj) in indices.iter().enumerate() {
        let step = if cj >= 9 {
            1e-3
        } else if (6..9).contains(&cj) {
            1e-6
        } else {
            1e-5
        };
        let mut cp = c0;
        let mut cm = c0;
        cp[cj] += step;
        cm[cj] -= step;
        let fp = coords_rate(model, 0.0, &cp, x0, u);
        let fm = coords_rate(model, 0.0, &cm, x0, u);
        for (i, &ci) in indices.iter().enumerate() {
            a[(i, j)] = (fp[ci] - fm[ci]) / (2.0 * step);
        }
    }
    a
}

/// A mode: eigenvalue with its natural frequency and damping ratio.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mode {
    pub eigenvalue: Complex<f64>,
    pub natural_frequency_rad_s: f64,
    pub damping_ratio: f64,
}

impl Mode {
    pub fn of(l: Complex<f64>) -> Mode {
        let wn = l.norm();
        Mode {
            eigenvalue: l,
            natural_frequency_rad_s: wn,
            damping_ratio: if wn > 0.0 { -l.re / wn } else { 0.0 },
        }
    }
}

/// Oscillatory modes (complex pairs, one of each, positive imaginary part), fastest first.
pub fn oscillatory_modes(a: &DMatrix<f64>) -> Vec<Mode> {
    let mut modes: Vec<Mode> = a
        .complex_eigenvalues()
        .iter()
        .filter(|l| l.im > 1e-6)
        .map(|l| Mode::of(*l))
        .collect();
    modes.sort_by(|x, y| {
        y.natural_frequency_rad_s
            .total_cmp(&x.natural_frequency_rad_s)
    });
    modes
}

/// Discrete-time system identification from a sampled trajectory (dynamic mode
/// decomposition): the least-squares map X₊ = A_d X, and its eigenvalues
/// converted to continuous time, λ = ln(μ)/Δt. `samples` holds one row per
/// time step of perturbation coordinates.
pub fn identified_eigenvalues(samples: &[Vec<f64>], dt_s: f64) -> Vec<Complex<f64>> {
    if samples.len() < 3 {
        return Vec::new();
    }
    let n = samples[0].len();
    let m = samples.len() - 1;
    let x = DMatrix::from_fn(n, m, |i, j| samples[j][i]);
    let xp = DMatrix::from_fn(n, m, |i, j| samples[j + 1][i]);
    let Ok(pinv) = x.svd(true, true).pseudo_inverse(1e-14) else {
        return Vec::new();
    };
    (xp * pinv)
        .complex_eigenvalues()
        .iter()
        .map(|mu| mu.ln() / dt_s)
        .collect()
}

/// Position offset helper for tests: NED vector of coordinates.
pub fn position(c: &Coords) -> Vector3<f64> {
    Vector3::new(c[9], c[10], c[11])
}
