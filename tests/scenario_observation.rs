//! The executor's observation computes only the variables the scenario reads at
//! each step (events looked for, observers due, THR's airspeed), and the forces
//! only when one of those needs them (the scenario issue's speed target). These
//! tests hold it to the reference, the full observation: the same flight, bit for
//! bit, and the same value of every variable.

use recon::dynamics::Simulation;
use recon::dynamics::model::{Controls, Model, N_VARS};
use recon::scenario::Case;
use recon::simulate::{self, Flight, RunLog};
use recon::vars::{self, Var, VarSet};
use std::path::Path;

const SEED_CASES: [&str; 7] = [
    "s1-normal-takeoff",
    "s2-engine-out-takeoff",
    "s3-crosswind-wet-takeoff",
    "s4-level-then-climb",
    "s5-approach-go-around-windshear",
    "s6-go-around-engine-out",
    "s7-landing",
];

fn load(rel: &str) -> Case {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(rel);
    Case::load(&path).unwrap_or_else(|e| panic!("{rel}: {e}"))
}

fn fly(case: &Case) -> (Flight, RunLog) {
    let (flight, _, log) = simulate::run(case).unwrap_or_else(|e| panic!("{e}"));
    (flight, log)
}

/// The reference run: a sample of every variable after every step, so that the
/// executor's observation is complete at every command.
fn fly_observing_everything(case: &Case) -> (Flight, RunLog) {
    let mut every_step = case.clone();
    every_step.output_rate_hz = 1.0 / case.dt_s;
    every_step.outputs = vars::ALL.to_vec();
    fly(&every_step)
}

#[test]
fn each_seed_scenario_flies_the_same_flight_as_with_the_full_observation() {
    for name in SEED_CASES {
        let case = load(&format!("cases/seed-000/{name}/case.toml"));
        let (flight, log) = fly(&case);
        let (reference, reference_log) = fly_observing_everything(&case);
        // the event and process logs: same events, times and memorised values
        assert_eq!(log, reference_log, "{name}: logs differ");
        // every sample of the case's rate is the reference's sample of the same time
        let time_of = |f: &Flight| f.column(Var::Time).expect("time recorded");
        let (t, t_ref) = (time_of(&flight), time_of(&reference));
        let mut j = 0;
        for (row, time) in flight.rows.iter().zip(&t) {
            while j < t_ref.len() && t_ref[j] != *time {
                j += 1;
            }
            assert!(j < t_ref.len(), "{name}: no reference sample at {time} s");
            for (v, x) in flight.vars.iter().zip(row) {
                let x_ref = reference.rows[j][*v as usize];
                assert!(
                    x.to_bits() == x_ref.to_bits(),
                    "{name}: {} at {time} s: {x} vs {x_ref} with the full observation",
                    v.name()
                );
            }
        }
        assert!(
            flight.rows.len() > 100,
            "{name}: {} samples",
            flight.rows.len()
        );
    }
}

/// A simulation of `case` 50 steps after its initial state with its initial controls
/// held, and those controls.
fn after_50_steps<'m>(case: &Case, model: &'m Model) -> (Simulation<'m>, Controls) {
    let (x0, u0, _) = simulate::initial_state(case, model).expect("initial state");
    let mut sim = Simulation::new(model, x0, u0, case.dt_s);
    for _ in 0..50 {
        sim.step(&u0).expect("steps");
    }
    (sim, u0)
}

#[test]
fn a_partial_observation_gives_each_asked_variable_exactly() {
    // an airborne trim (no gear contact) and a ground roll (three struts loaded)
    for rel in [
        "cases/commuter-doublet/case.toml",
        "cases/seed-000/s7-landing/case.toml",
        "cases/seed-000/s1-normal-takeoff/case.toml",
    ] {
        let case = load(rel);
        let model = simulate::model_of(&case);
        let (mut sim, u0) = after_50_steps(&case, &model);
        let full = sim.observe();
        let mut asked = 0;
        for &v in vars::ALL {
            if matches!(v, Var::Latitude | Var::Longitude) {
                continue; // the observation leaves the geodetic position to `outputs`
            }
            let mut o = [f64::NAN; N_VARS];
            sim.observe_into_and_keep(VarSet::of(&[v]), &mut o);
            assert_eq!(
                o[v as usize].to_bits(),
                full[v as usize].to_bits(),
                "{rel}: {} alone: {} vs {} in the full observation",
                v.name(),
                o[v as usize],
                full[v as usize]
            );
            asked += 1;
        }
        assert_eq!(asked, vars::ALL.len() - 2);
        // the step after a partial observation is the step after none
        let mut observed = sim.clone();
        let mut o = [f64::NAN; N_VARS];
        observed.observe_into_and_keep(VarSet::of(&[Var::Ias, Var::QDot]), &mut o);
        observed.step(&u0).expect("steps");
        sim.step(&u0).expect("steps");
        assert_eq!(observed.state, sim.state, "{rel}");
    }
}

/// The observation of the state without an evaluation of the model (kinematics, air
/// data, the struts alone: what an event or observer that reads no force costs) gives
/// the full observation's bits, alone and together, on the ground and in the air.
#[test]
fn an_observation_of_the_state_alone_gives_the_evaluations_values() {
    use recon::dynamics::model::{AIR_OUTPUTS, FORCE_OUTPUTS, GEAR_OUTPUTS, KINEMATIC_OUTPUTS};
    // the three sets and the geodetic position share out the vocabulary
    let geodetic = VarSet::of(&[Var::Latitude, Var::Longitude]);
    for (a, b) in [
        (KINEMATIC_OUTPUTS, AIR_OUTPUTS),
        (KINEMATIC_OUTPUTS, FORCE_OUTPUTS),
        (AIR_OUTPUTS, FORCE_OUTPUTS),
        (
            geodetic,
            KINEMATIC_OUTPUTS.union(AIR_OUTPUTS).union(FORCE_OUTPUTS),
        ),
    ] {
        assert!(!a.intersects(b), "{a:?} and {b:?} overlap");
    }
    let all = KINEMATIC_OUTPUTS
        .union(AIR_OUTPUTS)
        .union(FORCE_OUTPUTS)
        .union(geodetic);
    assert!(vars::ALL.iter().all(|v| all.contains(*v)));
    let state_vars = KINEMATIC_OUTPUTS.union(AIR_OUTPUTS).union(GEAR_OUTPUTS);
    for rel in [
        "cases/commuter-doublet/case.toml",
        "cases/seed-000/s7-landing/case.toml",
        "cases/seed-000/s3-crosswind-wet-takeoff/case.toml",
    ] {
        let case = load(rel);
        let model = simulate::model_of(&case);
        let (mut sim, u0) = after_50_steps(&case, &model);
        let full = sim.observe();
        let check = |asked: VarSet, o: &[f64; N_VARS], what: &str| {
            for v in asked.iter() {
                assert_eq!(
                    o[v as usize].to_bits(),
                    full[v as usize].to_bits(),
                    "{rel}: {} ({what}): {} vs {} in the full observation",
                    v.name(),
                    o[v as usize],
                    full[v as usize]
                );
            }
        };
        let (_, observer) = sim.state_and_observer();
        for v in state_vars.iter() {
            let mut o = [f64::NAN; N_VARS];
            observer.observe_state_into(VarSet::of(&[v]), &mut o);
            check(VarSet::of(&[v]), &o, "alone");
        }
        let mut o = [f64::NAN; N_VARS];
        observer.observe_state_into(state_vars, &mut o);
        check(state_vars, &o, "all together");
        // the step after it is the step after no observation (nothing was kept)
        let mut observed = sim.clone();
        observed
            .state_and_observer()
            .1
            .observe_state_into(state_vars, &mut o);
        observed.step(&u0).expect("steps");
        sim.step(&u0).expect("steps");
        assert_eq!(observed.state, sim.state, "{rel}");
    }
}
