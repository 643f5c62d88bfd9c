//! Flight dynamics: the 6-DOF nonlinear model (seed 001, "the autonomous
//! situational model of flight": the vehicle-dynamics vector x driven by the
//! controls u and the external conditions w), its environment (atmosphere,
//! wind field, earth, ground contact), the integrator, trim and linearisation.

pub mod atmosphere;
pub mod earth;
pub mod ground;
pub mod integrator;
pub mod linear;
pub mod model;
pub mod propulsion;
pub mod trim;
pub mod wind;

pub use integrator::{
    DEFAULT_DT_S, Divergence, Integrator, Simulation, StateObserver, StepHistory,
};
pub use model::{Controls, Environment, Model, N_STATE, Outputs, StateVec};
