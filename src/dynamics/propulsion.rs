//! Engines: a power lever drives a first-order spool state (separate spool-up
//! and spool-down time constants), and thrust comes from the engine's tables
//! of power state, true airspeed and pressure altitude. Negative lever
//! positions select the reverse range; a failed engine spools down and its
//! propeller windmills (the windmill table gives its drag as negative thrust).
//!
//! Seed 000 Table 4 states power-lever goals in % (takeoff 100, idle 7,
//! reverse −60, the failure goal −5); here the lever is the fraction −1 … 1.

use crate::aircraft::Engine;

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
