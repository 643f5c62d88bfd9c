//! Shared helpers for the integration tests.
#![allow(dead_code)]

use recon::aircraft::Aircraft;
use recon::dynamics::atmosphere::Atmosphere;
use recon::dynamics::earth::{Origin, TangentPlane};
use recon::dynamics::ground::Runway;
use recon::dynamics::trim::TrimRequest;
use recon::dynamics::wind::WindField;
use recon::dynamics::{Controls, Environment, Model};
use recon::units::{deg, ft, kt, lb};
use std::path::{Path, PathBuf};

pub fn repo() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

pub fn commuter() -> Aircraft {
    Aircraft::load(&repo().join("cases/aircraft/commuter.toml")).expect("commuter loads")
}

/// Environment at the JSBSim reference position (reset00.xml), ISA, given wind.
pub fn environment(wind: WindField) -> Environment {
    let origin = Origin {
        lat_deg: 29.593978,
        lon_deg: -95.163839,
        elevation_m: 0.0,
    };
    Environment::new(
        Atmosphere::default(),
        TangentPlane::new(origin),
        wind,
        Runway::default(),
    )
}

/// The commuter at a gross weight (lb), in calm ISA.
pub fn model_at_weight_lb(weight_lb: f64) -> Model {
    model_with(weight_lb, WindField::calm())
}

/// The commuter with the terrain 3 km below sea level: figures "at sea level" out of ground
/// effect, as in the JSBSim reference (whose L410 has no ground effect).
pub fn model_airborne(weight_lb: f64) -> Model {
    let mut m = model_at_weight_lb(weight_lb);
    let origin = Origin {
        elevation_m: -3000.0,
        ..m.env.plane.origin
    };
    m.env.plane = TangentPlane::new(origin);
    m
}

pub fn model_with(weight_lb: f64, wind: WindField) -> Model {
    let ac = commuter();
    let f = ac.fuel_fraction_for_mass(lb(weight_lb));
    let mass = ac.mass_properties(f);
    Model::new(ac, mass, environment(wind))
}

/// Level-flight trim request: CAS kt, altitude ft (geometric = pressure in ISA to 0.01 %), flaps deg, gear.
pub fn level(cas_kt: f64, alt_ft: f64, flap_deg: f64, gear_down: bool) -> TrimRequest {
    let config = Controls {
        flap: deg(flap_deg),
        gear: if gear_down { 1.0 } else { 0.0 },
        engine_running: [true, true, false, false],
        ..Controls::default()
    };
    TrimRequest::level(kt(cas_kt), ft(alt_ft), config)
}

/// The Python with jsbsim installed (made by tests/run.sh), or RECON_PYTHON.
pub fn python() -> PathBuf {
    if let Ok(p) = std::env::var("RECON_PYTHON") {
        return PathBuf::from(p);
    }
    repo().join(".venv/bin/python")
}

/// Runs `tests/reference/jsbsim_l410.py <sub> --out <tmp>` and parses the JSON.
pub fn jsbsim(sub: &str) -> serde_json::Value {
    let py = python();
    assert!(
        py.exists(),
        "{} not found: run tests/run.sh (it makes the Python environment with jsbsim==1.3.3), or set RECON_PYTHON",
        py.display()
    );
    let out = std::env::temp_dir().join(format!("recon-jsbsim-{sub}-{}.json", std::process::id()));
    let status = std::process::Command::new(&py)
        .arg(repo().join("tests/reference/jsbsim_l410.py"))
        .arg(sub)
        .arg("--out")
        .arg(&out)
        .status()
        .expect("python runs");
    assert!(status.success(), "jsbsim_l410.py {sub} failed");
    let v = read_json(&out);
    let _ = std::fs::remove_file(&out);
    v
}

pub fn read_json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).expect("json readable"))
        .expect("valid json")
}

pub fn f(v: &serde_json::Value, path: &[&str]) -> f64 {
    let mut x = v;
    for p in path {
        x = &x[*p];
    }
    x.as_f64()
        .unwrap_or_else(|| panic!("no number at {path:?}"))
}
