//! The vocabulary of flight variables, V = {v¹ … vᴺ} (seed 001, "FLIGHT
//! VARIABLE", frame (1)): R[v] = {code, v_min, v_max, name, unit, frame,
//! definition}.
//!
//! Every variable the model produces or a file may name is a [`Var`]: a typed
//! id, never a free string inside the code. Files name variables by
//! [`VarSpec::name`] (snake_case), reports show [`VarSpec::unit`] (the display
//! unit), and the value itself is always SI (see [`crate::units`]). The display
//! range `min..max` (in the display unit) is used for plots and for the
//! "state past the vocabulary's limits" divergence check of the integrator.

use crate::units::{self, Unit};
use std::fmt;

/// The reference frame a variable is expressed in (seed 001: "coordinate system").
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Frame {
    /// Not a vector component.
    None,
    /// Local earth frame: x north, y east, z down, on the tangent plane at the case origin.
    EarthNed,
    /// Geodetic (WGS-84) latitude, longitude, height.
    Geodetic,
    /// Body frame: x forward, y right wing, z down.
    Body,
    /// Wind (air-path) frame: x along the air-relative velocity.
    Wind,
    /// Runway frame: x along the runway heading from the threshold, y right, z down.
    Runway,
}

/// R[v]: the frame-specification of a flight variable.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct VarSpec {
    /// The seed's numeric code i of vⁱ.
    pub code: u16,
    /// The identifier files and reports use (snake_case).
    pub name: &'static str,
    /// Display unit symbol (see [`crate::units`]); the value inside is SI.
    pub unit: &'static str,
    pub frame: Frame,
    /// Display/check range, in the display unit.
    pub min: f64,
    pub max: f64,
    pub definition: &'static str,
}

macro_rules! vocabulary {
    ($( $var:ident = $code:literal, $name:literal, $unit:literal, $frame:ident, $min:expr, $max:expr, $def:literal; )*) => {
        /// A flight variable of the vocabulary V.
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
        pub enum Var { $( $var ),* }

        /// All variables, in code order.
        pub const ALL: &[Var] = &[ $( Var::$var ),* ];

        impl Var {
            /// R[v] for this variable.
            pub const fn spec(self) -> &'static VarSpec {
                match self {
                    $( Var::$var => &VarSpec {
                        code: $code, name: $name, unit: $unit, frame: Frame::$frame,
                        min: $min, max: $max, definition: $def,
                    } ),*
                }
            }
        }
    };
}

vocabulary! {
    // time
    Time = 1, "time", "s", None, 0.0, 1.0e5, "time from the case start";
    // position
    North = 2, "north", "m", EarthNed, -1.0e6, 1.0e6, "north position of the CG from the case origin";
    East = 3, "east", "m", EarthNed, -1.0e6, 1.0e6, "east position of the CG from the case origin";
    AltMsl = 4, "alt_msl", "ft", None, -2000.0, 60000.0, "geometric altitude of the CG above mean sea level";
    HeightAgl = 5, "height_agl", "ft", None, -100.0, 60000.0, "height of the CG above the terrain below it";
    PressureAlt = 6, "pressure_altitude", "ft", None, -2000.0, 60000.0, "ISA pressure altitude (static pressure referred to 1013.25 hPa)";
    RadioAlt = 7, "radio_altitude", "ft", None, -20.0, 2500.0, "height of the lowest gear contact point above the terrain";
    Latitude = 8, "latitude", "deg", Geodetic, -90.0, 90.0, "WGS-84 geodetic latitude of the CG";
    Longitude = 9, "longitude", "deg", Geodetic, -180.0, 180.0, "WGS-84 longitude of the CG";
    RunwayX = 10, "runway_x", "m", Runway, -50_000.0, 50_000.0, "distance along the runway heading from the case origin";
    RunwayY = 11, "runway_y", "m", Runway, -50_000.0, 50_000.0, "distance right of the runway centreline";
    // inertial velocity
    VelNorth = 12, "vel_north", "kt", EarthNed, -600.0, 600.0, "ground (inertial) velocity, north component";
    VelEast = 13, "vel_east", "kt", EarthNed, -600.0, 600.0, "ground (inertial) velocity, east component";
    VelDown = 14, "vel_down", "ft/min", EarthNed, -20_000.0, 20_000.0, "ground (inertial) velocity, down component";
    VerticalSpeed = 15, "vertical_speed", "ft/min", None, -20_000.0, 20_000.0, "rate of climb, positive up";
    GroundSpeed = 16, "ground_speed", "kt", None, 0.0, 600.0, "horizontal ground speed";
    Track = 17, "track", "deg", None, 0.0, 360.0, "true ground track, clockwise from north";
    U = 18, "u", "m/s", Body, -350.0, 350.0, "ground velocity along body x";
    V = 19, "v", "m/s", Body, -350.0, 350.0, "ground velocity along body y";
    W = 20, "w", "m/s", Body, -350.0, 350.0, "ground velocity along body z";
    // air data
    Tas = 21, "tas", "kt", None, 0.0, 600.0, "true airspeed";
    Cas = 22, "cas", "kt", None, 0.0, 600.0, "calibrated airspeed (compressible, ISA sea-level reference)";
    Ias = 23, "ias", "km/h", None, 0.0, 1100.0, "indicated airspeed (no position error modelled: equals CAS)";
    Eas = 24, "eas", "kt", None, 0.0, 600.0, "equivalent airspeed";
    Mach = 25, "mach", "Mach", None, 0.0, 1.5, "Mach number";
    Alpha = 26, "alpha", "deg", Body, -90.0, 90.0, "angle of attack, nose above the relative wind positive";
    Beta = 27, "beta", "deg", Body, -90.0, 90.0, "sideslip angle, relative wind from the right positive";
    AlphaDot = 28, "alpha_dot", "deg/s", None, -200.0, 200.0, "rate of change of the angle of attack";
    Qbar = 29, "qbar", "Pa", None, 0.0, 60_000.0, "dynamic pressure";
    // attitude
    Phi = 30, "phi", "deg", None, -180.0, 180.0, "bank (roll) angle, right wing down positive";
    Theta = 31, "theta", "deg", None, -90.0, 90.0, "pitch angle, nose up positive";
    Psi = 32, "psi", "deg", None, 0.0, 360.0, "true heading, clockwise from north";
    Gamma = 33, "gamma", "deg", None, -90.0, 90.0, "flight-path angle relative to the ground, climbing positive";
    GammaAir = 34, "gamma_air", "deg", None, -90.0, 90.0, "flight-path angle relative to the air mass";
    // rates
    P = 35, "p", "deg/s", Body, -200.0, 200.0, "roll rate";
    Q = 36, "q", "deg/s", Body, -200.0, 200.0, "pitch rate";
    R = 37, "r", "deg/s", Body, -200.0, 200.0, "yaw rate";
    PDot = 38, "p_dot", "deg/s2", Body, -1000.0, 1000.0, "roll acceleration";
    QDot = 39, "q_dot", "deg/s2", Body, -1000.0, 1000.0, "pitch acceleration";
    RDot = 40, "r_dot", "deg/s2", Body, -1000.0, 1000.0, "yaw acceleration";
    // accelerometers (specific force at the CG, FDR signs)
    Nx = 41, "nx", "g", Body, -3.0, 3.0, "longitudinal load factor (specific force along body x), forward positive";
    Ny = 42, "ny", "g", Body, -3.0, 3.0, "lateral load factor (specific force along body y), right positive";
    Nz = 43, "nz", "g", Body, -5.0, 8.0, "normal load factor (specific force along -body z), +1 g in level flight";
    // aerodynamics
    Cl = 44, "cl", "1", Wind, -3.0, 4.0, "total lift coefficient";
    Cd = 45, "cd", "1", Wind, -0.5, 3.0, "total drag coefficient";
    Cy = 46, "cy", "1", Wind, -2.0, 2.0, "total side-force coefficient";
    CRoll = 47, "c_roll", "1", Body, -1.0, 1.0, "rolling-moment coefficient about the aerodynamic reference point";
    CPitch = 48, "c_pitch", "1", Body, -2.0, 2.0, "pitching-moment coefficient about the aerodynamic reference point";
    CYaw = 49, "c_yaw", "1", Body, -1.0, 1.0, "yawing-moment coefficient about the aerodynamic reference point";
    Lift = 50, "lift", "N", Wind, -1.0e6, 1.0e6, "aerodynamic lift";
    Drag = 51, "drag", "N", Wind, -1.0e6, 1.0e6, "aerodynamic drag";
    // controls (surface positions)
    Elevator = 52, "elevator", "deg", None, -30.0, 30.0, "elevator deflection, trailing edge down positive (nose-down)";
    Aileron = 53, "aileron", "deg", None, -30.0, 30.0, "left aileron deflection, trailing edge down positive (rolls right); right = -left";
    Rudder = 54, "rudder", "deg", None, -30.0, 30.0, "rudder deflection, trailing edge left positive (yaws the nose left)";
    Flap = 55, "flap", "deg", None, 0.0, 50.0, "flap deflection";
    Gear = 56, "gear", "1", None, 0.0, 1.0, "landing-gear position: 0 up and locked, 1 down and locked";
    Spoiler = 57, "spoiler", "deg", None, 0.0, 90.0, "ground-spoiler deflection";
    Airbrake = 58, "airbrake", "deg", None, 0.0, 90.0, "airbrake (speedbrake) deflection";
    BrakeLeft = 59, "brake_left", "1", None, 0.0, 1.0, "left wheel-brake application, 0 off to 1 full";
    BrakeRight = 60, "brake_right", "1", None, 0.0, 1.0, "right wheel-brake application, 0 off to 1 full";
    Steering = 61, "steering", "deg", None, -90.0, 90.0, "nose-wheel steering angle, nose wheel right positive";
    Throttle1 = 62, "throttle_1", "%", None, -100.0, 100.0, "left power-lever position: 0 idle, 100 maximum, negative reverse";
    Throttle2 = 63, "throttle_2", "%", None, -100.0, 100.0, "right power-lever position: 0 idle, 100 maximum, negative reverse";
    Trim = 64, "pitch_trim", "deg", None, -30.0, 30.0, "elevator trim contribution to the elevator deflection";
    // engines
    Thrust1 = 65, "thrust_1", "N", Body, -50_000.0, 50_000.0, "left engine thrust along its thrust line";
    Thrust2 = 66, "thrust_2", "N", Body, -50_000.0, 50_000.0, "right engine thrust along its thrust line";
    Power1 = 67, "power_1", "%", None, 0.0, 120.0, "left engine spool state: 0 idle, 100 maximum";
    Power2 = 68, "power_2", "%", None, 0.0, 120.0, "right engine spool state: 0 idle, 100 maximum";
    Running1 = 69, "running_1", "1", None, 0.0, 1.0, "left engine running (1) or failed (0)";
    Running2 = 70, "running_2", "1", None, 0.0, 1.0, "right engine running (1) or failed (0)";
    // environment
    WindNorth = 71, "wind_north", "m/s", EarthNed, -100.0, 100.0, "air-mass velocity, north component (direction the air moves to)";
    WindEast = 72, "wind_east", "m/s", EarthNed, -100.0, 100.0, "air-mass velocity, east component";
    WindDown = 73, "wind_down", "m/s", EarthNed, -50.0, 50.0, "air-mass velocity, down component (positive is a downdraft)";
    WindSpeed = 74, "wind_speed", "kt", None, 0.0, 200.0, "horizontal wind speed";
    WindFrom = 75, "wind_from", "deg", None, 0.0, 360.0, "direction the horizontal wind blows from, true";
    Density = 76, "density", "kg/m3", None, 0.0, 1.5, "air density";
    StaticPressure = 77, "static_pressure", "hPa", None, 0.0, 1100.0, "static air pressure";
    Temperature = 78, "temperature", "degC", None, -90.0, 60.0, "static air temperature";
    RainIntensity = 79, "rain_intensity", "mm/h", None, 0.0, 2000.0, "rain intensity (liquid water flux)";
    RunwayMu = 80, "runway_mu", "1", None, 0.0, 1.0, "runway adhesion factor (scales tyre friction)";
    // mass
    Mass = 81, "mass", "kg", None, 0.0, 500_000.0, "gross mass";
    CgX = 82, "cg_x", "m", None, -100.0, 100.0, "CG station (structural x, aft positive)";
    // ground
    OnGround = 83, "on_ground", "1", None, 0.0, 1.0, "weight on wheels: 1 when any gear strut is compressed";
    LoadNose = 84, "load_nose", "N", None, 0.0, 1.0e6, "nose-gear vertical load";
    LoadLeft = 85, "load_left", "N", None, 0.0, 1.0e6, "left main-gear vertical load";
    LoadRight = 86, "load_right", "N", None, 0.0, 1.0e6, "right main-gear vertical load";
    // energy
    EnergyHeight = 87, "energy_height", "ft", None, -2000.0, 80_000.0, "specific energy height above the terrain: h_agl + TAS²/(2 g)";
    EnergyRate = 88, "energy_rate", "ft/min", None, -20_000.0, 20_000.0, "rate of change of the energy height";
}

impl Var {
    /// The variable a file names, e.g. `"alpha"`, or `None`.
    pub fn from_name(name: &str) -> Option<Var> {
        ALL.iter().copied().find(|v| v.spec().name == name)
    }

    /// The variable with seed code `code`, or `None`.
    pub fn from_code(code: u16) -> Option<Var> {
        ALL.iter().copied().find(|v| v.spec().code == code)
    }

    /// The identifier used in files.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// The display unit. Every vocabulary symbol is a known unit (tested).
    pub fn unit(self) -> Unit {
        units::unit(self.spec().unit).unwrap_or(Unit {
            symbol: "1",
            dimension: units::Dimension::Dimensionless,
            scale: 1.0,
            offset: 0.0,
        })
    }

    /// Converts an SI value of this variable to its display unit.
    pub fn display(self, value_si: f64) -> f64 {
        self.unit().from_si(value_si)
    }

    /// The display range converted to SI, as (min, max).
    pub fn range_si(self) -> (f64, f64) {
        let s = self.spec();
        let unit = self.unit();
        (unit.to_si(s.min), unit.to_si(s.max))
    }

    /// The names of all variables, comma separated (for error messages).
    pub fn known_names() -> String {
        ALL.iter().map(|v| v.name()).collect::<Vec<_>>().join(", ")
    }
}

/// A set of vocabulary variables, one bit per [`Var`]: e.g. the variables a
/// scenario reads, so that an observation computes only those (see
/// [`crate::dynamics::model::Model::derivatives`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct VarSet(u128);

// one bit per variable
const _: () = assert!(ALL.len() <= 128);

impl VarSet {
    /// No variable.
    pub const EMPTY: VarSet = VarSet(0);
    /// Every variable of the vocabulary.
    pub const ALL: VarSet = VarSet::of(ALL);

    /// The set of these variables.
    pub const fn of(vars: &[Var]) -> VarSet {
        let mut bits = 0u128;
        let mut k = 0;
        while k < vars.len() {
            bits |= 1u128 << (vars[k] as u32);
            k += 1;
        }
        VarSet(bits)
    }

    pub fn insert(&mut self, v: Var) {
        self.0 |= 1u128 << (v as u32);
    }

    #[inline]
    pub const fn contains(self, v: Var) -> bool {
        self.0 & (1u128 << (v as u32)) != 0
    }

    /// The variables of both sets.
    #[inline]
    pub const fn union(self, other: VarSet) -> VarSet {
        VarSet(self.0 | other.0)
    }

    /// Whether every variable of `other` is in the set.
    #[inline]
    pub const fn contains_all(self, other: VarSet) -> bool {
        other.0 & !self.0 == 0
    }

    /// The variables of the set that are not in `other`.
    #[inline]
    pub const fn difference(self, other: VarSet) -> VarSet {
        VarSet(self.0 & !other.0)
    }

    /// Whether the set has no variable.
    #[inline]
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// Whether any variable of `other` is in the set.
    #[inline]
    pub const fn intersects(self, other: VarSet) -> bool {
        self.0 & other.0 != 0
    }

    /// The variables of the set, in code order.
    pub fn iter(self) -> impl Iterator<Item = Var> {
        ALL.iter().copied().filter(move |v| self.contains(*v))
    }
}

impl FromIterator<Var> for VarSet {
    fn from_iter<I: IntoIterator<Item = Var>>(vars: I) -> VarSet {
        let mut set = VarSet::EMPTY;
        for v in vars {
            set.insert(v);
        }
        set
    }
}

impl fmt::Display for Var {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl serde::Serialize for Var {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> serde::Deserialize<'de> for Var {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Var, D::Error> {
        let name = String::deserialize(d)?;
        Var::from_name(&name).ok_or_else(|| {
            serde::de::Error::custom(format!(
                "unknown flight variable '{name}' (expected one of: {})",
                Var::known_names()
            ))
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::collections::HashSet;

    #[test]
    fn every_variable_has_a_unique_code_and_name_and_a_known_unit() {
        let mut codes = HashSet::new();
        let mut names = HashSet::new();
        for &v in ALL {
            let s = v.spec();
            assert!(codes.insert(s.code), "duplicate code {}", s.code);
            assert!(names.insert(s.name), "duplicate name {}", s.name);
            assert!(
                units::unit(s.unit).is_ok(),
                "{}: unknown unit {}",
                s.name,
                s.unit
            );
            assert!(s.min < s.max, "{}: empty range", s.name);
            assert_eq!(Var::from_name(s.name), Some(v));
            assert_eq!(Var::from_code(s.code), Some(v));
        }
        assert!(ALL.len() >= 80);
    }

    #[test]
    fn seed_example_roll_rate_frame_spec() {
        // seed 001 frame (1): R[v22] = {22, -25, 25, roll_rate, degr/s, body, ...}
        let p = Var::P.spec();
        assert_eq!(p.unit, "deg/s");
        assert_eq!(p.frame, Frame::Body);
        let (lo, hi) = Var::P.range_si();
        assert!((hi - 200.0_f64.to_radians()).abs() < 1e-12 && lo < 0.0);
        assert!((Var::P.display(1.0) - 57.295_779_5).abs() < 1e-6);
    }

    #[test]
    fn a_var_set_holds_exactly_its_variables() {
        let set = VarSet::of(&[Var::Time, Var::EnergyRate, Var::Ias]);
        assert_eq!(
            set.iter().collect::<Vec<_>>(),
            vec![Var::Time, Var::Ias, Var::EnergyRate]
        );
        assert!(!set.contains(Var::Cas));
        assert!(set.intersects(VarSet::of(&[Var::Cas, Var::Ias])));
        assert!(!set.intersects(VarSet::of(&[Var::Cas, Var::Tas])));
        assert!(set.contains_all(VarSet::of(&[Var::Time, Var::Ias])));
        assert!(set.contains_all(VarSet::EMPTY));
        assert!(!set.contains_all(VarSet::of(&[Var::Time, Var::Cas])));
        assert_eq!(set.union(VarSet::of(&[Var::Cas])).iter().count(), 4);
        assert_eq!(VarSet::ALL.iter().count(), ALL.len());
        assert_eq!(VarSet::EMPTY.iter().count(), 0);
        assert_eq!(
            [Var::Ias, Var::Time].into_iter().collect::<VarSet>(),
            VarSet::of(&[Var::Time, Var::Ias])
        );
    }

    #[test]
    fn unknown_names_are_errors_listing_the_vocabulary() {
        let err = serde_json::from_str::<Var>("\"alfa\"").unwrap_err();
        assert!(err.to_string().contains("unknown flight variable 'alfa'"));
        assert_eq!(
            serde_json::from_str::<Var>("\"alpha\"").unwrap(),
            Var::Alpha
        );
    }
}
