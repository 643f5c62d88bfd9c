//! The case file (`cases/<name>/case.toml`): which aircraft, where, in what
//! atmosphere, wind and runway, from what initial condition, with which
//! scheduled controls and failures, and what to write out.
//!
//! Quantities people write carry their unit in the text (`"100 kt"`,
//! `"1500 ft"`, `"-8 deg"`) and are converted by [`crate::units`] on load; a
//! unit of the wrong kind is an error naming the key and line. Relative paths
//! are relative to the case file. The scenario language of seed 001 (events,
//! processes, the silicon pilot) extends this file; the control schedule here
//! is its simplest form (planned control time histories, seed 001 frame (17)).

use super::schedule::{ControlId, Schedule, Segment, SegmentShape};
use crate::aircraft::{Aircraft, MAX_ENGINES, Table};
use crate::dynamics::atmosphere::Atmosphere;
use crate::dynamics::earth::{Origin, TangentPlane};
use crate::dynamics::ground::Runway;
use crate::dynamics::wind::{ProfileArgument, WindComponent, WindField};
use crate::dynamics::{Controls, Environment};
use crate::files::{self, FileError};
use crate::units::{self, Dimension};
use crate::vars::Var;
use nalgebra::Vector3;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// A case file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseDef {
    pub case: CaseHeader,
    pub initial: InitialDef,
    #[serde(default)]
    pub wind: Vec<WindDef>,
    #[serde(default)]
    pub controls: Vec<SegmentDef>,
    #[serde(default)]
    pub failures: Vec<FailureDef>,
    /// The scenario's events (seed 001 frames (3)–(6)).
    #[serde(default)]
    pub events: Vec<super::event::EventDef>,
    /// The scenario's processes (seed 001 frames (8)–(18)).
    #[serde(default)]
    pub processes: Vec<super::process::ProcessDef>,
    #[serde(default)]
    pub output: OutputDef,
    /// The recording a reconstruction fits (read by `recon fit`).
    #[serde(default)]
    pub recording: Option<toml::Value>,
    /// The reconstruction's unknowns and channels (read by `recon fit`).
    #[serde(default)]
    pub fit: Option<toml::Value>,
    /// Model corrections (written by `recon fit` into the reconstructed scenario S0).
    #[serde(default)]
    pub tuning: Option<TuningDef>,
}

/// `[tuning]`: coefficient increments, thrust factor and sensor biases (biases only
/// matter to the fit's comparison; they do not change the flight).
#[derive(Debug, Clone, Copy, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TuningDef {
    #[serde(default)]
    pub delta_cl: f64,
    #[serde(default)]
    pub delta_cd: f64,
    #[serde(default)]
    pub delta_cm: f64,
    #[serde(default)]
    pub delta_c_roll: f64,
    #[serde(default)]
    pub delta_c_yaw: f64,
    #[serde(default)]
    pub thrust_factor: Option<f64>,
    #[serde(default)]
    pub alpha_bias: f64,
    #[serde(default)]
    pub altitude_bias: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaseHeader {
    #[serde(default)]
    pub name: Option<String>,
    #[serde(default)]
    pub description: String,
    /// Path of the aircraft definition, relative to the case file.
    pub aircraft: String,
    #[serde(default)]
    pub origin: Origin,
    #[serde(default)]
    pub runway: Runway,
    #[serde(default)]
    pub atmosphere: Atmosphere,
}

/// How the run starts.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InitialDef {
    /// "trim" (steady flight), "ground" (at rest on the runway) or "state" (as given).
    pub mode: String,
    /// Calibrated airspeed ("100 kt"); or give `tas`.
    #[serde(default)]
    pub cas: Option<String>,
    #[serde(default)]
    pub tas: Option<String>,
    /// Altitude above MSL ("1500 ft").
    #[serde(default)]
    pub altitude: Option<String>,
    /// Flight-path angle through the air ("-3 deg"), trim only.
    #[serde(default)]
    pub gamma: Option<String>,
    #[serde(default)]
    pub bank: Option<String>,
    #[serde(default)]
    pub heading: Option<String>,
    #[serde(default)]
    pub north: Option<String>,
    #[serde(default)]
    pub east: Option<String>,
    /// Mode "state": pitch and angle of attack; the aircraft flies wings level with these.
    #[serde(default)]
    pub pitch: Option<String>,
    #[serde(default)]
    pub alpha: Option<String>,
    /// Mode "state": sideslip and body rates (default zero).
    #[serde(default)]
    pub beta: Option<String>,
    #[serde(default)]
    pub p: Option<String>,
    #[serde(default)]
    pub q: Option<String>,
    #[serde(default)]
    pub r: Option<String>,
    #[serde(default)]
    pub flap: Option<String>,
    /// "up" or "down".
    #[serde(default)]
    pub gear: Option<String>,
    /// Mass: give `gross_mass` ("9859 lb") or `fuel_fraction` (0…1, default 1).
    #[serde(default)]
    pub gross_mass: Option<String>,
    #[serde(default)]
    pub fuel_fraction: Option<f64>,
    /// Power-lever position for mode "ground"/"state" ("0 %" idle).
    #[serde(default)]
    pub throttle: Option<String>,
    /// Brakes set (mode "ground"), 0…1.
    #[serde(default)]
    pub brakes: Option<f64>,
}

/// A wind component: steady (`from` + `speed`, or `north`/`east`/`down`) or a profile.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WindDef {
    /// Direction the wind blows from, true ("028 deg").
    #[serde(default)]
    pub from: Option<String>,
    #[serde(default)]
    pub speed: Option<String>,
    /// NED air-mass velocity components (the direction the air moves to; down > 0 is a downdraft).
    #[serde(default)]
    pub north: Option<String>,
    #[serde(default)]
    pub east: Option<String>,
    #[serde(default)]
    pub down: Option<String>,
    /// Profile: argument "time", "height", "north" or "east", its breakpoints and unit.
    #[serde(default)]
    pub profile: Option<ProfileDef>,
    /// A downburst (Oseguera–Bowles model, src/dynamics/wind.rs).
    #[serde(default)]
    pub microburst: Option<MicroburstDef>,
}

/// `microburst = { north, east, radius, outflow_depth, boundary_layer, peak_outflow }`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MicroburstDef {
    /// The shaft axis, north and east of the case origin ("2 km", "0 m").
    pub north: String,
    pub east: String,
    /// Radius R of the downdraft shaft.
    pub radius: String,
    /// z*: depth of the outflow (typically 200–600 m).
    pub outflow_depth: String,
    /// ε: height scale into the boundary layer (typically 20–50 m, below z*).
    pub boundary_layer: String,
    /// The strongest radial outflow (at r ≈ 1.12 R near the ground).
    pub peak_outflow: String,
}

impl MicroburstDef {
    /// The downburst these quantities describe; on error the field (".radius",
    /// or "" for the whole) and what was expected.
    pub fn microburst(&self) -> Result<crate::dynamics::wind::Microburst, (String, String)> {
        let get = |f: &str, text: &str, dim: Dimension| {
            units::parse_quantity_of(text, dim).map_err(|e| (format!(".{f}"), e.to_string()))
        };
        let radius = get("radius", &self.radius, Dimension::Length)?;
        let depth = get("outflow_depth", &self.outflow_depth, Dimension::Length)?;
        let layer = get("boundary_layer", &self.boundary_layer, Dimension::Length)?;
        let peak = get("peak_outflow", &self.peak_outflow, Dimension::Velocity)?;
        if !(radius > 0.0 && layer > 0.0 && depth > layer && peak.is_finite()) {
            return Err((
                String::new(),
                "expected radius > 0 and 0 < boundary_layer < outflow_depth".into(),
            ));
        }
        Ok(crate::dynamics::wind::Microburst::with_peak_outflow(
            get("north", &self.north, Dimension::Length)?,
            get("east", &self.east, Dimension::Length)?,
            radius,
            depth,
            layer,
            peak,
        ))
    }
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProfileDef {
    pub argument: ProfileArgument,
    /// Unit of the argument breakpoints ("s", "ft", "m").
    pub argument_unit: String,
    pub breakpoints: Vec<f64>,
    /// Unit of the wind values ("m/s", "kt").
    pub unit: String,
    pub north: Vec<f64>,
    pub east: Vec<f64>,
    pub down: Vec<f64>,
}

/// A scheduled control change.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SegmentDef {
    /// elevator, aileron, rudder, flap, gear, spoiler, airbrake, brake, brake_left,
    /// brake_right, steering, throttle (all levers) or throttle_1 … throttle_4.
    pub control: String,
    /// Start time, s from the case start.
    pub at_s: f64,
    /// Target value with unit ("-8 deg", "100 %", "1"); see `relative`.
    #[serde(default)]
    pub to: Option<String>,
    /// If true, `to` is added to the value the control had at the start of the run.
    #[serde(default)]
    pub relative: bool,
    /// Duration of a ramp, s (0: a step). Or give `rate` ("slow", "medium", "normal", "fast").
    #[serde(default)]
    pub over_s: Option<f64>,
    #[serde(default)]
    pub rate: Option<crate::aircraft::RateClass>,
    /// A time table instead of one target: times (s from `at_s`) and values in `unit`.
    #[serde(default)]
    pub table: Option<ControlTableDef>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlTableDef {
    pub unit: String,
    pub time_s: Vec<f64>,
    pub values: Vec<f64>,
}

/// An engine failure (seed 001 frame (12)): the engine stops at `at_s`.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FailureDef {
    /// Engine number, 1-based (1 = left).
    pub engine: usize,
    pub at_s: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputDef {
    #[serde(default = "default_duration")]
    pub duration_s: f64,
    #[serde(default = "default_rate")]
    pub rate_hz: f64,
    #[serde(default = "default_dt")]
    pub dt_s: f64,
    /// Integration method: "ab2" (the default: second-order Adams–Bashforth, one
    /// model evaluation a step clear of the runway, Heun's step near it), "heun"
    /// (second order, two evaluations) or "rk4" (fourth order, four); see
    /// [`crate::dynamics::integrator`].
    #[serde(default)]
    pub integrator: crate::dynamics::Integrator,
    /// Variables to write (vocabulary names); default: a standard set.
    #[serde(default)]
    pub variables: Vec<Var>,
}

fn default_duration() -> f64 {
    60.0
}
fn default_rate() -> f64 {
    10.0
}
fn default_dt() -> f64 {
    crate::dynamics::DEFAULT_DT_S
}

impl Default for OutputDef {
    fn default() -> Self {
        OutputDef {
            duration_s: default_duration(),
            rate_hz: default_rate(),
            dt_s: default_dt(),
            integrator: crate::dynamics::Integrator::default(),
            variables: Vec::new(),
        }
    }
}

/// The variables written when a case names none.
pub const DEFAULT_OUTPUTS: &[Var] = &[
    Var::Time,
    Var::North,
    Var::East,
    Var::AltMsl,
    Var::HeightAgl,
    Var::PressureAlt,
    Var::Latitude,
    Var::Longitude,
    Var::Cas,
    Var::Tas,
    Var::GroundSpeed,
    Var::VerticalSpeed,
    Var::Alpha,
    Var::Beta,
    Var::Phi,
    Var::Theta,
    Var::Psi,
    Var::Track,
    Var::P,
    Var::Q,
    Var::R,
    Var::Nx,
    Var::Ny,
    Var::Nz,
    Var::Elevator,
    Var::Aileron,
    Var::Rudder,
    Var::Flap,
    Var::Gear,
    Var::Throttle1,
    Var::Throttle2,
    Var::Thrust1,
    Var::Thrust2,
    Var::WindNorth,
    Var::WindEast,
    Var::WindDown,
    Var::OnGround,
    Var::Mass,
];

/// How the initial state is made.
#[derive(Debug, Clone, PartialEq)]
pub enum InitialCondition {
    Trim(crate::dynamics::trim::TrimRequest),
    Ground {
        heading_rad: f64,
        controls: Controls,
    },
    State {
        request: crate::dynamics::trim::TrimRequest,
        pitch_rad: f64,
        alpha_rad: f64,
        beta_rad: f64,
        /// Body rates p, q, r.
        rates_rad_s: nalgebra::Vector3<f64>,
    },
}

/// A validated case, ready to run.
#[derive(Debug, Clone)]
pub struct Case {
    pub name: String,
    pub path: PathBuf,
    pub description: String,
    pub aircraft_path: PathBuf,
    pub aircraft: Aircraft,
    pub fuel_fraction: f64,
    pub environment: Environment,
    pub initial: InitialCondition,
    pub schedule: Schedule,
    pub failures: Vec<(usize, f64)>,
    /// Events and processes (empty for a schedule-only case).
    pub scenario: super::graph::Scenario,
    /// Model corrections.
    pub tuning: crate::dynamics::model::Tuning,
    pub duration_s: f64,
    pub dt_s: f64,
    pub integrator: crate::dynamics::Integrator,
    pub output_rate_hz: f64,
    pub outputs: Vec<Var>,
}

type KeyError = (String, String);

fn quantity(key: &str, text: &Option<String>, dim: Dimension) -> Result<Option<f64>, KeyError> {
    match text {
        None => Ok(None),
        Some(t) => units::parse_quantity_of(t, dim)
            .map(Some)
            .map_err(|e| (key.to_string(), e.to_string())),
    }
}

fn required(key: &str, text: &Option<String>, dim: Dimension, mode: &str) -> Result<f64, KeyError> {
    quantity(key, text, dim)?.ok_or_else(|| {
        (
            key.to_string(),
            format!("required for initial mode \"{mode}\""),
        )
    })
}

impl Case {
    /// Loads and validates a case file and the aircraft it names.
    pub fn load(path: &Path) -> Result<Case, FileError> {
        let (def, source): (CaseDef, String) = files::load_toml(path)?;
        let dir = path.parent().unwrap_or(Path::new("."));
        let aircraft_path = dir.join(&def.case.aircraft);
        if !aircraft_path.is_file() {
            return Err(FileError::at_key(
                path,
                &source,
                "case.aircraft",
                format!("aircraft file {} does not exist", aircraft_path.display()),
            ));
        }
        let aircraft = Aircraft::load(&aircraft_path)?;
        let name = def.case.name.clone().unwrap_or_else(|| {
            dir.file_name()
                .map_or_else(|| "case".to_string(), |n| n.to_string_lossy().into_owned())
        });
        Case::from_def(&def, name, path, aircraft_path, aircraft)
            .map_err(|(key, msg)| FileError::at_key(path, &source, &key, msg))
    }

    fn from_def(
        def: &CaseDef,
        name: String,
        path: &Path,
        aircraft_path: PathBuf,
        aircraft: Aircraft,
    ) -> Result<Case, KeyError> {
        let h = &def.case;
        if !(-90.0..=90.0).contains(&h.origin.lat_deg)
            || !(-180.0..=180.0).contains(&h.origin.lon_deg)
        {
            return Err((
                "case.origin".into(),
                "latitude must be in [-90, 90] and longitude in [-180, 180] deg".into(),
            ));
        }
        if !(h.runway.mu.is_finite() && (0.0..=1.5).contains(&h.runway.mu)) {
            return Err((
                "case.runway.mu".into(),
                format!("adhesion factor must be in [0, 1.5], found {}", h.runway.mu),
            ));
        }
        if !(h.atmosphere.sea_level_pressure_pa > 80_000.0
            && h.atmosphere.sea_level_pressure_pa < 110_000.0)
        {
            return Err((
                "case.atmosphere.sea_level_pressure_pa".into(),
                "must be between 80,000 and 110,000 Pa".into(),
            ));
        }
        let plane = TangentPlane::new(h.origin);
        let wind = wind_field(&def.wind)?;
        let environment = Environment::new(h.atmosphere, plane, wind, h.runway);

        let ini = &def.initial;
        let fuel_fraction = match (&ini.gross_mass, ini.fuel_fraction) {
            (Some(_), Some(_)) => {
                return Err((
                    "initial.gross_mass".into(),
                    "give gross_mass or fuel_fraction, not both".into(),
                ));
            }
            (Some(_), None) => {
                let m = required(
                    "initial.gross_mass",
                    &ini.gross_mass,
                    Dimension::Mass,
                    &ini.mode,
                )?;
                let lo = aircraft.empty_mass_kg;
                let hi = lo + aircraft.fuel_capacity_kg();
                if m < lo - 1e-6 || m > hi + 1e-6 {
                    return Err((
                        "initial.gross_mass".into(),
                        format!(
                            "{m:.1} kg is outside the aircraft's range {lo:.1}–{hi:.1} kg (empty to full fuel)"
                        ),
                    ));
                }
                aircraft.fuel_fraction_for_mass(m)
            }
            (None, Some(f)) if (0.0..=1.0).contains(&f) => f,
            (None, Some(f)) => {
                return Err((
                    "initial.fuel_fraction".into(),
                    format!("must be in [0, 1], found {f}"),
                ));
            }
            (None, None) => 1.0,
        };
        let mut config = Controls::default();
        if let Some(f) = quantity("initial.flap", &ini.flap, Dimension::Angle)? {
            let lim = aircraft.controls.flap;
            if f < lim.min - 1e-9 || f > lim.max + 1e-9 {
                return Err((
                    "initial.flap".into(),
                    format!(
                        "flap outside the aircraft's range [{:.1}, {:.1}] deg",
                        lim.min.to_degrees(),
                        lim.max.to_degrees()
                    ),
                ));
            }
            config.flap = f;
        }
        config.gear = match ini.gear.as_deref() {
            None | Some("down") => 1.0,
            Some("up") => 0.0,
            Some(other) => {
                return Err((
                    "initial.gear".into(),
                    format!("expected \"up\" or \"down\", found \"{other}\""),
                ));
            }
        };
        for k in aircraft.engines.len()..MAX_ENGINES {
            config.engine_running[k] = false;
        }
        let angle = |key: &str, t: &Option<String>| {
            quantity(key, t, Dimension::Angle).map(|v| v.unwrap_or(0.0))
        };
        let length = |key: &str, t: &Option<String>| {
            quantity(key, t, Dimension::Length).map(|v| v.unwrap_or(0.0))
        };
        let heading = angle("initial.heading", &ini.heading)?;
        let throttle =
            quantity("initial.throttle", &ini.throttle, Dimension::Dimensionless)?.unwrap_or(0.0);
        let airspeed = |mode: &str| -> Result<crate::dynamics::trim::Airspeed, KeyError> {
            use crate::dynamics::trim::Airspeed;
            match (&ini.cas, &ini.tas) {
                (Some(_), None) => Ok(Airspeed::Cas(required(
                    "initial.cas",
                    &ini.cas,
                    Dimension::Velocity,
                    mode,
                )?)),
                (None, Some(_)) => Ok(Airspeed::Tas(required(
                    "initial.tas",
                    &ini.tas,
                    Dimension::Velocity,
                    mode,
                )?)),
                _ => Err((
                    "initial.cas".into(),
                    format!("initial mode \"{mode}\" needs exactly one of cas or tas"),
                )),
            }
        };
        let request = |mode: &str| -> Result<crate::dynamics::trim::TrimRequest, KeyError> {
            Ok(crate::dynamics::trim::TrimRequest {
                airspeed: airspeed(mode)?,
                altitude_msl_m: required(
                    "initial.altitude",
                    &ini.altitude,
                    Dimension::Length,
                    mode,
                )?,
                gamma_rad: angle("initial.gamma", &ini.gamma)?,
                bank_rad: angle("initial.bank", &ini.bank)?,
                heading_rad: heading,
                north_m: length("initial.north", &ini.north)?,
                east_m: length("initial.east", &ini.east)?,
                config,
                coordinated_turn: true,
                fixed_lever: None,
                fixed_rudder_rad: None,
            })
        };
        let initial = match ini.mode.as_str() {
            "trim" => InitialCondition::Trim(request("trim")?),
            "ground" => {
                let mut controls = config;
                controls.throttle = [throttle; MAX_ENGINES];
                let brakes = ini.brakes.unwrap_or(1.0).clamp(0.0, 1.0);
                controls.brake_left = brakes;
                controls.brake_right = brakes;
                controls.gear = 1.0;
                InitialCondition::Ground {
                    heading_rad: heading,
                    controls,
                }
            }
            "state" => {
                let mut req = request("state")?;
                req.config.throttle = [throttle; MAX_ENGINES];
                InitialCondition::State {
                    request: req,
                    pitch_rad: required("initial.pitch", &ini.pitch, Dimension::Angle, "state")?,
                    alpha_rad: required("initial.alpha", &ini.alpha, Dimension::Angle, "state")?,
                    beta_rad: quantity("initial.beta", &ini.beta, Dimension::Angle)?.unwrap_or(0.0),
                    rates_rad_s: nalgebra::Vector3::new(
                        quantity("initial.p", &ini.p, Dimension::AngularRate)?.unwrap_or(0.0),
                        quantity("initial.q", &ini.q, Dimension::AngularRate)?.unwrap_or(0.0),
                        quantity("initial.r", &ini.r, Dimension::AngularRate)?.unwrap_or(0.0),
                    ),
                }
            }
            other => {
                return Err((
                    "initial.mode".into(),
                    format!("expected \"trim\", \"ground\" or \"state\", found \"{other}\""),
                ));
            }
        };

        let mut segments = Vec::new();
        for (k, s) in def.controls.iter().enumerate() {
            segments.push(segment(&format!("controls[{k}]"), s, &aircraft)?);
        }
        let schedule = Schedule::new(segments);
        let mut failures = Vec::new();
        for (k, f) in def.failures.iter().enumerate() {
            if f.engine == 0 || f.engine > aircraft.engines.len() {
                return Err((
                    format!("failures[{k}].engine"),
                    format!(
                        "engine {} does not exist (the aircraft has {})",
                        f.engine,
                        aircraft.engines.len()
                    ),
                ));
            }
            failures.push((f.engine - 1, f.at_s));
        }
        let o = &def.output;
        if !(o.duration_s.is_finite() && o.duration_s > 0.0) {
            return Err(("output.duration_s".into(), "must be positive".into()));
        }
        if !(o.dt_s > 0.0 && o.dt_s <= 0.05) {
            return Err((
                "output.dt_s".into(),
                "integration step must be in (0, 0.05] s".into(),
            ));
        }
        if !(o.rate_hz > 0.0 && o.rate_hz <= 1.0 / o.dt_s + 1e-9) {
            return Err((
                "output.rate_hz".into(),
                format!("must be in (0, {}] Hz (the integration rate)", 1.0 / o.dt_s),
            ));
        }
        let outputs = if o.variables.is_empty() {
            DEFAULT_OUTPUTS.to_vec()
        } else {
            o.variables.clone()
        };
        let scenario = super::graph::Scenario::build(
            &def.events,
            &def.processes,
            &aircraft,
            h.runway.heading_deg.to_radians(),
        )?;
        Ok(Case {
            name,
            path: path.to_path_buf(),
            description: h.description.clone(),
            aircraft_path,
            aircraft,
            fuel_fraction,
            environment,
            initial,
            schedule,
            failures,
            scenario,
            tuning: {
                let t = def.tuning.unwrap_or_default();
                crate::dynamics::model::Tuning {
                    delta_cl: t.delta_cl,
                    delta_cd: t.delta_cd,
                    delta_cm: t.delta_cm,
                    delta_c_roll: t.delta_c_roll,
                    delta_c_yaw: t.delta_c_yaw,
                    thrust_factor: [t.thrust_factor.unwrap_or(1.0); crate::aircraft::MAX_ENGINES],
                }
            },
            duration_s: o.duration_s,
            dt_s: o.dt_s,
            integrator: o.integrator,
            output_rate_hz: o.rate_hz,
            outputs,
        })
    }
}

fn wind_field(defs: &[WindDef]) -> Result<WindField, KeyError> {
    let mut components = Vec::new();
    for (k, w) in defs.iter().enumerate() {
        let key = |f: &str| format!("wind[{k}].{f}");
        let q = |f: &str, t: &Option<String>| quantity(&key(f), t, Dimension::Velocity);
        if let Some(m) = &w.microburst {
            let burst = m
                .microburst()
                .map_err(|(f, e)| (key(&format!("microburst{f}")), e))?;
            components.push(WindComponent::Microburst(burst));
            continue;
        }
        if let Some(p) = &w.profile {
            let arg_unit = units::unit(&p.argument_unit)
                .map_err(|e| (key("profile.argument_unit"), e.to_string()))?;
            let expected = if matches!(
                p.argument,
                ProfileArgument::Time | ProfileArgument::PathTime
            ) {
                Dimension::Time
            } else {
                Dimension::Length
            };
            if arg_unit.dimension != expected {
                return Err((
                    key("profile.argument_unit"),
                    format!("a {expected} unit is expected for this argument"),
                ));
            }
            let val_unit = units::unit_of(&p.unit, Dimension::Velocity)
                .map_err(|e| (key("profile.unit"), e.to_string()))?;
            let bps: Vec<f64> = p.breakpoints.iter().map(|b| arg_unit.to_si(*b)).collect();
            let table = |f: &str, vals: &Vec<f64>| {
                Table::new_1d(
                    bps.clone(),
                    vals.iter().map(|v| val_unit.to_si(*v)).collect(),
                )
                .map_err(|e| (key(&format!("profile.{f}")), e.to_string()))
            };
            components.push(WindComponent::Profile {
                argument: p.argument,
                north: table("north", &p.north)?,
                east: table("east", &p.east)?,
                down: table("down", &p.down)?,
            });
            continue;
        }
        let v = match (&w.from, &w.speed) {
            (Some(_), Some(_)) => {
                let from = quantity(&key("from"), &w.from, Dimension::Angle)?.unwrap_or(0.0);
                let speed = q("speed", &w.speed)?.unwrap_or(0.0);
                WindField::from_direction(from.to_degrees(), speed)
            }
            (None, None) => Vector3::new(
                q("north", &w.north)?.unwrap_or(0.0),
                q("east", &w.east)?.unwrap_or(0.0),
                q("down", &w.down)?.unwrap_or(0.0),
            ),
            _ => {
                return Err((
                    key("from"),
                    "give both from and speed, or north/east/down".into(),
                ));
            }
        };
        if w.from.is_some() && w.down.is_some() {
            let down = q("down", &w.down)?.unwrap_or(0.0);
            components.push(WindComponent::Uniform(v + Vector3::new(0.0, 0.0, down)));
        } else {
            components.push(WindComponent::Uniform(v));
        }
    }
    Ok(WindField { components })
}

fn segment(key: &str, s: &SegmentDef, aircraft: &Aircraft) -> Result<Segment, KeyError> {
    let control = ControlId::from_name(&s.control, aircraft.engines.len()).ok_or_else(|| {
        (
            format!("{key}.control"),
            format!(
                "unknown control '{}' (expected one of: {})",
                s.control,
                ControlId::names()
            ),
        )
    })?;
    let dim = control.dimension();
    if !(s.at_s.is_finite() && s.at_s >= 0.0) {
        return Err((
            format!("{key}.at_s"),
            "start time must be zero or positive".into(),
        ));
    }
    let shape = match (&s.to, &s.table) {
        (Some(text), None) => {
            let target = units::parse_quantity_of(text, dim)
                .map_err(|e| (format!("{key}.to"), e.to_string()))?;
            let limit = control.limit(&aircraft.controls);
            let duration = match (s.over_s, s.rate) {
                (Some(_), Some(_)) => {
                    return Err((
                        format!("{key}.over_s"),
                        "give over_s or rate, not both".into(),
                    ));
                }
                (Some(d), None) if d.is_finite() && d >= 0.0 => Some(d),
                (Some(d), None) => {
                    return Err((
                        format!("{key}.over_s"),
                        format!("duration must be zero or positive, found {d}"),
                    ));
                }
                (None, _) => None,
            };
            let rate = s.rate.map(|r| limit.rates[r as usize]);
            SegmentShape::Ramp {
                target,
                relative: s.relative,
                duration_s: duration,
                rate_per_s: rate,
            }
        }
        (None, Some(t)) => {
            let unit = units::unit_of(&t.unit, dim)
                .map_err(|e| (format!("{key}.table.unit"), e.to_string()))?;
            let times: Vec<f64> = t.time_s.iter().map(|x| x + s.at_s).collect();
            let table = Table::new_1d(times, t.values.iter().map(|v| unit.to_si(*v)).collect())
                .map_err(|e| (format!("{key}.table"), e.to_string()))?;
            SegmentShape::Table {
                table,
                relative: s.relative,
            }
        }
        _ => {
            return Err((
                format!("{key}.to"),
                "give either `to` (with optional over_s or rate) or `table`".into(),
            ));
        }
    };
    Ok(Segment {
        control,
        start_s: s.at_s,
        shape,
    })
}
