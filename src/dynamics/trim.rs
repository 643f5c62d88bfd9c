//! Trim: the controls and attitude that make a requested flight condition
//! steady (all body-axis accelerations zero), and the static equilibrium of
//! the aircraft resting on its gear.
//!
//! Airborne trim solves seven unknowns (α, β, θ, elevator, aileron, rudder,
//! power lever) for seven equations (u̇, v̇, ẇ, ṗ, q̇, ṙ and the requested
//! flight-path angle through the air mass) by Newton's method on a
//! finite-difference Jacobian, with a halving line search. Bank angle is
//! given; a turn has the coordinated turn rate ψ̇ = g tan φ / V. With an engine
//! failed the running engines share one lever, and sideslip and bank-free
//! asymmetric trim come out of the solution (Stevens & Lewis §3.6). On the
//! ground the strut strokes stand in static equilibrium with the tyres
//! ([`Model::settle_strokes`]).

use super::atmosphere;
use super::model::{Controls, Model, StateVec, state_from, steady_spool};
use crate::aircraft::MAX_ENGINES;
use nalgebra::{DMatrix, DVector, SVector, Vector3};

/// Airspeed of a trim request.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Airspeed {
    /// Calibrated airspeed, m/s.
    Cas(f64),
    /// True airspeed, m/s.
    Tas(f64),
}

/// A flight condition to trim for.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TrimRequest {
    pub airspeed: Airspeed,
    /// Geometric altitude above MSL, m.
    pub altitude_msl_m: f64,
    /// Flight-path angle through the air mass, rad (climb +).
    pub gamma_rad: f64,
    /// Bank angle, rad (a coordinated turn when non-zero).
    pub bank_rad: f64,
    pub heading_rad: f64,
    /// North and east position, m.
    pub north_m: f64,
    pub east_m: f64,
    /// Configuration and failures: flap, gear, spoiler, airbrake, rain and
    /// `engine_running` are taken from here; the rest is solved.
    pub config: Controls,
    /// True: a non-zero bank is a coordinated turn. False: straight flight with a
    /// bank (e.g. into the live engine with one failed).
    pub coordinated_turn: bool,
    /// A fixed power lever: the flight-path angle is solved instead (e.g. the
    /// best climb at maximum power, or the glide at idle).
    pub fixed_lever: Option<f64>,
    /// A fixed rudder (rad): the bank angle is solved instead (e.g. full rudder
    /// with an engine failed).
    pub fixed_rudder_rad: Option<f64>,
}

impl TrimRequest {
    /// Straight and level flight at a calibrated airspeed and altitude, in a configuration.
    pub fn level(cas_m_s: f64, altitude_msl_m: f64, config: Controls) -> TrimRequest {
        TrimRequest {
            airspeed: Airspeed::Cas(cas_m_s),
            altitude_msl_m,
            gamma_rad: 0.0,
            bank_rad: 0.0,
            heading_rad: 0.0,
            north_m: 0.0,
            east_m: 0.0,
            config,
            coordinated_turn: true,
            fixed_lever: None,
            fixed_rudder_rad: None,
        }
    }
}

/// A solved trim.
#[derive(Debug, Clone, PartialEq)]
pub struct Trim {
    pub state: StateVec,
    pub controls: Controls,
    pub alpha_rad: f64,
    pub beta_rad: f64,
    pub theta_rad: f64,
    pub phi_rad: f64,
    /// Flight-path angle through the air mass, rad.
    pub gamma_rad: f64,
    pub tas_m_s: f64,
    /// Largest absolute residual (m/s², rad/s², rad).
    pub residual: f64,
    pub iterations: usize,
}

/// Why a trim could not be found.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrimError {
    #[error(
        "trim did not converge after {iterations} iterations (residual {residual:.3e}); the condition may be outside the aircraft's envelope"
    )]
    NoConvergence { iterations: usize, residual: f64 },
    #[error(
        "trim needs {control} = {value:.3} beyond its limit {limit:.3} (the condition cannot be flown steadily)"
    )]
    ControlLimit {
        control: &'static str,
        value: f64,
        limit: f64,
    },
    #[error("trim Jacobian is singular: the condition does not determine the unknowns")]
    Singular,
}

const N: usize = 7;
type Unknowns = SVector<f64, N>;

struct Airborne<'a> {
    model: &'a Model,
    req: &'a TrimRequest,
    tas: f64,
}

impl Airborne<'_> {
    fn build(&self, z: &Unknowns) -> (StateVec, Controls) {
        let (alpha, beta, theta) = (z[0], z[1], z[2]);
        let mut u = self.req.config;
        u.elevator = z[3];
        u.aileron = z[4];
        let (rudder, phi) = match self.req.fixed_rudder_rad {
            Some(r) => (r, z[5]),
            None => (z[5], self.req.bank_rad),
        };
        u.rudder = rudder;
        for k in 0..self.model.n_engines() {
            u.throttle[k] = z[6];
        }
        let spool = steady_spool(&u, self.model.n_engines());
        let v = self.tas;
        let vel_air_b = Vector3::new(
            alpha.cos() * beta.cos(),
            beta.sin(),
            alpha.sin() * beta.cos(),
        ) * v;
        let psi = self.req.heading_rad;
        let g = self.model.env.plane.gravity_m_s2(self.req.altitude_msl_m);
        let turn_rate = if self.req.coordinated_turn {
            g * phi.tan() / v
        } else {
            0.0
        };
        let rates = Vector3::new(
            -theta.sin(),
            phi.sin() * theta.cos(),
            phi.cos() * theta.cos(),
        ) * turn_rate;
        let pos = Vector3::new(
            self.req.north_m,
            self.req.east_m,
            self.model.env.plane.origin.elevation_m - self.req.altitude_msl_m,
        );
        // ground velocity = air velocity + wind, in body axes
        let r_nb = super::model::ned_from_body(&super::model::quat_from_euler(phi, theta, psi));
        let wind = self.model.env.wind.sample(0.0, &pos).velocity_ned;
        let vel_b = vel_air_b + r_nb.transpose() * wind;
        (state_from(pos, vel_b, (phi, theta, psi), rates, spool), u)
    }

    fn residual(&self, z: &Unknowns) -> Unknowns {
        let (x, u) = self.build(z);
        let dx = self.model.derivatives(0.0, &x, &u, None, None);
        // accelerations: for a turn, the body-axis velocity rates vanish in steady state;
        // then either the flight-path angle or the fixed lever
        let last = match self.req.fixed_lever {
            Some(lever) => z[6] - lever,
            None => self.gamma(&x) - self.req.gamma_rad,
        };
        Unknowns::from([dx[3], dx[4], dx[5], dx[10], dx[11], dx[12], last])
    }

    /// The flight-path angle through the air mass of a state.
    fn gamma(&self, x: &StateVec) -> f64 {
        let r_nb = super::model::ned_from_body(&[x[6], x[7], x[8], x[9]]);
        let wind = self
            .model
            .env
            .wind
            .sample(0.0, &Vector3::new(x[0], x[1], x[2]))
            .velocity_ned;
        let v = r_nb * Vector3::new(x[3], x[4], x[5]) - wind;
        (-v.z).atan2((v.x * v.x + v.y * v.y).sqrt())
    }
}

/// Newton iteration with a finite-difference Jacobian and a halving line search.
fn newton<const M: usize>(
    f: impl Fn(&SVector<f64, M>) -> SVector<f64, M>,
    mut z: SVector<f64, M>,
    steps: &SVector<f64, M>,
    max_step: &SVector<f64, M>,
    max_iter: usize,
    tol: f64,
) -> Result<(SVector<f64, M>, f64, usize), TrimError> {
    let mut r = f(&z);
    let mut norm = r.amax();
    for iter in 0..max_iter {
        if norm < tol {
            return Ok((z, norm, iter));
        }
        let mut jac = DMatrix::<f64>::zeros(M, M);
        for j in 0..M {
            let mut zp = z;
            let mut zm = z;
            zp[j] += steps[j];
            zm[j] -= steps[j];
            let col = (f(&zp) - f(&zm)) / (2.0 * steps[j]);
            for i in 0..M {
                jac[(i, j)] = col[i];
            }
        }
        let rhs = DVector::from_iterator(M, (-r).iter().copied());
        // LU first; a (near-)singular Jacobian falls back to the least-squares step
        let solved = match jac.clone().lu().solve(&rhs) {
            Some(d) if d.iter().all(|x| x.is_finite()) => d,
            _ => jac
                .svd(true, true)
                .solve(&rhs, 1e-12)
                .map_err(|_| TrimError::Singular)?,
        };
        let mut delta = SVector::<f64, M>::from_iterator(solved.iter().copied());
        // limit the step to the per-unknown trust region
        let worst = (0..M)
            .map(|j| delta[j].abs() / max_step[j])
            .fold(0.0, f64::max);
        if worst > 1.0 {
            delta /= worst;
        }
        let mut lambda = 1.0;
        loop {
            let candidate = z + delta * lambda;
            let rc = f(&candidate);
            let nc = rc.amax();
            if nc < norm || lambda < 1e-3 {
                z = candidate;
                r = rc;
                norm = nc;
                break;
            }
            lambda *= 0.5;
        }
        if !norm.is_finite() {
            return Err(TrimError::NoConvergence {
                iterations: iter + 1,
                residual: norm,
            });
        }
    }
    if norm < tol {
        Ok((z, norm, max_iter))
    } else {
        Err(TrimError::NoConvergence {
            iterations: max_iter,
            residual: norm,
        })
    }
}

/// Trims for steady flight at a requested condition.
pub fn trim_airborne(model: &Model, req: &TrimRequest) -> Result<Trim, TrimError> {
    let h = req.altitude_msl_m;
    let air = model.env.atmosphere.at(h);
    let tas = match req.airspeed {
        Airspeed::Tas(v) => v,
        Airspeed::Cas(v) => atmosphere::tas_from_cas(v, &air),
    };
    let problem = Airborne { model, req, tas };
    let slot5 = if req.fixed_rudder_rad.is_some() {
        req.bank_rad
    } else {
        0.0
    };
    let slot6 = req.fixed_lever.unwrap_or(0.5);
    let z0 = Unknowns::from([0.05, 0.0, 0.05 + req.gamma_rad, 0.0, 0.0, slot5, slot6]);
    let steps = Unknowns::from([1e-6; N]);
    // trust region: 3 deg of angles, 5 deg of surfaces, 20 % of lever per iteration
    let max_step = Unknowns::from([0.05, 0.05, 0.05, 0.09, 0.09, 0.09, 0.2]);
    let (z, residual, iterations) =
        newton(|z| problem.residual(z), z0, &steps, &max_step, 100, 1e-9)?;
    let limits = &model.aircraft.controls;
    let (state, controls) = problem.build(&z);
    for (name, value, lim) in [
        ("elevator", z[3], &limits.elevator),
        ("aileron", z[4], &limits.aileron),
        ("rudder", controls.rudder, &limits.rudder),
        ("power lever", z[6], &limits.throttle),
    ] {
        if value < lim.min - 1e-9 || value > lim.max + 1e-9 {
            let limit = if value < lim.min { lim.min } else { lim.max };
            return Err(TrimError::ControlLimit {
                control: name,
                value,
                limit,
            });
        }
    }
    let phi_rad = req.fixed_rudder_rad.map_or(req.bank_rad, |_| z[5]);
    Ok(Trim {
        gamma_rad: problem.gamma(&state),
        state,
        controls,
        alpha_rad: z[0],
        beta_rad: z[1],
        theta_rad: z[2],
        phi_rad,
        tas_m_s: tas,
        residual,
        iterations,
    })
}

/// Static equilibrium on the ground: height, pitch and bank such that the
/// vertical force and the pitching and rolling moments balance, at rest.
pub fn trim_on_ground(
    model: &Model,
    heading_rad: f64,
    controls: &Controls,
) -> Result<Trim, TrimError> {
    let mut spool = [0.0; MAX_ENGINES];
    for (k, s) in spool.iter_mut().enumerate().take(model.n_engines()) {
        *s = if controls.engine_running[k] {
            controls.throttle[k].abs()
        } else {
            0.0
        };
    }
    // the struts' strokes in static equilibrium with their tyres at each trial attitude
    let build = |z: &SVector<f64, 3>| {
        let mut x = state_from(
            Vector3::new(0.0, 0.0, z[0]),
            Vector3::zeros(),
            (z[2], z[1], heading_rad),
            Vector3::zeros(),
            spool,
        );
        model.settle_strokes(&mut x, controls.gear);
        x
    };
    let residual = |z: &SVector<f64, 3>| {
        let x = build(z);
        let dx = model.derivatives(0.0, &x, controls, None, None);
        let r_nb = super::model::ned_from_body(&[x[6], x[7], x[8], x[9]]);
        let acc_ned = r_nb * Vector3::new(dx[3], dx[4], dx[5]);
        SVector::<f64, 3>::from([acc_ned.z, dx[11], dx[10]])
    };
    // start with the nose and the main gear touching together (pitch from their geometry),
    // compressed by the static sag of the struts and tyres in series
    let gear = model.gear_positions_body();
    let nose = gear
        .iter()
        .copied()
        .fold(Vector3::new(f64::NEG_INFINITY, 0.0, 0.0), |a, r| {
            if r.x > a.x { r } else { a }
        });
    let main = gear
        .iter()
        .copied()
        .fold(Vector3::new(f64::INFINITY, 0.0, 0.0), |a, r| {
            if r.x < a.x { r } else { a }
        });
    let theta0 = ((nose.z - main.z) / (nose.x - main.x)).atan();
    let lowest = gear
        .iter()
        .map(|r| r.z * theta0.cos() - r.x * theta0.sin())
        .fold(0.0, f64::max);
    let g = model
        .env
        .plane
        .gravity_m_s2(model.env.plane.origin.elevation_m);
    let sag = model.mass.mass_kg * g
        / model
            .aircraft
            .gear
            .iter()
            .map(super::ground::series_spring_n_m)
            .sum::<f64>();
    let z0 = SVector::<f64, 3>::from([-(lowest - sag), theta0, 0.0]);
    let steps = SVector::<f64, 3>::from([1e-7, 1e-7, 1e-7]);
    let max_step = SVector::<f64, 3>::from([0.05, 0.01, 0.01]);
    let (z, residual, iterations) = newton(residual, z0, &steps, &max_step, 100, 1e-9)?;
    let state = build(&z);
    Ok(Trim {
        state,
        controls: *controls,
        alpha_rad: 0.0,
        beta_rad: 0.0,
        theta_rad: z[1],
        phi_rad: z[2],
        gamma_rad: 0.0,
        tas_m_s: 0.0,
        residual,
        iterations,
    })
}
