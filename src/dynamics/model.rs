//! The 6-DOF nonlinear equations of motion of a rigid aircraft over a flat,
//! non-rotating earth (Stevens, Lewis & Johnson, *Aircraft Control and
//! Simulation*, 3rd ed., §1.7 "flat-earth, body-axes 6-DOF equations"),
//! with quaternion attitude.
//!
//! The order in which the models run is written down once, in
//! [`Model::derivatives`] (JSBSim's `eModels`): atmosphere → wind → air data →
//! aerodynamic forces → propulsion → ground reactions → translational
//! accelerations → dα/dt → aerodynamic moments → rotational accelerations.
//!
//! State (21 numbers, [`StateVec`]): NED position of the CG, ground velocity in
//! body axes (u, v, w), the body→NED quaternion (q0 scalar first), body rates
//! (p, q, r), the spool state of up to [`MAX_ENGINES`] engines, and the stroke
//! of up to [`MAX_STRUTS`] gear struts (each in series with its tyre, see
//! [`super::ground`]).

use super::atmosphere::{self, Atmosphere};
use super::earth::TangentPlane;
use super::ground::{self, GearInputs, Ground, Runway};
use super::propulsion::{self, SharedThrustArgs};
use super::wind::{MAX_WIND_GATES, WindField, WindGate, WindSample};
use crate::aircraft::aero::N_AERO_INPUTS;
use crate::aircraft::{AeroInput, Aircraft, MAX_ENGINES, MAX_STRUTS, MassProperties};
use crate::units::G0_M_S2;
use crate::vars::{self, Var, VarSet};
use nalgebra::{Matrix3, SVector, Vector3};

/// Number of state variables.
pub const N_STATE: usize = 13 + MAX_ENGINES + MAX_STRUTS;
/// The state vector.
pub type StateVec = SVector<f64, N_STATE>;

/// Indices into [`StateVec`].
pub mod ix {
    pub const POS: usize = 0;
    pub const VEL: usize = 3;
    pub const QUAT: usize = 6;
    pub const RATES: usize = 10;
    pub const SPOOL: usize = 13;
    /// Strut strokes, m (0 fully extended), in the order of the aircraft's gear.
    pub const STROKE: usize = SPOOL + super::MAX_ENGINES;
}

/// Number of vocabulary variables.
pub const N_VARS: usize = vars::ALL.len();
/// Gear position (0 up, 1 down) above which the struts are down and locked and
/// carry the airplane; below it no strut touches the ground.
pub const GEAR_DOWN_LOCKED: f64 = 0.99;

/// Height of the CG above the runway beyond which no strut can touch it, m: the
/// evaluation skips the contact search there (the struts extend freely).
pub const GEAR_REACH_M: f64 = 20.0;
/// Values of every vocabulary variable, SI, indexed by `Var as usize`.
pub type Outputs = [f64; N_VARS];
/// The output variables the forces and moments enter (accelerations, coefficients,
/// thrust, gear loads): an observation of any of them needs a full evaluation of the
/// model ([`Model::derivatives`]); the others come from its state part
/// ([`Model::state_outputs`]).
pub const FORCE_OUTPUTS: VarSet = VarSet::of(&[
    Var::AlphaDot,
    Var::PDot,
    Var::QDot,
    Var::RDot,
    Var::Nx,
    Var::Ny,
    Var::Nz,
    Var::Cl,
    Var::Cd,
    Var::Cy,
    Var::CRoll,
    Var::CPitch,
    Var::CYaw,
    Var::Lift,
    Var::Drag,
    Var::Thrust1,
    Var::Thrust2,
    Var::OnGround,
    Var::LoadNose,
    Var::LoadLeft,
    Var::LoadRight,
    Var::EnergyRate,
]);

/// The positions of the controls (the actuators' outputs).
pub const CONTROL_OUTPUTS: VarSet = VarSet::of(&[
    Var::Elevator,
    Var::Aileron,
    Var::Rudder,
    Var::Flap,
    Var::Gear,
    Var::Spoiler,
    Var::Airbrake,
    Var::BrakeLeft,
    Var::BrakeRight,
    Var::Steering,
    Var::Throttle1,
    Var::Throttle2,
]);

/// The output variables of the state alone: time, position and heights above the
/// runway, inertial velocity, attitude, rates, control positions, engine spools and the
/// inputs of the conditions (no atmosphere, wind or forces).
pub const KINEMATIC_OUTPUTS: VarSet = VarSet::of(&[
    Var::Time,
    Var::RadioAlt,
    Var::RunwayX,
    Var::RunwayY,
    Var::GroundSpeed,
    Var::Track,
    Var::Phi,
    Var::Theta,
    Var::Psi,
    Var::Gamma,
])
.union(POSITION_OUTPUTS)
.union(VELOCITY_OUTPUTS)
.union(SETTING_OUTPUTS);

/// The groups of [`KINEMATIC_OUTPUTS`] that are copies of the state, of the controls
/// and of the mass properties (an observation writes a group only if it is asked for
/// one of its variables).
const POSITION_OUTPUTS: VarSet = VarSet::of(&[Var::North, Var::East, Var::AltMsl, Var::HeightAgl]);
const VELOCITY_OUTPUTS: VarSet = VarSet::of(&[
    Var::VelNorth,
    Var::VelEast,
    Var::VelDown,
    Var::VerticalSpeed,
    Var::U,
    Var::V,
    Var::W,
    Var::P,
    Var::Q,
    Var::R,
]);
const SETTING_OUTPUTS: VarSet = VarSet::of(&[
    Var::Trim,
    Var::Power1,
    Var::Power2,
    Var::Running1,
    Var::Running2,
    Var::RainIntensity,
    Var::RunwayMu,
    Var::Mass,
    Var::CgX,
])
.union(CONTROL_OUTPUTS);

/// The groups of [`AIR_OUTPUTS`] that are copies of the wind and of the air's state.
const WIND_OUTPUTS: VarSet = VarSet::of(&[Var::WindNorth, Var::WindEast, Var::WindDown]);
const AIR_STATE_OUTPUTS: VarSet =
    VarSet::of(&[Var::Density, Var::StaticPressure, Var::Temperature]);

/// The output variables of the air data: the atmosphere, the wind and the motion
/// relative to the air mass. With [`KINEMATIC_OUTPUTS`], latitude and longitude (which
/// only [`Model::outputs`] computes) and [`FORCE_OUTPUTS`], the whole vocabulary; an
/// observation of the first two only is [`Model::observe_state_into`], without an
/// evaluation of the model.
pub const AIR_OUTPUTS: VarSet = VarSet::of(&[
    Var::PressureAlt,
    Var::Tas,
    Var::Cas,
    Var::Ias,
    Var::Eas,
    Var::Mach,
    Var::Alpha,
    Var::Beta,
    Var::Qbar,
    Var::GammaAir,
    Var::WindNorth,
    Var::WindEast,
    Var::WindDown,
    Var::WindSpeed,
    Var::WindFrom,
    Var::Density,
    Var::StaticPressure,
    Var::Temperature,
    Var::EnergyHeight,
]);

/// The [`AIR_OUTPUTS`] that depend on the atmosphere (the air's temperature, pressure
/// and density), the others on the wind and the motion alone.
const ATMOSPHERE_OUTPUTS: VarSet = VarSet::of(&[
    Var::PressureAlt,
    Var::Cas,
    Var::Ias,
    Var::Eas,
    Var::Mach,
    Var::Qbar,
    Var::Density,
    Var::StaticPressure,
    Var::Temperature,
]);

/// The variables of the gear loads alone ([`Model::gear_loads`]: no full evaluation).
pub const GEAR_OUTPUTS: VarSet =
    VarSet::of(&[Var::OnGround, Var::LoadNose, Var::LoadLeft, Var::LoadRight]);

/// Writes the [`GEAR_OUTPUTS`] of the nose, left and right struts' normal loads.
pub fn set_gear_outputs(o: &mut Outputs, loads: &[f64; 3]) {
    o[Var::OnGround as usize] = f64::from(u8::from(loads.iter().any(|l| *l > 0.0)));
    o[Var::LoadNose as usize] = loads[0];
    o[Var::LoadLeft as usize] = loads[1];
    o[Var::LoadRight as usize] = loads[2];
}

/// Control positions (SI: rad; gear, brakes 0…1; levers −1…1) and engine failures.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Controls {
    pub elevator: f64,
    pub aileron: f64,
    pub rudder: f64,
    pub flap: f64,
    pub gear: f64,
    pub spoiler: f64,
    pub airbrake: f64,
    pub brake_left: f64,
    pub brake_right: f64,
    pub steering: f64,
    pub throttle: [f64; MAX_ENGINES],
    pub engine_running: [bool; MAX_ENGINES],
    /// Rain intensity, m/s of liquid water (an R process; seed 001).
    pub rain: f64,
    /// Runway adhesion factor set by a Y process (None: the case's runway).
    pub runway_mu: Option<f64>,
    /// Gates of the scenario's W processes (see [`WindGate`]).
    pub wind_gates: [WindGate; MAX_WIND_GATES],
}

impl Default for Controls {
    fn default() -> Self {
        Controls {
            elevator: 0.0,
            aileron: 0.0,
            rudder: 0.0,
            flap: 0.0,
            gear: 1.0,
            spoiler: 0.0,
            airbrake: 0.0,
            brake_left: 0.0,
            brake_right: 0.0,
            steering: 0.0,
            throttle: [0.0; MAX_ENGINES],
            engine_running: [true; MAX_ENGINES],
            rain: 0.0,
            runway_mu: None,
            wind_gates: [WindGate::CLOSED; MAX_WIND_GATES],
        }
    }
}

/// The external conditions of a case.
#[derive(Debug, Clone)]
pub struct Environment {
    pub atmosphere: Atmosphere,
    pub plane: TangentPlane,
    pub wind: WindField,
    pub ground: Ground,
}

impl Environment {
    pub fn new(
        atmosphere: Atmosphere,
        plane: TangentPlane,
        wind: WindField,
        runway: Runway,
    ) -> Environment {
        Environment {
            atmosphere,
            plane,
            wind,
            ground: Ground::new(runway),
        }
    }
}

/// An aircraft with one loading in one environment: what the integrator evaluates.
#[derive(Debug, Clone)]
pub struct Model {
    /// Corrections identified by `recon fit` (zero/one by default).
    pub tuning: Tuning,
    pub aircraft: Aircraft,
    pub mass: MassProperties,
    pub env: Environment,
    inertia_inv: Matrix3<f64>,
    /// 1 / mass, 1/kg (the accelerations multiply by it).
    inv_mass_1_kg: f64,
    /// 1 / span, 1/m.
    inv_span_1_m: f64,
    /// 1 / the maximum flap, spoiler and airbrake deflections, 1/rad.
    inv_flap_max: f64,
    inv_spoiler_max: f64,
    inv_airbrake_max: f64,
    arp_body: Vector3<f64>,
    engine_pos_body: [Vector3<f64>; MAX_ENGINES],
    n_engines: usize,
    gear_body: Vec<Vector3<f64>>,
    /// Whether the engines' thrust tables share their airspeed and altitude
    /// breakpoints (then those are located once per evaluation).
    thrust_args_shared: bool,
    /// Whether engine k has the same thrust tables as engine k − 1 (then equal
    /// power, lever and running state give equal thrust, computed once).
    same_tables_as_previous: [bool; MAX_ENGINES],
}

/// Model corrections a reconstruction identifies (seed 001 step 6, "tuning"):
/// coefficient increments and a thrust factor per engine.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Tuning {
    pub delta_cl: f64,
    pub delta_cd: f64,
    pub delta_cm: f64,
    /// Rolling- and yawing-moment increments (e.g. propeller torque and slipstream the data show).
    pub delta_c_roll: f64,
    pub delta_c_yaw: f64,
    pub thrust_factor: [f64; MAX_ENGINES],
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            delta_cl: 0.0,
            delta_cd: 0.0,
            delta_cm: 0.0,
            delta_c_roll: 0.0,
            delta_c_yaw: 0.0,
            thrust_factor: [1.0; MAX_ENGINES],
        }
    }
}

/// Force and moment contributions of one evaluation (for tests and reports).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ForcesMoments {
    pub aero_force_body: Vector3<f64>,
    pub aero_moment_body: Vector3<f64>,
    pub thrust_force_body: Vector3<f64>,
    pub thrust_moment_body: Vector3<f64>,
    pub gear_force_body: Vector3<f64>,
    pub gear_moment_body: Vector3<f64>,
    pub gear_loads_n: [f64; 3],
    pub thrust_n: [f64; MAX_ENGINES],
}

/// The kinematics of a state: its time, position, velocity, attitude and rates as the
/// evaluation uses them (the first thing [`Model::state_part`] computes, and all that
/// [`Model::observe_state_into`] needs of it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kinematics {
    pub time_s: f64,
    pub pos: Vector3<f64>,
    pub vel_b: Vector3<f64>,
    pub quat: [f64; 4],
    pub omega: Vector3<f64>,
    pub r_nb: Matrix3<f64>,
    /// Inertial velocity, NED.
    pub vel_ned: Vector3<f64>,
}

impl Kinematics {
    /// The kinematics of state `x` at time `t`.
    #[inline(always)]
    pub fn of(t: f64, x: &StateVec) -> Kinematics {
        let pos = Vector3::new(x[0], x[1], x[2]);
        let vel_b = Vector3::new(x[3], x[4], x[5]);
        let quat = [x[6], x[7], x[8], x[9]];
        let omega = Vector3::new(x[10], x[11], x[12]);
        let r_nb = ned_from_body(&quat);
        let vel_ned = r_nb * vel_b;
        Kinematics {
            time_s: t,
            pos,
            vel_b,
            quat,
            omega,
            r_nb,
            vel_ned,
        }
    }
}

/// The air data of a state (the second thing [`Model::state_part`] computes): the
/// atmosphere at its altitude, the wind, the velocity relative to the air mass and the
/// airspeeds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AirData {
    /// Altitude of the CG above MSL, m.
    pub h_msl: f64,
    pub air: atmosphere::AirState,
    pub wind: WindSample,
    /// The wind, body axes, m/s.
    pub wind_b: Vector3<f64>,
    /// Velocity relative to the air mass, body axes, m/s.
    pub vel_air_b: Vector3<f64>,
    pub tas: f64,
    /// The airspeed the aerodynamics divide by (at least 1 m/s), and its inverse.
    pub v_safe: f64,
    pub inv_v: f64,
    pub mach: f64,
}

/// The air data an observation computes only when asked for (the state part always),
/// SI: angle of attack, sideslip, dynamic pressure and pressure altitude.
#[derive(Debug, Clone, Copy, PartialEq)]
struct AirAngles {
    alpha: f64,
    beta: f64,
    qbar: f64,
    hp: f64,
}

/// Angle of attack of the velocity relative to the air, body axes, rad.
#[inline(always)]
fn alpha_of(vel_air_b: &Vector3<f64>) -> f64 {
    vel_air_b.z.atan2(vel_air_b.x)
}

/// Sine of the sideslip of the velocity relative to the air (`inv_v`: 1 / the safe
/// airspeed).
#[inline(always)]
fn sin_beta_of(vel_air_b: &Vector3<f64>, inv_v: f64) -> f64 {
    (vel_air_b.y * inv_v).clamp(-1.0, 1.0)
}

/// Dynamic pressure, Pa.
#[inline(always)]
fn qbar_of(air: &atmosphere::AirState, tas: f64) -> f64 {
    0.5 * air.density_kg_m3 * tas * tas
}

/// The part of one evaluation of the model that depends on time, state and the
/// wind gates only (see [`Model::state_part`]), the same for any other control
/// positions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StatePart {
    pub kinematics: Kinematics,
    pub r_bn: Matrix3<f64>,
    pub air_data: AirData,
    /// 1 / max(u_air² + w_air², 1 m²/s²): the denominator of dα/dt, inverted once.
    pub inv_alpha_dot_den: f64,
    pub alpha: f64,
    pub beta: f64,
    pub qbar: f64,
    pub hp: f64,
    pub spatial_gradient: bool,
    pub height_agl: f64,
    /// The aerodynamic inputs that do not depend on the controls (the rest zero).
    pub inputs: [f64; N_AERO_INPUTS],
    pub body_from_wind: Matrix3<f64>,
}

/// What the landing gear's reactions depend on of the state (besides the strokes and
/// the controls): the pose and motion of the airframe and its height above the runway.
struct GearPose<'a> {
    pos: &'a Vector3<f64>,
    vel_b: &'a Vector3<f64>,
    omega: &'a Vector3<f64>,
    r_nb: &'a Matrix3<f64>,
    r_bn: &'a Matrix3<f64>,
    height_agl: f64,
}

impl GearPose<'_> {
    /// The pose of a state part.
    #[inline(always)]
    fn of_part(sp: &StatePart) -> GearPose<'_> {
        GearPose {
            pos: &sp.kinematics.pos,
            vel_b: &sp.kinematics.vel_b,
            omega: &sp.kinematics.omega,
            r_nb: &sp.kinematics.r_nb,
            r_bn: &sp.r_bn,
            height_agl: sp.height_agl,
        }
    }
}

/// Rotation body → NED of a quaternion (q0 scalar first; normalised here).
///
/// The products of the components are those of the normalised quaternion times
/// |q|², so the matrix is the raw components' one divided by |q|²: one division
/// and no square root (both on the model's longest chain of dependent operations).
#[inline]
pub fn ned_from_body(q: &[f64; 4]) -> Matrix3<f64> {
    let (q0, q1, q2, q3) = (q[0], q[1], q[2], q[3]);
    let (s0, s1, s2, s3) = (q0 * q0, q1 * q1, q2 * q2, q3 * q3);
    let inv_n2 = 1.0 / (s0 + s1 + s2 + s3);
    let two_inv_n2 = 2.0 * inv_n2;
    Matrix3::new(
        (s0 + s1 - s2 - s3) * inv_n2,
        (q1 * q2 - q0 * q3) * two_inv_n2,
        (q1 * q3 + q0 * q2) * two_inv_n2,
        (q1 * q2 + q0 * q3) * two_inv_n2,
        (s0 - s1 + s2 - s3) * inv_n2,
        (q2 * q3 - q0 * q1) * two_inv_n2,
        (q1 * q3 - q0 * q2) * two_inv_n2,
        (q2 * q3 + q0 * q1) * two_inv_n2,
        (s0 - s1 - s2 + s3) * inv_n2,
    )
}

/// Quaternion of Euler angles (ZYX: heading ψ, pitch θ, bank φ), rad.
pub fn quat_from_euler(phi: f64, theta: f64, psi: f64) -> [f64; 4] {
    let (sp, cp) = (phi / 2.0).sin_cos();
    let (st, ct) = (theta / 2.0).sin_cos();
    let (ss, cs) = (psi / 2.0).sin_cos();
    [
        cp * ct * cs + sp * st * ss,
        sp * ct * cs - cp * st * ss,
        cp * st * cs + sp * ct * ss,
        cp * ct * ss - sp * st * cs,
    ]
}

/// Euler angles (φ, θ, ψ) of a body → NED rotation, rad; ψ in [0, 2π).
pub fn euler_from_dcm(r: &Matrix3<f64>) -> (f64, f64, f64) {
    let phi = r[(2, 1)].atan2(r[(2, 2)]);
    (phi, pitch_from_dcm(r), heading_from_dcm(r))
}

/// Pitch θ of a body → NED rotation, rad (the θ of [`euler_from_dcm`]).
#[inline]
pub fn pitch_from_dcm(r: &Matrix3<f64>) -> f64 {
    (-r[(2, 0)]).clamp(-1.0, 1.0).asin()
}

/// Heading ψ of a body → NED rotation in [0, 2π), rad (the ψ of [`euler_from_dcm`]).
#[inline]
pub fn heading_from_dcm(r: &Matrix3<f64>) -> f64 {
    r[(1, 0)].atan2(r[(0, 0)]).rem_euclid(std::f64::consts::TAU)
}

impl Model {
    pub fn new(aircraft: Aircraft, mass: MassProperties, env: Environment) -> Model {
        let inertia_inv = mass
            .inertia_kg_m2
            .try_inverse()
            .unwrap_or_else(Matrix3::identity);
        let arp_body = aircraft.body_from_structural(&aircraft.aero_reference_m, &mass);
        let mut engine_pos_body = [Vector3::zeros(); MAX_ENGINES];
        for (k, e) in aircraft.engines.iter().enumerate().take(MAX_ENGINES) {
            engine_pos_body[k] = aircraft.body_from_structural(&e.position_m, &mass);
        }
        let gear_body = aircraft
            .gear
            .iter()
            .map(|s| aircraft.body_from_structural(&s.position_m, &mass))
            .collect();
        let n_engines = aircraft.engines.len().min(MAX_ENGINES);
        let mut same_tables_as_previous = [false; MAX_ENGINES];
        for (same, pair) in same_tables_as_previous[1..]
            .iter_mut()
            .zip(aircraft.engines[..n_engines].windows(2))
        {
            let (a, b) = (&pair[0], &pair[1]);
            *same = a.thrust_n == b.thrust_n
                && a.reverse_thrust_n == b.reverse_thrust_n
                && a.windmill_thrust_n == b.windmill_thrust_n;
        }
        Model {
            inv_mass_1_kg: 1.0 / mass.mass_kg,
            inv_span_1_m: 1.0 / aircraft.span_m,
            inv_flap_max: 1.0 / aircraft.aero.flap_max_rad,
            inv_spoiler_max: 1.0 / aircraft.aero.spoiler_max_rad,
            inv_airbrake_max: 1.0 / aircraft.aero.airbrake_max_rad,
            tuning: Tuning::default(),
            same_tables_as_previous,
            thrust_args_shared: SharedThrustArgs::applies(&aircraft.engines[..n_engines]),
            n_engines,
            aircraft,
            mass,
            env,
            inertia_inv,
            arp_body,
            engine_pos_body,
            gear_body,
        }
    }

    pub fn n_engines(&self) -> usize {
        self.n_engines
    }

    /// Position of the engine thrust points relative to the CG, body axes.
    pub fn engine_positions_body(&self) -> &[Vector3<f64>] {
        &self.engine_pos_body[..self.n_engines]
    }

    /// Gear contact points relative to the CG, body axes.
    pub fn gear_positions_body(&self) -> &[Vector3<f64>] {
        &self.gear_body
    }

    /// Sets the strut strokes of state `x` to their static equilibrium with the
    /// tyres at the gear's present compression (zero for a strut off the ground
    /// or retracted with the `gear` position given): where a trim or a given
    /// state on the runway starts them.
    pub fn settle_strokes(&self, x: &mut StateVec, gear: f64) {
        let pos = Vector3::new(x[0], x[1], x[2]);
        let r_nb = ned_from_body(&[x[6], x[7], x[8], x[9]]);
        for (k, strut) in self.aircraft.gear.iter().enumerate().take(MAX_STRUTS) {
            let compression = -self.env.ground.height_m(&(pos + r_nb * self.gear_body[k]));
            let down = !strut.retractable || gear > GEAR_DOWN_LOCKED;
            x[ix::STROKE + k] = if down {
                ground::static_stroke_m(strut, compression)
            } else {
                0.0
            };
        }
    }

    /// State derivative at time `t`; fills `out` when given (the vocabulary
    /// variables of its set exactly, the others exactly, NaN or as they were; latitude
    /// and longitude always NaN, see [`Model::outputs`]) and `parts` (force breakdown).
    /// Allocates nothing.
    pub fn derivatives(
        &self,
        t: f64,
        x: &StateVec,
        u: &Controls,
        out: Option<(&mut Outputs, VarSet)>,
        parts: Option<&mut ForcesMoments>,
    ) -> StateVec {
        let sp = self.state_part(t, x, &u.wind_gates);
        self.derivatives_with(&sp, x, u, out, parts)
    }

    /// The [`AirData`] at time `t` of a CG at `pos` moving at `vel_b` (body axes;
    /// `vel_ned` in NED, `r_bn` the rotation NED → body) with the W processes' gates,
    /// but the atmosphere's (the air state and the Mach number NaN, see
    /// [`Model::add_atmosphere`]): the wind and the motion relative to the air mass.
    #[inline(always)]
    fn air_motion(
        &self,
        t: f64,
        pos: &Vector3<f64>,
        vel_b: &Vector3<f64>,
        vel_ned: &Vector3<f64>,
        r_bn: &Matrix3<f64>,
        wind_gates: &[WindGate; MAX_WIND_GATES],
    ) -> AirData {
        let wind = self
            .env
            .wind
            .sample_gated(t, pos, wind_gates)
            .with_path_gradient(vel_ned);
        let wind_b = r_bn * wind.velocity_ned;
        let vel_air_b = vel_b - wind_b;
        let tas = vel_air_b.norm();
        let v_safe = tas.max(1.0);
        let nan = f64::NAN;
        AirData {
            h_msl: self.env.plane.altitude_msl_m(pos),
            air: atmosphere::AirState {
                temperature_k: nan,
                pressure_pa: nan,
                density_kg_m3: nan,
                speed_of_sound_m_s: nan,
            },
            wind,
            wind_b,
            vel_air_b,
            tas,
            v_safe,
            // the divisions by the airspeed as products with its inverse (one division)
            inv_v: 1.0 / v_safe,
            mach: nan,
        }
    }

    /// Completes [`Model::air_motion`]'s air data with the atmosphere at its altitude
    /// and the Mach number.
    #[inline(always)]
    fn add_atmosphere(&self, air_data: &mut AirData) {
        air_data.air = self.env.atmosphere.at(air_data.h_msl);
        // (1/a is ready before the airspeed: the Mach number waits for a product)
        air_data.mach = air_data.tas * (1.0 / air_data.air.speed_of_sound_m_s);
    }

    /// The part of an evaluation that depends on time, state and the wind gates
    /// only, not on the other controls: atmosphere, wind, air data, attitude.
    #[inline(always)]
    pub fn state_part(
        &self,
        t: f64,
        x: &StateVec,
        wind_gates: &[WindGate; MAX_WIND_GATES],
    ) -> StatePart {
        let ac = &self.aircraft;
        let kinematics = Kinematics::of(t, x);
        let Kinematics {
            pos,
            vel_b,
            omega,
            r_nb,
            vel_ned,
            ..
        } = kinematics;
        let r_bn = r_nb.transpose();
        let mut air_data = self.air_motion(t, &pos, &vel_b, &vel_ned, &r_bn, wind_gates);
        self.add_atmosphere(&mut air_data);
        let AirData {
            h_msl,
            air,
            wind,
            vel_air_b,
            tas,
            inv_v,
            mach,
            ..
        } = air_data;
        let alpha = alpha_of(&vel_air_b);
        let sb = sin_beta_of(&vel_air_b, inv_v);
        let beta = sb.asin();
        let qbar = qbar_of(&air, tas);
        let hp = self
            .env
            .atmosphere
            .pressure_altitude_at(h_msl, air.pressure_pa);
        // wind-induced rotation of the air mass, body axes (Etkin §13)
        let spatial_gradient = self.env.wind.has_spatial_gradient();
        let omega_wind = if spatial_gradient {
            let grad_b = r_bn * wind.gradient_ned * r_nb;
            Vector3::new(grad_b[(2, 1)], -grad_b[(2, 0)], grad_b[(1, 0)])
        } else {
            Vector3::zeros()
        };
        let omega_air = omega - omega_wind;

        // ground
        let ground = &self.env.ground;
        let height_agl = ground.height_m(&pos);
        let arp_height = ground.height_m(&(pos + r_nb * self.arp_body));

        // the aerodynamic inputs of the state
        let (b, c) = (ac.span_m, ac.chord_m);
        let mut inputs = [0.0; N_AERO_INPUTS];
        inputs[AeroInput::Alpha as usize] = alpha;
        inputs[AeroInput::Beta as usize] = beta;
        inputs[AeroInput::AbsBeta as usize] = beta.abs();
        inputs[AeroInput::Mach as usize] = mach;
        let half_inv_v = 0.5 * inv_v;
        inputs[AeroInput::PHat as usize] = omega_air.x * b * half_inv_v;
        inputs[AeroInput::QHat as usize] = omega_air.y * c * half_inv_v;
        inputs[AeroInput::RHat as usize] = omega_air.z * b * half_inv_v;
        inputs[AeroInput::HeightOverSpan as usize] = (arp_height * self.inv_span_1_m).max(0.0);
        inputs[AeroInput::Phi as usize] = r_nb[(2, 1)].atan2(r_nb[(2, 2)]);

        // wind → body rotation for aerodynamic forces (wind axes: -D, Y, -L); the sines
        // and cosines of α and β from the velocity components (no trigonometric calls)
        let uw2 = vel_air_b.x * vel_air_b.x + vel_air_b.z * vel_air_b.z;
        let (sa, ca) = {
            let uw = uw2.sqrt();
            if uw > 0.0 {
                let inv_uw = 1.0 / uw;
                (vel_air_b.z * inv_uw, vel_air_b.x * inv_uw)
            } else {
                (0.0, 1.0)
            }
        };
        let cb = (1.0 - sb * sb).sqrt();
        let body_from_wind = Matrix3::new(
            ca * cb,
            -ca * sb,
            -sa, //
            sb,
            cb,
            0.0, //
            sa * cb,
            -sa * sb,
            ca,
        );
        StatePart {
            kinematics,
            r_bn,
            air_data,
            inv_alpha_dot_den: 1.0 / uw2.max(1.0),
            alpha,
            beta,
            qbar,
            hp,
            spatial_gradient,
            height_agl,
            inputs,
            body_from_wind,
        }
    }

    /// [`Model::derivatives`] from the [`StatePart`] of the same time, state and wind gates.
    #[inline(always)]
    pub fn derivatives_with(
        &self,
        sp: &StatePart,
        x: &StateVec,
        u: &Controls,
        out: Option<(&mut Outputs, VarSet)>,
        parts: Option<&mut ForcesMoments>,
    ) -> StateVec {
        let ac = &self.aircraft;
        // the state part's fields by name (matrices and the wind by reference: no copies)
        let (vel_b, quat, omega) = (sp.kinematics.vel_b, sp.kinematics.quat, sp.kinematics.omega);
        let (r_nb, r_bn) = (&sp.kinematics.r_nb, &sp.r_bn);
        let (h_msl, vel_ned, wind) = (sp.air_data.h_msl, sp.kinematics.vel_ned, &sp.air_data.wind);
        let (wind_b, vel_air_b, tas, v_safe) = (
            sp.air_data.wind_b,
            sp.air_data.vel_air_b,
            sp.air_data.tas,
            sp.air_data.v_safe,
        );
        let (qbar, hp) = (sp.qbar, sp.hp);
        let spatial_gradient = sp.spatial_gradient;
        let body_from_wind = &sp.body_from_wind;

        // aerodynamic inputs: the state's and the controls'
        let (b, c, s) = (ac.span_m, ac.chord_m, ac.wing_area_m2);
        let aero = &ac.aero;
        let mut inp = sp.inputs;
        inp[AeroInput::Flap as usize] = u.flap;
        inp[AeroInput::FlapNorm as usize] = u.flap * self.inv_flap_max;
        inp[AeroInput::Gear as usize] = u.gear;
        inp[AeroInput::SpoilerNorm as usize] = u.spoiler * self.inv_spoiler_max;
        inp[AeroInput::AirbrakeNorm as usize] = u.airbrake * self.inv_airbrake_max;
        inp[AeroInput::Elevator as usize] = u.elevator;
        inp[AeroInput::AbsElevator as usize] = u.elevator.abs();
        inp[AeroInput::Aileron as usize] = u.aileron;
        inp[AeroInput::Rudder as usize] = u.rudder;
        inp[AeroInput::Rain as usize] = u.rain;

        let tune = &self.tuning;
        let aero_force = |inp: &mut [f64; N_AERO_INPUTS]| {
            let [cl, cd, cy] = aero.forces(inp);
            let (cl, cd) = (cl + tune.delta_cl, cd + tune.delta_cd);
            (body_from_wind * Vector3::new(-cd, cy, -cl)) * (qbar * s)
        };
        let mut f_aero = aero_force(&mut inp);

        // propulsion
        let mut f_thrust = Vector3::zeros();
        let mut m_thrust = Vector3::zeros();
        let mut thrusts = [0.0; MAX_ENGINES];
        let mut dx = StateVec::zeros();
        let shared = match ac.engines.first() {
            Some(e) if self.thrust_args_shared => Some(SharedThrustArgs::locate(e, tas, hp)),
            _ => None,
        };
        for k in 0..self.n_engines {
            let e = &ac.engines[k];
            let power = x[ix::SPOOL + k];
            let running = u.engine_running[k];
            let lever = u.throttle[k];
            let same_as_previous = k > 0
                && self.same_tables_as_previous[k]
                && power == x[ix::SPOOL + k - 1]
                && lever == u.throttle[k - 1]
                && running == u.engine_running[k - 1];
            let thrust = match &shared {
                _ if same_as_previous => thrusts[k - 1],
                Some(sh) => propulsion::thrust_n_shared(e, power, lever, running, tas, hp, sh),
                None => propulsion::thrust_n(e, power, lever, running, tas, hp),
            };
            thrusts[k] = thrust;
            let f = e.thrust_dir_body * (thrust * tune.thrust_factor[k]);
            f_thrust += f;
            m_thrust += self.engine_pos_body[k].cross(&f);
            let target = propulsion::spool_target(u.throttle[k], running);
            dx[ix::SPOOL + k] = propulsion::spool_rate(e, power, target);
        }

        // ground reactions
        let (f_gear, m_gear, loads) = self.gear_reactions(&GearPose::of_part(sp), x, u, &mut dx);

        // translational dynamics
        let g = self.env.plane.gravity_m_s2(h_msl);
        // R_bn · (0, 0, g) without the products by zero: g times the third column of R_bn
        let gravity_b = Vector3::new(r_nb[(2, 0)] * g, r_nb[(2, 1)] * g, r_nb[(2, 2)] * g);
        let inv_mass = self.inv_mass_1_kg;
        // (the force-free part first: it does not wait for the forces)
        let gravity_coriolis = gravity_b - omega.cross(&vel_b);
        let vel_dot_of =
            |f_aero: &Vector3<f64>| (f_aero + f_thrust + f_gear) * inv_mass + gravity_coriolis;
        let mut vel_dot = vel_dot_of(&f_aero);

        // dα/dt from the rate of change of the air-relative velocity:
        // d(v_air)/dt = v̇ + ω × W_b − R_bn (∂W/∂t + ∇W · v_ned)
        // (the gradient is exactly zero for a field with no spatial variation)
        let wind_dot_ned = if spatial_gradient {
            wind.time_rate_ned + wind.gradient_ned * vel_ned
        } else {
            wind.time_rate_ned
        };
        // (the wind's part first: it does not wait for the forces)
        let wind_part = omega.cross(&wind_b) - r_bn * wind_dot_ned;
        let inv_den = sp.inv_alpha_dot_den;
        let alpha_dot_of = |vd: &Vector3<f64>| {
            let va_dot = vd + wind_part;
            (vel_air_b.x * va_dot.z - vel_air_b.z * va_dot.x) * inv_den
        };
        let c_half_inv_v = c * 0.5 * sp.air_data.inv_v;
        let mut alpha_dot = alpha_dot_of(&vel_dot);
        inp[AeroInput::AlphaDotHat as usize] = alpha_dot * c_half_inv_v;
        if aero.forces_use_alpha_dot {
            f_aero = aero_force(&mut inp);
            vel_dot = vel_dot_of(&f_aero);
            alpha_dot = alpha_dot_of(&vel_dot);
            inp[AeroInput::AlphaDotHat as usize] = alpha_dot * c_half_inv_v;
        }

        // rotational dynamics
        let [cr, cm, cn] = aero.moments(&inp);
        let (cr, cm, cn) = (
            cr + tune.delta_c_roll,
            cm + tune.delta_cm,
            cn + tune.delta_c_yaw,
        );
        let m_aero_arp = Vector3::new(cr * b, cm * c, cn * b) * (qbar * s);
        let m_aero = m_aero_arp + self.arp_body.cross(&f_aero);
        let moment = m_aero + m_thrust + m_gear;
        let i = &self.mass.inertia_kg_m2;
        let omega_dot = self.inertia_inv * (moment - omega.cross(&(i * omega)));

        // kinematics
        let pos_dot = vel_ned;
        let (q0, q1, q2, q3) = (quat[0], quat[1], quat[2], quat[3]);
        let (p, q, r) = (omega.x, omega.y, omega.z);
        dx[0] = pos_dot.x;
        dx[1] = pos_dot.y;
        dx[2] = pos_dot.z;
        dx[3] = vel_dot.x;
        dx[4] = vel_dot.y;
        dx[5] = vel_dot.z;
        dx[6] = 0.5 * (-q1 * p - q2 * q - q3 * r);
        dx[7] = 0.5 * (q0 * p + q2 * r - q3 * q);
        dx[8] = 0.5 * (q0 * q + q3 * p - q1 * r);
        dx[9] = 0.5 * (q0 * r + q1 * q - q2 * p);
        dx[10] = omega_dot.x;
        dx[11] = omega_dot.y;
        dx[12] = omega_dot.z;

        if let Some(parts) = parts {
            *parts = ForcesMoments {
                aero_force_body: f_aero,
                aero_moment_body: m_aero,
                thrust_force_body: f_thrust,
                thrust_moment_body: m_thrust,
                gear_force_body: f_gear,
                gear_moment_body: m_gear,
                gear_loads_n: loads,
                thrust_n: thrusts,
            };
        }

        if let Some((o, needed)) = out {
            self.state_outputs(sp, x, u, o, needed);
            // the variables of the forces (see `FORCE_OUTPUTS`)
            let nan = f64::NAN;
            let specific_force = (f_aero + f_thrust + f_gear) / self.mass.mass_kg;
            let energy_rate = if needed.contains(Var::EnergyRate) {
                -vel_ned.z + tas * vel_air_b.dot(&(vel_dot - r_bn * wind_dot_ned)) / (v_safe * g)
            } else {
                nan
            };
            // coefficients back from the force (includes the tuning increments)
            let (cl, cd, cy) = if needed.intersects(VarSet::of(&[
                Var::Cl,
                Var::Cd,
                Var::Cy,
                Var::Lift,
                Var::Drag,
            ])) {
                let f_wind =
                    body_from_wind.transpose() * f_aero / (qbar * s).max(f64::MIN_POSITIVE);
                (-f_wind.z, -f_wind.x, f_wind.y)
            } else {
                (nan, nan, nan)
            };
            let set = |o: &mut Outputs, v: Var, value: f64| o[v as usize] = value;
            set(o, Var::AlphaDot, alpha_dot);
            set(o, Var::PDot, omega_dot.x);
            set(o, Var::QDot, omega_dot.y);
            set(o, Var::RDot, omega_dot.z);
            set(o, Var::Nx, specific_force.x);
            set(o, Var::Ny, specific_force.y);
            set(o, Var::Nz, -specific_force.z);
            set(o, Var::Cl, cl);
            set(o, Var::Cd, cd);
            set(o, Var::Cy, cy);
            set(o, Var::CRoll, cr);
            set(o, Var::CPitch, cm);
            set(o, Var::CYaw, cn);
            set(o, Var::Lift, cl * qbar * s);
            set(o, Var::Drag, cd * qbar * s);
            set(o, Var::Thrust1, thrusts[0]);
            set(o, Var::Thrust2, thrusts[1]);
            set_gear_outputs(o, &loads);
            set(o, Var::EnergyRate, energy_rate);
        }
        dx
    }

    /// The ground reactions of an evaluation from its [`StatePart`] (seed 000's ground
    /// contact, [`super::ground`]): force and moment in body axes and the normal loads
    /// of the nose, left and right struts; each strut's stroke rate is written into
    /// `dx` (a strut off the ground extends on its damper).
    #[inline(always)]
    fn gear_reactions(
        &self,
        pose: &GearPose<'_>,
        x: &StateVec,
        u: &Controls,
        dx: &mut StateVec,
    ) -> (Vector3<f64>, Vector3<f64>, [f64; 3]) {
        let ac = &self.aircraft;
        let ground = &self.env.ground;
        let (pos, vel_b, omega, r_nb, r_bn) =
            (*pose.pos, *pose.vel_b, *pose.omega, pose.r_nb, pose.r_bn);
        let height_agl = pose.height_agl;
        let mut f_gear = Vector3::zeros();
        let mut m_gear = Vector3::zeros();
        let mut loads = [0.0; 3];
        let gear_down = u.gear > GEAR_DOWN_LOCKED;
        // a strut off the ground extends on its damper (the contact loop overrides this)
        for (k, strut) in ac.gear.iter().enumerate().take(MAX_STRUTS) {
            let stroke = x[ix::STROKE + k];
            if stroke != 0.0 {
                dx[ix::STROKE + k] = ground::free_stroke_rate_m_s(strut, stroke);
            }
        }
        if height_agl < GEAR_REACH_M {
            let body_x = r_nb.column(0).into_owned();
            let body_y = r_nb.column(1).into_owned();
            let vel_ned = r_nb * vel_b;
            let inputs = GearInputs {
                brake_left: u.brake_left,
                brake_right: u.brake_right,
                steering_rad: u.steering,
                mu: u.runway_mu.unwrap_or(ground.runway.mu),
            };
            for (k, strut) in ac.gear.iter().enumerate().take(MAX_STRUTS) {
                if strut.retractable && !gear_down {
                    continue;
                }
                let r = self.gear_body[k];
                let (contact, contact_vel) = self.strut_contact(k, &pos, &vel_ned, r_nb, &omega);
                let sf = ground::strut_force(
                    strut,
                    ground,
                    &contact,
                    &contact_vel,
                    &body_x,
                    &body_y,
                    &inputs,
                    x[ix::STROKE + k],
                );
                dx[ix::STROKE + k] = sf.stroke_rate_m_s;
                if sf.normal_load_n > 0.0 {
                    let fb = r_bn * sf.force_ned;
                    f_gear += fb;
                    m_gear += r.cross(&fb);
                    if k < 3 {
                        loads[k] = sf.normal_load_n;
                    }
                }
            }
        }
        (f_gear, m_gear, loads)
    }

    /// The gear loads of an evaluation without the rest of it (no aerodynamics,
    /// propulsion or accelerations): the nose, left and right struts' normal loads, N,
    /// the same numbers [`Model::derivatives_with`] finds at this point.
    pub fn gear_loads(&self, t: f64, x: &StateVec, u: &Controls) -> [f64; 3] {
        // what `gear_reactions` finds of the normal loads, without the tyres' friction
        let k = Kinematics::of(t, x);
        let ground = &self.env.ground;
        let mut loads = [0.0; 3];
        if ground.height_m(&k.pos) >= GEAR_REACH_M {
            return loads;
        }
        let gear_down = u.gear > GEAR_DOWN_LOCKED;
        for (i, strut) in self
            .aircraft
            .gear
            .iter()
            .enumerate()
            .take(MAX_STRUTS.min(3))
        {
            if strut.retractable && !gear_down {
                continue;
            }
            let (contact, contact_vel) =
                self.strut_contact(i, &k.pos, &k.vel_ned, &k.r_nb, &k.omega);
            let normal = ground::strut_normal(
                strut,
                -ground.height_m(&contact),
                -contact_vel.dot(&ground.up),
                x[ix::STROKE + i],
            )
            .normal_n;
            if normal > 0.0 {
                loads[i] = normal;
            }
        }
        loads
    }

    /// Where strut `k`'s contact point is (NED) and how fast it moves, for an airframe
    /// at `pos` moving at `vel_ned` and turning at `omega` (body axes), `r_nb` its
    /// attitude.
    #[inline(always)]
    fn strut_contact(
        &self,
        k: usize,
        pos: &Vector3<f64>,
        vel_ned: &Vector3<f64>,
        r_nb: &Matrix3<f64>,
        omega: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let r = self.gear_body[k];
        (pos + r_nb * r, vel_ned + r_nb * omega.cross(&r))
    }

    /// The variables of [`Model::derivatives`]'s `out` that the forces do not enter
    /// (all but [`FORCE_OUTPUTS`]), from the state part `sp` of an evaluation at state
    /// `x` with controls `u`: those in `needed` exactly, the others exactly, NaN or as
    /// they were; latitude and longitude NaN. The derived ones (atan2, asin, pow, square
    /// roots) are computed only when asked for, the copies of the state and the controls
    /// written only by groups asked for.
    #[inline(always)]
    pub fn state_outputs(
        &self,
        sp: &StatePart,
        x: &StateVec,
        u: &Controls,
        o: &mut Outputs,
        needed: VarSet,
    ) {
        // φ as the state part computed it for the aerodynamics (the same expression)
        self.write_kinematic_outputs(
            &sp.kinematics,
            sp.inputs[AeroInput::Phi as usize],
            x,
            u,
            o,
            needed,
        );
        let angles = AirAngles {
            alpha: sp.alpha,
            beta: sp.beta,
            qbar: sp.qbar,
            hp: sp.hp,
        };
        self.write_air_outputs(
            &sp.air_data,
            &angles,
            &sp.kinematics.r_nb,
            sp.height_agl,
            o,
            needed,
        );
    }

    /// The variables of [`Model::state_outputs`] (all but [`FORCE_OUTPUTS`]) of time
    /// `t`, state `x` and controls `u`, written into `o` (the variables of the forces
    /// are left as they are): those in `needed` exactly, the others exactly, NaN or as
    /// they were. No
    /// forces, and the air data only if asked for: what an observation of the state
    /// costs without an evaluation of the model.
    #[inline]
    pub fn observe_state_into(
        &self,
        t: f64,
        x: &StateVec,
        u: &Controls,
        o: &mut Outputs,
        needed: VarSet,
    ) {
        let kinematics = Kinematics::of(t, x);
        let r_nb = &kinematics.r_nb;
        // φ by the state part's expression
        let phi = if needed.contains(Var::Phi) {
            r_nb[(2, 1)].atan2(r_nb[(2, 2)])
        } else {
            f64::NAN
        };
        self.write_kinematic_outputs(&kinematics, phi, x, u, o, needed);
        if !needed.intersects(AIR_OUTPUTS) {
            return;
        }
        let mut air_data = self.air_motion(
            t,
            &kinematics.pos,
            &kinematics.vel_b,
            &kinematics.vel_ned,
            &r_nb.transpose(),
            &u.wind_gates,
        );
        // the atmosphere only if a variable of it is asked for
        if needed.intersects(ATMOSPHERE_OUTPUTS) {
            self.add_atmosphere(&mut air_data);
        }
        let nan = f64::NAN;
        let angles = AirAngles {
            alpha: if needed.contains(Var::Alpha) {
                alpha_of(&air_data.vel_air_b)
            } else {
                nan
            },
            beta: if needed.contains(Var::Beta) {
                sin_beta_of(&air_data.vel_air_b, air_data.inv_v).asin()
            } else {
                nan
            },
            qbar: qbar_of(&air_data.air, air_data.tas),
            hp: if needed.contains(Var::PressureAlt) {
                self.env
                    .atmosphere
                    .pressure_altitude_at(air_data.h_msl, air_data.air.pressure_pa)
            } else {
                nan
            },
        };
        let height_agl = if needed.contains(Var::EnergyHeight) {
            self.env.ground.height_m(&kinematics.pos)
        } else {
            f64::NAN
        };
        self.write_air_outputs(&air_data, &angles, r_nb, height_agl, o, needed);
    }

    /// Writes the [`AIR_OUTPUTS`] (see [`Model::state_outputs`]).
    #[inline(always)]
    fn write_air_outputs(
        &self,
        air_data: &AirData,
        angles: &AirAngles,
        r_nb: &Matrix3<f64>,
        height_agl: f64,
        o: &mut Outputs,
        needed: VarSet,
    ) {
        let (wind, air) = (&air_data.wind, &air_data.air);
        let (tas, mach) = (air_data.tas, air_data.mach);
        let nan = f64::NAN;
        let wants = |vars: VarSet| needed.intersects(vars);
        let gamma_air = if needed.contains(Var::GammaAir) {
            let vel_air_ned = r_nb * air_data.vel_air_b;
            (-vel_air_ned.z).atan2((vel_air_ned.x.powi(2) + vel_air_ned.y.powi(2)).sqrt())
        } else {
            nan
        };
        let cas = if wants(VarSet::of(&[Var::Cas, Var::Ias])) {
            atmosphere::cas_from_mach(mach, air.pressure_pa)
        } else {
            nan
        };
        let eas = if needed.contains(Var::Eas) {
            atmosphere::eas(tas, air.density_kg_m3)
        } else {
            nan
        };
        let wind_h = if wants(VarSet::of(&[Var::WindSpeed, Var::WindFrom])) {
            (wind.velocity_ned.x.powi(2) + wind.velocity_ned.y.powi(2)).sqrt()
        } else {
            nan
        };
        let wind_from = if !needed.contains(Var::WindFrom) {
            nan
        } else if wind_h > 0.0 {
            (-wind.velocity_ned.y)
                .atan2(-wind.velocity_ned.x)
                .rem_euclid(std::f64::consts::TAU)
        } else {
            0.0
        };
        let set = |o: &mut Outputs, v: Var, value: f64| o[v as usize] = value;
        set(o, Var::PressureAlt, angles.hp);
        // geodetic position: filled by `outputs` (an ECEF iteration, not needed every step)
        set(o, Var::Latitude, nan);
        set(o, Var::Longitude, nan);
        set(o, Var::Tas, tas);
        set(o, Var::Cas, cas);
        set(o, Var::Ias, cas);
        set(o, Var::Eas, eas);
        set(o, Var::Mach, mach);
        set(o, Var::Alpha, angles.alpha);
        set(o, Var::Beta, angles.beta);
        set(o, Var::Qbar, angles.qbar);
        set(o, Var::GammaAir, gamma_air);
        set(o, Var::WindSpeed, wind_h);
        set(o, Var::WindFrom, wind_from);
        // the copies of the wind and of the air's state, and the energy height, only if
        // asked for (the others of `AIR_OUTPUTS` as they were)
        if wants(WIND_OUTPUTS) {
            set(o, Var::WindNorth, wind.velocity_ned.x);
            set(o, Var::WindEast, wind.velocity_ned.y);
            set(o, Var::WindDown, wind.velocity_ned.z);
        }
        if wants(AIR_STATE_OUTPUTS) {
            set(o, Var::Density, air.density_kg_m3);
            set(o, Var::StaticPressure, air.pressure_pa);
            set(o, Var::Temperature, air.temperature_k);
        }
        if needed.contains(Var::EnergyHeight) {
            set(
                o,
                Var::EnergyHeight,
                height_agl + tas * tas / (2.0 * G0_M_S2),
            );
        }
    }

    /// Writes the [`KINEMATIC_OUTPUTS`] (see [`Model::state_outputs`]), the bank `phi`
    /// given.
    #[inline(always)]
    fn write_kinematic_outputs(
        &self,
        k: &Kinematics,
        phi: f64,
        x: &StateVec,
        u: &Controls,
        o: &mut Outputs,
        needed: VarSet,
    ) {
        let (pos, vel_b, omega, r_nb, vel_ned) = (&k.pos, &k.vel_b, &k.omega, &k.r_nb, &k.vel_ned);
        let ground = &self.env.ground;
        let nan = f64::NAN;
        let wants = |vars: VarSet| needed.intersects(vars);
        let height_agl = ground.height_m(pos);
        let theta = if needed.contains(Var::Theta) {
            pitch_from_dcm(r_nb)
        } else {
            nan
        };
        let (rx, ry) = if wants(VarSet::of(&[Var::RunwayX, Var::RunwayY])) {
            ground.runway_xy(pos)
        } else {
            (nan, nan)
        };
        let gs = if wants(VarSet::of(&[Var::GroundSpeed, Var::Track, Var::Gamma])) {
            (vel_ned.x * vel_ned.x + vel_ned.y * vel_ned.y).sqrt()
        } else {
            nan
        };
        // the track of an airplane (nearly) at rest is its heading
        let moving = gs > 1.5;
        let psi = if needed.contains(Var::Psi) || (needed.contains(Var::Track) && !moving) {
            heading_from_dcm(r_nb)
        } else {
            nan
        };
        let track = if !needed.contains(Var::Track) {
            nan
        } else if moving {
            vel_ned.y.atan2(vel_ned.x).rem_euclid(std::f64::consts::TAU)
        } else {
            psi
        };
        let gamma = if needed.contains(Var::Gamma) {
            (-vel_ned.z).atan2(gs)
        } else {
            nan
        };
        let radio_alt = if needed.contains(Var::RadioAlt) {
            let lowest_gear = self
                .gear_body
                .iter()
                .map(|r| ground.height_m(&(pos + r_nb * r)))
                .fold(f64::INFINITY, f64::min);
            if lowest_gear.is_finite() {
                lowest_gear
            } else {
                height_agl
            }
        } else {
            nan
        };
        let set = |o: &mut Outputs, v: Var, value: f64| o[v as usize] = value;
        set(o, Var::Time, k.time_s);
        set(o, Var::RadioAlt, radio_alt);
        set(o, Var::RunwayX, rx);
        set(o, Var::RunwayY, ry);
        set(o, Var::GroundSpeed, gs);
        set(o, Var::Track, track);
        set(o, Var::Phi, phi);
        set(o, Var::Theta, theta);
        set(o, Var::Psi, psi);
        set(o, Var::Gamma, gamma);
        // the copies of the state and the controls in groups, each written only if a
        // variable of it is asked for (the others of `KINEMATIC_OUTPUTS` as they were)
        if wants(POSITION_OUTPUTS) {
            set(o, Var::North, pos.x);
            set(o, Var::East, pos.y);
            set(o, Var::AltMsl, self.env.plane.altitude_msl_m(pos));
            set(o, Var::HeightAgl, height_agl);
        }
        if wants(VELOCITY_OUTPUTS) {
            set(o, Var::VelNorth, vel_ned.x);
            set(o, Var::VelEast, vel_ned.y);
            set(o, Var::VelDown, vel_ned.z);
            set(o, Var::VerticalSpeed, -vel_ned.z);
            set(o, Var::U, vel_b.x);
            set(o, Var::V, vel_b.y);
            set(o, Var::W, vel_b.z);
            set(o, Var::P, omega.x);
            set(o, Var::Q, omega.y);
            set(o, Var::R, omega.z);
        }
        if wants(SETTING_OUTPUTS) {
            set(o, Var::Elevator, u.elevator);
            set(o, Var::Aileron, u.aileron);
            set(o, Var::Rudder, u.rudder);
            set(o, Var::Flap, u.flap);
            set(o, Var::Gear, u.gear);
            set(o, Var::Spoiler, u.spoiler);
            set(o, Var::Airbrake, u.airbrake);
            set(o, Var::BrakeLeft, u.brake_left);
            set(o, Var::BrakeRight, u.brake_right);
            set(o, Var::Steering, u.steering);
            set(o, Var::Throttle1, u.throttle[0]);
            set(o, Var::Throttle2, u.throttle[1]);
            set(o, Var::Trim, 0.0);
            set(o, Var::Power1, x[ix::SPOOL]);
            set(o, Var::Power2, x[ix::SPOOL + 1]);
            set(o, Var::Running1, f64::from(u8::from(u.engine_running[0])));
            set(o, Var::Running2, f64::from(u8::from(u.engine_running[1])));
            set(o, Var::RainIntensity, u.rain);
            set(o, Var::RunwayMu, u.runway_mu.unwrap_or(ground.runway.mu));
            set(o, Var::Mass, self.mass.mass_kg);
            set(o, Var::CgX, self.mass.cg_m.x);
        }
    }

    /// All vocabulary variables at a state.
    pub fn outputs(&self, t: f64, x: &StateVec, u: &Controls) -> Outputs {
        let mut o = self.observe(t, x, u);
        self.add_geodetic(x, &mut o);
        o
    }

    /// Fills latitude and longitude (which [`Model::observe`] leaves NaN) of state `x`.
    pub fn add_geodetic(&self, x: &StateVec, o: &mut Outputs) {
        let (lat, lon, _) = self
            .env
            .plane
            .geodetic_from_ned(&Vector3::new(x[0], x[1], x[2]));
        o[Var::Latitude as usize] = lat.to_radians();
        o[Var::Longitude as usize] = lon.to_radians();
    }

    /// Every vocabulary variable except the geodetic position (latitude and longitude
    /// are NaN): what the scenario executor observes after each step.
    pub fn observe(&self, t: f64, x: &StateVec, u: &Controls) -> Outputs {
        let mut o = [0.0; N_VARS];
        self.derivatives(t, x, u, Some((&mut o, VarSet::ALL)), None);
        o
    }

    /// Force and moment breakdown at a state.
    pub fn forces(&self, t: f64, x: &StateVec, u: &Controls) -> ForcesMoments {
        let mut parts = ForcesMoments::default();
        self.derivatives(t, x, u, None, Some(&mut parts));
        parts
    }
}

/// The spool states of engines running steadily at the controls' lever positions.
pub fn steady_spool(u: &Controls, n_engines: usize) -> [f64; MAX_ENGINES] {
    let mut spool = [0.0; MAX_ENGINES];
    for (k, s) in spool.iter_mut().enumerate().take(n_engines) {
        *s = propulsion::spool_target(u.throttle[k], u.engine_running[k]);
    }
    spool
}

/// Builds a state from position, body ground velocity, Euler angles, rates and spool states.
pub fn state_from(
    pos_ned: Vector3<f64>,
    vel_body: Vector3<f64>,
    euler: (f64, f64, f64),
    rates: Vector3<f64>,
    spool: [f64; MAX_ENGINES],
) -> StateVec {
    let q = quat_from_euler(euler.0, euler.1, euler.2);
    let mut x = StateVec::zeros();
    x.fixed_rows_mut::<3>(ix::POS).copy_from(&pos_ned);
    x.fixed_rows_mut::<3>(ix::VEL).copy_from(&vel_body);
    for k in 0..4 {
        x[ix::QUAT + k] = q[k];
    }
    x.fixed_rows_mut::<3>(ix::RATES).copy_from(&rates);
    for k in 0..MAX_ENGINES {
        x[ix::SPOOL + k] = spool[k];
    }
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn euler_quaternion_round_trip() {
        for (phi, theta, psi) in [(0.3, -0.2, 1.0), (-1.2, 0.7, 5.5), (0.0, 0.0, 0.0)] {
            let r = ned_from_body(&quat_from_euler(phi, theta, psi));
            let (a, b, c) = euler_from_dcm(&r);
            assert!((a - phi).abs() < 1e-12 && (b - theta).abs() < 1e-12);
            assert!((c - psi.rem_euclid(std::f64::consts::TAU)).abs() < 1e-12);
            // orthonormal
            assert!((r * r.transpose() - Matrix3::identity()).norm() < 1e-12);
        }
        // heading 90°: body x points east
        let r = ned_from_body(&quat_from_euler(0.0, 0.0, std::f64::consts::FRAC_PI_2));
        assert!((r * Vector3::x() - Vector3::y()).norm() < 1e-12);
    }
}
