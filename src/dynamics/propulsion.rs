//! Engines: a power lever drives a first-order spool state (separate spool-up
//! and spool-down time constants), and thrust comes from the engine's tables
//! of power state, true airspeed and pressure altitude. Negative lever
//! positions select the reverse range; a failed engine spools down and its
//! propeller windmills (the windmill table gives its drag as negative thrust).
//!
//! Seed 000 Table 4 states power-lever goals in % (takeoff 100, idle 7,
//! reverse −60, the failure goal −5); here the lever is the fraction −1 … 1.

use crate::aircraft::Engine;
use crate::aircraft::table::Located;

/// The power state the spool moves toward for a lever position.
#[inline]
pub fn spool_target(lever: f64, running: bool) -> f64 {
    if running { lever.abs().min(1.0) } else { 0.0 }
}

/// Rate of change of the spool state.
#[inline]
pub fn spool_rate(engine: &Engine, power: f64, target: f64) -> f64 {
    let tau = if target > power {
        engine.spool_up_s
    } else {
        engine.spool_down_s
    };
    (target - power) / tau
}

/// Thrust along the thrust line, N.
#[inline]
pub fn thrust_n(
    engine: &Engine,
    power: f64,
    lever: f64,
    running: bool,
    tas_m_s: f64,
    pressure_alt_m: f64,
) -> f64 {
    if !running {
        // spooling down: blend the remaining core power with the windmilling propeller
        let windmill = engine
            .windmill_thrust_n
            .eval(&[tas_m_s, pressure_alt_m, 0.0]);
        let residual = engine
            .thrust_n
            .eval(&[power.max(0.0), tas_m_s, pressure_alt_m]);
        let idle = engine.thrust_n.eval(&[0.0, tas_m_s, pressure_alt_m]);
        return windmill + (residual - idle).max(0.0);
    }
    if lever < 0.0 {
        engine.reverse_thrust_n.eval(&[power, tas_m_s, 0.0])
    } else {
        engine.thrust_n.eval(&[power, tas_m_s, pressure_alt_m])
    }
}

/// The true airspeed and pressure altitude located once in the thrust tables
/// of engines that share those breakpoints (a twin's two engines, say).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SharedThrustArgs {
    pub tas: Located,
    pub pressure_alt: Located,
}

impl SharedThrustArgs {
    /// Locates the arguments in `engine`'s forward-thrust table (which must have three arguments).
    #[inline]
    pub fn locate(engine: &Engine, tas_m_s: f64, pressure_alt_m: f64) -> SharedThrustArgs {
        SharedThrustArgs {
            tas: engine.thrust_n.locate(1, tas_m_s),
            pressure_alt: engine.thrust_n.locate(2, pressure_alt_m),
        }
    }

    /// Whether the forward-thrust tables of all `engines` have three arguments and
    /// the same true-airspeed and pressure-altitude breakpoints.
    pub fn applies(engines: &[Engine]) -> bool {
        let Some(first) = engines.first() else {
            return false;
        };
        engines.iter().all(|e| {
            e.thrust_n.arity() == 3
                && e.thrust_n.same_axis(1, &first.thrust_n, 1)
                && e.thrust_n.same_axis(2, &first.thrust_n, 2)
        })
    }
}

/// [`thrust_n`] with the airspeed and altitude already located (see
/// [`SharedThrustArgs::applies`]); the same value.
#[inline]
pub fn thrust_n_shared(
    engine: &Engine,
    power: f64,
    lever: f64,
    running: bool,
    tas_m_s: f64,
    pressure_alt_m: f64,
    shared: &SharedThrustArgs,
) -> f64 {
    if running && lever >= 0.0 {
        let t = &engine.thrust_n;
        t.eval_located_3d(t.locate(0, power), shared.tas, shared.pressure_alt)
    } else {
        thrust_n(engine, power, lever, running, tas_m_s, pressure_alt_m)
    }
}
