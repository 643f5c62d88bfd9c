//! The derivative-free first stage of the reconstruction (seed 001, steps 5–6:
//! the work hypothesis is placed before it is refined): where the start is
//! poor, argmin's Nelder–Mead simplex places the downburst hypothesis of
//! `[fit.wind] microburst` on the wind-triangle estimate alone, before the
//! Levenberg–Marquardt stage flies it.
//!
//! The hypothesis is a steady wind plus the downburst; along the flight path
//! the triangle has measured their sum at every node time. The simplex moves
//! the downburst's unknowns (centre, radius, outflow depth, boundary layer,
//! peak outflow, within their bounds) to make the remainder, triangle minus
//! downburst, as steady as possible: the least squares of the remainder about
//! its mean, over the axes the triangle estimates. No flight is simulated, so
//! the stage costs milliseconds; the second stage then starts from a downburst
//! in the right place, with the nodes carrying the remainder.

use super::Reconstruction;
use super::kinematic::KinematicWind;
use argmin::core::{CostFunction, Error, Executor, State};
use argmin::solver::neldermead::NelderMead;
use nalgebra::{DVector, Vector3};

/// What the first stage did, for the fit report.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct FirstStage {
    pub solver: String,
    pub iterations: u64,
    pub termination: String,
    /// The remainder's spread about its mean before and after, m/s RMS.
    pub rms_before_m_s: f64,
    pub rms_after_m_s: f64,
}

/// The remainder of the triangle's wind once the downburst is taken away.
struct SteadyRemainder<'a> {
    problem: &'a Reconstruction,
    /// The parameters with the wind nodes at zero (the downburst alone).
    base: DVector<f64>,
    /// Indices in the parameter vector of the downburst's unknowns, and their bounds.
    unknowns: Vec<(usize, f64, f64)>,
    path: Vec<Vector3<f64>>,
    /// The triangle's wind at each node time (NaN where it has none), per NED axis.
    triangle: [Vec<f64>; 3],
}

impl SteadyRemainder<'_> {
    fn params(&self, x: &[f64]) -> DVector<f64> {
        let mut p = self.base.clone();
        for (&(j, lo, hi), v) in self.unknowns.iter().zip(x) {
            p[j] = v.clamp(lo, hi);
        }
        p
    }

    /// RMS about the mean of the remainder, m/s.
    fn spread(&self, p: &DVector<f64>) -> f64 {
        let met = self.problem.wind_met(p, &self.path);
        let (mut sum_sq, mut count) = (0.0, 0.0);
        for (axis, series) in self.triangle.iter().enumerate() {
            let remainder: Vec<f64> = series
                .iter()
                .zip(&met)
                .filter(|(t, _)| t.is_finite())
                .map(|(t, w)| t - w[axis])
                .collect();
            if remainder.is_empty() {
                continue;
            }
            let mean = remainder.iter().sum::<f64>() / remainder.len() as f64;
            sum_sq += remainder.iter().map(|r| (r - mean).powi(2)).sum::<f64>();
            count += remainder.len() as f64;
        }
        if count > 0.0 {
            (sum_sq / count).sqrt()
        } else {
            0.0
        }
    }
}

impl CostFunction for SteadyRemainder<'_> {
    type Param = Vec<f64>;
    type Output = f64;
    fn cost(&self, x: &Vec<f64>) -> Result<f64, Error> {
        // outside the bounds: the bound's value plus a penalty that leads back in
        let outside: f64 = self
            .unknowns
            .iter()
            .zip(x)
            .map(|(&(_, lo, hi), v)| ((v - v.clamp(lo, hi)) / (hi - lo)).powi(2))
            .sum();
        Ok(self.spread(&self.params(x)) + 100.0 * outside)
    }
}

/// Places the downburst's unknowns of `p0` on the triangle's wind `kin`
/// (the flight path from `p0`'s flight without the downburst). None when the
/// case has no downburst unknowns or the triangle no estimate.
pub fn place_microburst(
    problem: &mut Reconstruction,
    p0: &mut DVector<f64>,
    kin: &KinematicWind,
) -> Option<FirstStage> {
    let unknowns: Vec<(usize, f64, f64)> = problem
        .tune
        .iter()
        .enumerate()
        .filter(|(_, (t, _, _))| t.is_microburst())
        .map(|(i, (_, lo, hi))| (problem.n_wind() + i, *lo, *hi))
        .collect();
    if unknowns.is_empty() || !(kin.horizontal || kin.vertical) {
        return None;
    }
    // the path flown in the triangle's wind alone
    let guess = problem.microburst.take();
    let path = problem.path_at_nodes(p0);
    problem.microburst = guess;
    let mut base = p0.clone();
    base.rows_mut(0, problem.n_wind()).fill(0.0);
    let cost = SteadyRemainder {
        problem,
        base,
        unknowns: unknowns.clone(),
        path,
        triangle: [kin.north.clone(), kin.east.clone(), kin.down.clone()],
    };
    let x0: Vec<f64> = unknowns.iter().map(|(j, _, _)| p0[*j]).collect();
    let rms_before = cost.spread(&cost.params(&x0));
    // the simplex: the first guess and a step of a tenth of each unknown's range
    let mut simplex = vec![x0.clone()];
    for (i, (_, lo, hi)) in unknowns.iter().enumerate() {
        let mut v = x0.clone();
        let step = 0.1 * (hi - lo);
        v[i] = if v[i] + step <= *hi {
            v[i] + step
        } else {
            v[i] - step
        };
        simplex.push(v);
    }
    let solver = NelderMead::new(simplex).with_sd_tolerance(1e-6).ok()?;
    let result = Executor::new(cost, solver)
        .configure(|s| s.max_iters(2000))
        .run()
        .ok()?;
    let state = result.state();
    let best = state.get_best_param()?.clone();
    let cost = result.problem.problem.as_ref()?;
    let placed = cost.params(&best);
    let rms_after = cost.spread(&placed);
    let iterations = state.get_iter();
    let termination = state
        .get_termination_reason()
        .map_or("not terminated".to_string(), |r| r.to_string());
    for (j, _, _) in &unknowns {
        p0[*j] = placed[*j];
    }
    Some(FirstStage {
        solver: "argmin Nelder-Mead on the wind-triangle estimate (steady wind + downburst)".into(),
        iterations,
        termination,
        rms_before_m_s: rms_before,
        rms_after_m_s: rms_after,
    })
}
