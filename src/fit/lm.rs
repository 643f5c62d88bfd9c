//! A bounded Levenberg–Marquardt least-squares solver written as an argmin
//! [`Solver`], so that the reconstruction runs under argmin's executor (its
//! iteration state, termination reasons and counts) while the step is the
//! damped Gauss–Newton step of Marquardt (1963): (JᵀJ + λ diag JᵀJ) δ = −Jᵀr,
//! projected onto the parameter bounds, λ lowered after a step that reduces
//! the cost and raised (and the step retried) after one that does not.

use argmin::core::{
    Error, IterState, Jacobian, KV, Operator, Problem, Solver, State, TerminationReason,
    TerminationStatus,
};
use nalgebra::{DMatrix, DVector};

/// The parameter vector and the residual vector.
pub type Param = DVector<f64>;
/// The iteration state argmin keeps.
pub type LmState = IterState<Param, (), DMatrix<f64>, (), Param, f64>;

/// The solver, with its bounds and its record of the cost.
#[derive(Debug, Clone)]
pub struct LevenbergMarquardt {
    pub lower: Param,
    pub upper: Param,
    pub lambda: f64,
    /// Stop when the relative cost decrease of an accepted step is below this.
    pub tolerance: f64,
    /// ½ Σ r² after each iteration, starting with the initial cost.
    pub cost_history: Vec<f64>,
    converged: bool,
    stalled: bool,
}

impl LevenbergMarquardt {
    pub fn new(lower: Param, upper: Param) -> LevenbergMarquardt {
        LevenbergMarquardt {
            lower,
            upper,
            lambda: 1e-2,
            tolerance: 1e-4,
            cost_history: Vec::new(),
            converged: false,
            stalled: false,
        }
    }

    fn project(&self, p: &Param) -> Param {
        DVector::from_iterator(
            p.len(),
            p.iter()
                .enumerate()
                .map(|(i, x)| x.clamp(self.lower[i], self.upper[i])),
        )
    }
}

fn half_sq(r: &Param) -> f64 {
    0.5 * r.norm_squared()
}

impl<O> Solver<O, LmState> for LevenbergMarquardt
where
    O: Operator<Param = Param, Output = Param> + Jacobian<Param = Param, Jacobian = DMatrix<f64>>,
{
    fn name(&self) -> &str {
        "Levenberg-Marquardt (bounded)"
    }

    fn init(
        &mut self,
        problem: &mut Problem<O>,
        state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let p = state
            .get_param()
            .cloned()
            .ok_or_else(|| Error::msg("Levenberg-Marquardt: no initial parameters"))?;
        let p = self.project(&p);
        let r = problem.apply(&p)?;
        let cost = half_sq(&r);
        self.cost_history.push(cost);
        Ok((state.param(p).residuals(r).cost(cost), None))
    }

    fn next_iter(
        &mut self,
        problem: &mut Problem<O>,
        state: LmState,
    ) -> Result<(LmState, Option<KV>), Error> {
        let p = state
            .get_param()
            .cloned()
            .ok_or_else(|| Error::msg("no parameters"))?;
        let r = state
            .get_residuals()
            .cloned()
            .ok_or_else(|| Error::msg("no residuals"))?;
        let cost = half_sq(&r);
        let j = problem.jacobian(&p)?;
        let jt = j.transpose();
        let jtj = &jt * &j;
        let g = &jt * &r;
        let n = p.len();
        for _ in 0..12 {
            let mut a = jtj.clone();
            for i in 0..n {
                a[(i, i)] += self.lambda * jtj[(i, i)].max(1e-12);
            }
            let Some(delta) = a.cholesky().map(|c| c.solve(&(-&g))) else {
                self.lambda *= 10.0;
                continue;
            };
            let candidate = self.project(&(&p + &delta));
            let rc = problem.apply(&candidate)?;
            let cc = half_sq(&rc);
            if cc.is_finite() && cc < cost {
                self.lambda = (self.lambda / 3.0).max(1e-9);
                self.converged = (cost - cc) / cost.max(f64::MIN_POSITIVE) < self.tolerance;
                self.cost_history.push(cc);
                return Ok((
                    state.param(candidate).residuals(rc).cost(cc).jacobian(j),
                    None,
                ));
            }
            self.lambda *= 4.0;
        }
        self.stalled = true;
        self.cost_history.push(cost);
        Ok((state.param(p).residuals(r).cost(cost).jacobian(j), None))
    }

    fn terminate(&mut self, _state: &LmState) -> TerminationStatus {
        if self.converged {
            TerminationStatus::Terminated(TerminationReason::SolverConverged)
        } else if self.stalled {
            TerminationStatus::Terminated(TerminationReason::SolverExit(
                "no step reduces the cost (at a minimum or at a bound)".into(),
            ))
        } else {
            TerminationStatus::NotTerminated
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use argmin::core::Executor;

    /// Rosenbrock as least squares: r = (10 (y − x²), 1 − x); minimum at (1, 1).
    struct Rosenbrock;
    impl Operator for Rosenbrock {
        type Param = Param;
        type Output = Param;
        fn apply(&self, p: &Param) -> Result<Param, Error> {
            Ok(DVector::from_vec(vec![
                10.0 * (p[1] - p[0] * p[0]),
                1.0 - p[0],
            ]))
        }
    }
    impl Jacobian for Rosenbrock {
        type Param = Param;
        type Jacobian = DMatrix<f64>;
        fn jacobian(&self, p: &Param) -> Result<DMatrix<f64>, Error> {
            Ok(DMatrix::from_row_slice(
                2,
                2,
                &[-20.0 * p[0], 10.0, -1.0, 0.0],
            ))
        }
    }

    #[test]
    fn finds_the_rosenbrock_minimum_and_respects_bounds() {
        let lm = LevenbergMarquardt::new(
            DVector::from_vec(vec![-5.0, -5.0]),
            DVector::from_vec(vec![5.0, 5.0]),
        );
        let res = Executor::new(Rosenbrock, lm)
            .configure(|s| s.param(DVector::from_vec(vec![-1.2, 1.0])).max_iters(200))
            .run()
            .unwrap();
        let p = res.state().get_best_param().unwrap();
        assert!(
            (p[0] - 1.0).abs() < 1e-5 && (p[1] - 1.0).abs() < 1e-5,
            "{p}"
        );
        // with x bounded to ≤ 0.5 the constrained minimum sits on the bound
        let lm = LevenbergMarquardt::new(
            DVector::from_vec(vec![-5.0, -5.0]),
            DVector::from_vec(vec![0.5, 5.0]),
        );
        let res = Executor::new(Rosenbrock, lm)
            .configure(|s| s.param(DVector::from_vec(vec![-1.2, 1.0])).max_iters(200))
            .run()
            .unwrap();
        let p = res.state().get_best_param().unwrap();
        assert!(
            (p[0] - 0.5).abs() < 1e-9 && (p[1] - 0.25).abs() < 1e-3,
            "{p}"
        );
    }
}
