//! The parametric aircraft definition (seed 001, "the mathematical model of
//! flight … parametric definition of the aircraft"): mass and inertia,
//! geometry, aerodynamic coefficients as sums of table terms, engines, landing
//! gear and control limits — all as data in `cases/aircraft/<type>.toml`.
//!
//! An [`AircraftDef`] is what the file says (serde, `deny_unknown_fields`);
//! [`Aircraft::load`] validates it (physically invalid definitions are rejected
//! with the reason and the key) and converts it to SI in an [`Aircraft`], the
//! form the dynamics evaluate.
//!
//! Positions in the file use the structural frame of JSBSim and of most
//! aircraft data: x aft (station), y right (buttline), z up (waterline), in
//! metres. The dynamics use body axes about the current CG
//! ([`Aircraft::body_from_structural`]).

pub mod aero;
pub mod table;

use crate::files::{self, FileError};
use crate::units::{self, Dimension};
use nalgebra::{Matrix3, Vector3};
use serde::Deserialize;
use std::path::Path;

pub use aero::{AeroInput, AeroModel, Axis};
pub use table::{Table, TableDef, TableError};

/// The most engines an aircraft may have (fixed arrays keep the integrator allocation-free).
pub const MAX_ENGINES: usize = 4;
/// The most gear struts an aircraft may have (each has a stroke state; fixed arrays as for engines).
pub const MAX_STRUTS: usize = 4;

/// An aircraft file as written.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AircraftDef {
    pub aircraft: Identity,
    pub mass: MassDef,
    pub geometry: GeometryDef,
    pub controls: ControlsDef,
    pub aerodynamics: aero::AeroDef,
    pub engines: Vec<EngineDef>,
    pub gear: Vec<StrutDef>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Identity {
    pub name: String,
    #[serde(default)]
    pub description: String,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MassDef {
    pub empty_mass_kg: f64,
    /// Empty-aircraft CG, structural frame (x aft, y right, z up), m.
    pub empty_cg_m: [f64; 3],
    /// Inertia of the empty aircraft about its CG, body axes, kg·m².
    pub inertia_kg_m2: InertiaDef,
    #[serde(default)]
    pub tanks: Vec<TankDef>,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InertiaDef {
    pub ixx: f64,
    pub iyy: f64,
    pub izz: f64,
    #[serde(default)]
    pub ixy: f64,
    #[serde(default)]
    pub ixz: f64,
    #[serde(default)]
    pub iyz: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TankDef {
    pub name: String,
    pub position_m: [f64; 3],
    pub capacity_kg: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GeometryDef {
    pub wing_area_m2: f64,
    pub span_m: f64,
    pub chord_m: f64,
    /// Aerodynamic reference point (moments are given about it), structural frame, m.
    pub aero_reference_m: [f64; 3],
}

/// Limits and standard rates of one control (seed 000, Table 4: slow, medium, normal, fast).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlDef {
    /// Unit of `range` and `rate` ("deg", "1", "%").
    pub unit: String,
    pub range: [f64; 2],
    /// Standard rates in `unit` per second.
    pub rate: RatesDef,
}

#[derive(Debug, Clone, Copy, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RatesDef {
    pub slow: f64,
    pub medium: f64,
    pub normal: f64,
    pub fast: f64,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ControlsDef {
    pub elevator: ControlDef,
    pub aileron: ControlDef,
    pub rudder: ControlDef,
    pub flap: ControlDef,
    pub gear: ControlDef,
    pub spoiler: ControlDef,
    pub airbrake: ControlDef,
    pub brake: ControlDef,
    pub steering: ControlDef,
    pub throttle: ControlDef,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct EngineDef {
    pub name: String,
    /// Thrust point, structural frame, m.
    pub position_m: [f64; 3],
    /// Thrust-line pitch (nose up +) and yaw (nose right +) relative to body x, deg.
    #[serde(default)]
    pub thrust_pitch_deg: f64,
    #[serde(default)]
    pub thrust_yaw_deg: f64,
    /// Spool time constants (first-order lag of the power state), s.
    pub spool_up_s: f64,
    pub spool_down_s: f64,
    /// Forward thrust, N, of args `power` (0 idle … 1 max), `tas`, `pressure_altitude`.
    pub thrust_n: TableDef,
    /// Reverse thrust, N (negative), of args `power` (0 … 1 of the reverse range), `tas`.
    pub reverse_thrust_n: TableDef,
    /// Thrust of the failed (windmilling) engine, N (negative), of args `tas`, `pressure_altitude`.
    pub windmill_thrust_n: TableDef,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StrutDef {
    pub name: String,
    /// Tyre contact point with the strut fully extended, structural frame, m.
    pub position_m: [f64; 3],
    /// The strut (oleo) spring and damper, in series with the tyre.
    pub spring_n_m: f64,
    pub damping_n_s_m: f64,
    /// The tyre's vertical stiffness (load over deflection), N/m.
    pub tyre_spring_n_m: f64,
    /// The tyre's vertical damping, N·s/m (0: none; a non-zero value makes the
    /// force at first contact step by about c_t times the sink rate).
    #[serde(default)]
    pub tyre_damping_n_s_m: f64,
    /// Tyre–runway friction on a dry runway: braking (static) and sliding (dynamic).
    pub static_friction: f64,
    pub dynamic_friction: f64,
    pub rolling_friction: f64,
    /// Largest nose-wheel steering angle, deg (0: not steerable).
    #[serde(default)]
    pub max_steer_deg: f64,
    /// Which brake pedal acts on it: "none", "left" or "right".
    #[serde(default = "no_brake")]
    pub brake: String,
    #[serde(default)]
    pub retractable: bool,
}

fn no_brake() -> String {
    "none".to_string()
}

/// A control's limits and standard rates in SI (rad, or fraction for "1"/"%").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControlLimit {
    pub min: f64,
    pub max: f64,
    /// slow, medium, normal, fast, per second.
    pub rates: [f64; 4],
}

impl ControlLimit {
    pub fn clamp(&self, x: f64) -> f64 {
        x.clamp(self.min, self.max)
    }
}

/// The standard rate classes of seed 000 Table 4.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum RateClass {
    Slow = 0,
    Medium = 1,
    Normal = 2,
    Fast = 3,
}

/// Limits of every control, SI.
#[derive(Debug, Clone, PartialEq)]
pub struct ControlLimits {
    pub elevator: ControlLimit,
    pub aileron: ControlLimit,
    pub rudder: ControlLimit,
    pub flap: ControlLimit,
    pub gear: ControlLimit,
    pub spoiler: ControlLimit,
    pub airbrake: ControlLimit,
    pub brake: ControlLimit,
    pub steering: ControlLimit,
    pub throttle: ControlLimit,
}

#[derive(Debug, Clone)]
pub struct Tank {
    pub name: String,
    pub position_m: Vector3<f64>,
    pub capacity_kg: f64,
}

/// Which brake pedal acts on a strut.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BrakeGroup {
    None,
    Left,
    Right,
}

#[derive(Debug, Clone)]
pub struct Strut {
    pub name: String,
    pub position_m: Vector3<f64>,
    pub spring_n_m: f64,
    pub damping_n_s_m: f64,
    pub tyre_spring_n_m: f64,
    pub tyre_damping_n_s_m: f64,
    pub static_friction: f64,
    pub dynamic_friction: f64,
    pub rolling_friction: f64,
    pub max_steer_rad: f64,
    pub brake: BrakeGroup,
    pub retractable: bool,
}

#[derive(Debug, Clone)]
pub struct Engine {
    pub name: String,
    pub position_m: Vector3<f64>,
    /// Unit thrust direction in body axes.
    pub thrust_dir_body: Vector3<f64>,
    pub spool_up_s: f64,
    pub spool_down_s: f64,
    pub thrust_n: Table,
    pub reverse_thrust_n: Table,
    pub windmill_thrust_n: Table,
}

/// A validated aircraft in SI units.
#[derive(Debug, Clone)]
pub struct Aircraft {
    pub name: String,
    pub description: String,
    pub empty_mass_kg: f64,
    pub empty_cg_m: Vector3<f64>,
    pub empty_inertia_kg_m2: Matrix3<f64>,
    pub tanks: Vec<Tank>,
    pub wing_area_m2: f64,
    pub span_m: f64,
    pub chord_m: f64,
    pub aero_reference_m: Vector3<f64>,
    pub controls: ControlLimits,
    pub aero: AeroModel,
    pub engines: Vec<Engine>,
    pub gear: Vec<Strut>,
}

/// Mass, CG and inertia for one loading.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassProperties {
    pub mass_kg: f64,
    /// CG, structural frame, m.
    pub cg_m: Vector3<f64>,
    /// Inertia about the CG, body axes, kg·m².
    pub inertia_kg_m2: Matrix3<f64>,
}

impl Aircraft {
    /// Loads, validates and converts an aircraft file.
    pub fn load(path: &Path) -> Result<Aircraft, FileError> {
        let (def, source): (AircraftDef, String) = files::load_toml(path)?;
        Aircraft::from_def(&def).map_err(|(key, msg)| FileError::at_key(path, &source, &key, msg))
    }

    /// Parses aircraft TOML text (`path` is used in errors only).
    pub fn from_toml(path: &Path, source: &str) -> Result<Aircraft, FileError> {
        let def: AircraftDef = files::parse_toml(path, source)?;
        Aircraft::from_def(&def).map_err(|(key, msg)| FileError::at_key(path, source, &key, msg))
    }

    /// Validates a definition; an error is (dotted key, reason).
    pub fn from_def(def: &AircraftDef) -> Result<Aircraft, (String, String)> {
        let err = |key: &str, msg: String| (key.to_string(), msg);
        let m = &def.mass;
        if !(m.empty_mass_kg.is_finite() && m.empty_mass_kg > 0.0) {
            return Err(err(
                "mass.empty_mass_kg",
                format!("mass must be positive, found {}", m.empty_mass_kg),
            ));
        }
        let i = m.inertia_kg_m2;
        // body-axis inertia tensor with products of inertia (I_xz = ∫ x z dm)
        let inertia = Matrix3::new(
            i.ixx, -i.ixy, -i.ixz, //
            -i.ixy, i.iyy, -i.iyz, //
            -i.ixz, -i.iyz, i.izz,
        );
        check_inertia(&inertia).map_err(|msg| err("mass.inertia_kg_m2", msg))?;
        let mut tanks = Vec::new();
        for (k, t) in m.tanks.iter().enumerate() {
            if !(t.capacity_kg.is_finite() && t.capacity_kg >= 0.0) {
                return Err(err(
                    &format!("mass.tanks[{k}].capacity_kg"),
                    "capacity must be zero or positive".into(),
                ));
            }
            tanks.push(Tank {
                name: t.name.clone(),
                position_m: Vector3::from(t.position_m),
                capacity_kg: t.capacity_kg,
            });
        }
        let g = &def.geometry;
        for (key, v) in [
            ("geometry.wing_area_m2", g.wing_area_m2),
            ("geometry.span_m", g.span_m),
            ("geometry.chord_m", g.chord_m),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return Err(err(key, format!("must be positive, found {v}")));
            }
        }
        let c = &def.controls;
        let controls = ControlLimits {
            elevator: control_limit("controls.elevator", &c.elevator, Dimension::Angle)?,
            aileron: control_limit("controls.aileron", &c.aileron, Dimension::Angle)?,
            rudder: control_limit("controls.rudder", &c.rudder, Dimension::Angle)?,
            flap: control_limit("controls.flap", &c.flap, Dimension::Angle)?,
            gear: control_limit("controls.gear", &c.gear, Dimension::Dimensionless)?,
            spoiler: control_limit("controls.spoiler", &c.spoiler, Dimension::Angle)?,
            airbrake: control_limit("controls.airbrake", &c.airbrake, Dimension::Angle)?,
            brake: control_limit("controls.brake", &c.brake, Dimension::Dimensionless)?,
            steering: control_limit("controls.steering", &c.steering, Dimension::Angle)?,
            throttle: control_limit("controls.throttle", &c.throttle, Dimension::Dimensionless)?,
        };
        let aero = AeroModel::from_def(&def.aerodynamics, &controls)?;
        if def.engines.is_empty() || def.engines.len() > MAX_ENGINES {
            return Err(err(
                "engines",
                format!(
                    "1 to {MAX_ENGINES} engines expected, found {}",
                    def.engines.len()
                ),
            ));
        }
        let mut engines = Vec::new();
        for (k, e) in def.engines.iter().enumerate() {
            let key = |f: &str| format!("engines[{k}].{f}");
            for (f, v) in [
                ("spool_up_s", e.spool_up_s),
                ("spool_down_s", e.spool_down_s),
            ] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(err(
                        &key(f),
                        format!("time constant must be positive, found {v}"),
                    ));
                }
            }
            let (pitch, yaw) = (units::deg(e.thrust_pitch_deg), units::deg(e.thrust_yaw_deg));
            let dir = Vector3::new(
                pitch.cos() * yaw.cos(),
                pitch.cos() * yaw.sin(),
                -pitch.sin(),
            );
            engines.push(Engine {
                name: e.name.clone(),
                position_m: Vector3::from(e.position_m),
                thrust_dir_body: dir,
                spool_up_s: e.spool_up_s,
                spool_down_s: e.spool_down_s,
                thrust_n: engine_table(
                    &key("thrust_n"),
                    &e.thrust_n,
                    &["power", "tas", "pressure_altitude"],
                )?,
                reverse_thrust_n: engine_table(
                    &key("reverse_thrust_n"),
                    &e.reverse_thrust_n,
                    &["power", "tas"],
                )?,
                windmill_thrust_n: engine_table(
                    &key("windmill_thrust_n"),
                    &e.windmill_thrust_n,
                    &["tas", "pressure_altitude"],
                )?,
            });
        }
        if def.gear.len() < 3 || def.gear.len() > MAX_STRUTS {
            return Err(err(
                "gear",
                format!(
                    "3 to {MAX_STRUTS} struts expected, found {}",
                    def.gear.len()
                ),
            ));
        }
        let mut gear = Vec::new();
        for (k, s) in def.gear.iter().enumerate() {
            let key = |f: &str| format!("gear[{k}].{f}");
            for (f, v) in [
                ("spring_n_m", s.spring_n_m),
                ("damping_n_s_m", s.damping_n_s_m),
                ("tyre_spring_n_m", s.tyre_spring_n_m),
                ("tyre_damping_n_s_m", s.tyre_damping_n_s_m),
                ("static_friction", s.static_friction),
                ("dynamic_friction", s.dynamic_friction),
                ("rolling_friction", s.rolling_friction),
                ("max_steer_deg", s.max_steer_deg),
            ] {
                if !(v.is_finite() && v >= 0.0) {
                    return Err(err(&key(f), format!("must be zero or positive, found {v}")));
                }
            }
            if s.spring_n_m <= 0.0 {
                return Err(err(
                    &key("spring_n_m"),
                    "spring stiffness must be positive".into(),
                ));
            }
            if s.tyre_spring_n_m <= 0.0 {
                return Err(err(
                    &key("tyre_spring_n_m"),
                    "tyre stiffness must be positive".into(),
                ));
            }
            if s.damping_n_s_m <= 0.0 {
                return Err(err(
                    &key("damping_n_s_m"),
                    "strut damping must be positive (the stroke in series with the tyre is a massless state that needs a damper)".into(),
                ));
            }
            let brake = match s.brake.as_str() {
                "none" => BrakeGroup::None,
                "left" => BrakeGroup::Left,
                "right" => BrakeGroup::Right,
                other => {
                    return Err(err(
                        &key("brake"),
                        format!("expected \"none\", \"left\" or \"right\", found \"{other}\""),
                    ));
                }
            };
            gear.push(Strut {
                name: s.name.clone(),
                position_m: Vector3::from(s.position_m),
                spring_n_m: s.spring_n_m,
                damping_n_s_m: s.damping_n_s_m,
                tyre_spring_n_m: s.tyre_spring_n_m,
                tyre_damping_n_s_m: s.tyre_damping_n_s_m,
                static_friction: s.static_friction,
                dynamic_friction: s.dynamic_friction,
                rolling_friction: s.rolling_friction,
                max_steer_rad: units::deg(s.max_steer_deg),
                brake,
                retractable: s.retractable,
            });
        }
        Ok(Aircraft {
            name: def.aircraft.name.clone(),
            description: def.aircraft.description.clone(),
            empty_mass_kg: m.empty_mass_kg,
            empty_cg_m: Vector3::from(m.empty_cg_m),
            empty_inertia_kg_m2: inertia,
            tanks,
            wing_area_m2: g.wing_area_m2,
            span_m: g.span_m,
            chord_m: g.chord_m,
            aero_reference_m: Vector3::from(g.aero_reference_m),
            controls,
            aero,
            engines,
            gear,
        })
    }

    /// Total fuel capacity, kg.
    pub fn fuel_capacity_kg(&self) -> f64 {
        self.tanks.iter().map(|t| t.capacity_kg).sum()
    }

    /// Mass properties with the tanks filled to `fuel_fraction` (0…1) of capacity:
    /// tanks are point masses added to the empty aircraft (parallel-axis theorem).
    pub fn mass_properties(&self, fuel_fraction: f64) -> MassProperties {
        let f = fuel_fraction.clamp(0.0, 1.0);
        let mut mass = self.empty_mass_kg;
        let mut moment = self.empty_cg_m * self.empty_mass_kg;
        for t in &self.tanks {
            mass += f * t.capacity_kg;
            moment += t.position_m * (f * t.capacity_kg);
        }
        let cg = moment / mass;
        let point_inertia = |m: f64, pos_struct: &Vector3<f64>| {
            let r = structural_to_body(pos_struct, &cg);
            (Matrix3::identity() * r.norm_squared() - r * r.transpose()) * m
        };
        let mut inertia =
            self.empty_inertia_kg_m2 + point_inertia(self.empty_mass_kg, &self.empty_cg_m);
        for t in &self.tanks {
            inertia += point_inertia(f * t.capacity_kg, &t.position_m);
        }
        MassProperties {
            mass_kg: mass,
            cg_m: cg,
            inertia_kg_m2: inertia,
        }
    }

    /// The fuel fraction that gives a gross mass (clamped to the tanks' range).
    pub fn fuel_fraction_for_mass(&self, gross_mass_kg: f64) -> f64 {
        let capacity = self.fuel_capacity_kg();
        if capacity <= 0.0 {
            return 0.0;
        }
        ((gross_mass_kg - self.empty_mass_kg) / capacity).clamp(0.0, 1.0)
    }

    /// Position of a structural-frame point relative to the CG, in body axes.
    pub fn body_from_structural(
        &self,
        pos_struct: &Vector3<f64>,
        mass: &MassProperties,
    ) -> Vector3<f64> {
        structural_to_body(pos_struct, &mass.cg_m)
    }
}

/// Structural (x aft, y right, z up) point → body axes (x fwd, y right, z down) about `cg`.
pub fn structural_to_body(pos: &Vector3<f64>, cg: &Vector3<f64>) -> Vector3<f64> {
    Vector3::new(-(pos.x - cg.x), pos.y - cg.y, -(pos.z - cg.z))
}

fn check_inertia(i: &Matrix3<f64>) -> Result<(), String> {
    if i.iter().any(|v| !v.is_finite()) {
        return Err("inertia has a non-finite entry".into());
    }
    // Sylvester: positive definite iff all leading principal minors are positive
    let m1 = i[(0, 0)];
    let m2 = i[(0, 0)] * i[(1, 1)] - i[(0, 1)] * i[(1, 0)];
    let m3 = i.determinant();
    if !(m1 > 0.0 && m2 > 0.0 && m3 > 0.0) {
        return Err(format!(
            "inertia tensor is not positive definite (leading minors {m1:.4e}, {m2:.4e}, {m3:.4e})"
        ));
    }
    // triangle inequalities of principal moments (a physical body)
    let e = i.symmetric_eigenvalues();
    let (a, b, c) = (e[0], e[1], e[2]);
    if a + b < c * (1.0 - 1e-9) || a + c < b * (1.0 - 1e-9) || b + c < a * (1.0 - 1e-9) {
        return Err(format!(
            "principal moments {a:.4e}, {b:.4e}, {c:.4e} violate the triangle inequality (no real body has them)"
        ));
    }
    Ok(())
}

fn control_limit(
    key: &str,
    c: &ControlDef,
    dim: Dimension,
) -> Result<ControlLimit, (String, String)> {
    let unit = units::unit(&c.unit).map_err(|e| (format!("{key}.unit"), e.to_string()))?;
    let ok_dim = unit.dimension == dim
        || (dim == Dimension::Dimensionless && unit.dimension == Dimension::Dimensionless);
    if !ok_dim {
        return Err((
            format!("{key}.unit"),
            format!(
                "a {dim} unit is expected, found '{}' ({})",
                c.unit, unit.dimension
            ),
        ));
    }
    let (lo, hi) = (unit.to_si(c.range[0]), unit.to_si(c.range[1]));
    if !(lo.is_finite() && hi.is_finite() && lo < hi) {
        return Err((
            format!("{key}.range"),
            format!(
                "range must be [min, max] with min < max, found {:?}",
                c.range
            ),
        ));
    }
    let r = c.rate;
    let rates = [r.slow, r.medium, r.normal, r.fast].map(|x| x * unit.scale);
    if rates.iter().any(|x| !(x.is_finite() && *x > 0.0)) {
        return Err((format!("{key}.rate"), "rates must be positive".into()));
    }
    if !(rates[0] <= rates[1] && rates[1] <= rates[2] && rates[2] <= rates[3]) {
        return Err((
            format!("{key}.rate"),
            "rates must satisfy slow ≤ medium ≤ normal ≤ fast".into(),
        ));
    }
    Ok(ControlLimit {
        min: lo,
        max: hi,
        rates,
    })
}

/// Builds a table whose arguments must be exactly `expected` (engine tables).
fn engine_table(key: &str, def: &TableDef, expected: &[&str]) -> Result<Table, (String, String)> {
    if def
        .args
        .iter()
        .map(String::as_str)
        .ne(expected.iter().copied())
    {
        return Err((
            format!("{key}.args"),
            format!("expected args {expected:?}, found {:?}", def.args),
        ));
    }
    build_table(key, def)
}

/// Converts a table definition's breakpoints to SI by the units it states.
pub fn build_table(key: &str, def: &TableDef) -> Result<Table, (String, String)> {
    if !def.units.is_empty() && def.units.len() != def.args.len() {
        return Err((
            format!("{key}.units"),
            TableError::Units {
                args: def.args.len(),
                units: def.units.len(),
            }
            .to_string(),
        ));
    }
    if def.breakpoints.len() != def.args.len() {
        return Err((
            format!("{key}.breakpoints"),
            TableError::BreakpointLists {
                args: def.args.len(),
                breakpoints: def.breakpoints.len(),
            }
            .to_string(),
        ));
    }
    let mut bps = Vec::new();
    for (k, b) in def.breakpoints.iter().enumerate() {
        let scale = match def.units.get(k) {
            Some(u) => units::unit(u).map_err(|e| (format!("{key}.units"), e.to_string()))?,
            None => units::unit("1").map_err(|e| (format!("{key}.units"), e.to_string()))?,
        };
        bps.push(b.iter().map(|x| scale.to_si(*x)).collect());
    }
    Table::new(bps, def.values.clone()).map_err(|e| (key.to_string(), e.to_string()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn non_physical_inertia_is_rejected() {
        let ok = Matrix3::from_diagonal(&Vector3::new(1.0, 2.0, 2.5));
        assert!(check_inertia(&ok).is_ok());
        let not_pd = Matrix3::new(1.0, 0.0, 2.0, 0.0, 2.0, 0.0, 2.0, 0.0, 2.5);
        assert!(
            check_inertia(&not_pd)
                .unwrap_err()
                .contains("not positive definite")
        );
        let triangle = Matrix3::from_diagonal(&Vector3::new(1.0, 1.0, 5.0));
        assert!(check_inertia(&triangle).unwrap_err().contains("triangle"));
    }

    #[test]
    fn structural_to_body_flips_x_and_z() {
        let cg = Vector3::new(5.0, 0.0, 1.0);
        let r = structural_to_body(&Vector3::new(4.0, 2.0, 1.5), &cg);
        assert_eq!(r, Vector3::new(1.0, 2.0, -0.5));
    }
}
