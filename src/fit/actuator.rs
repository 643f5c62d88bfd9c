//! The motion of a control the recorder saw only coarsely (seed 001, step 3
//! of the analysis process: the recorded controls become H processes).
//!
//! A landing-gear discrete (up / in transit / down, sampled once a second)
//! says little about where the gear was while it moved; read as a straight
//! line between its samples it puts the gear's drag seconds away from where
//! it was, and the fit then trades that misfit against drag and thrust. The
//! actuator, though, moves at a known rate (the aircraft's `normal` rate for
//! the control: the gear's travel time). So every transition between two
//! steady levels is rebuilt as the actuator's ramp: it starts at the time `s`
//! that agrees with every sample of the transition to within half the
//! recorded resolution (the sample is the nearest recorded level), taking the
//! middle of the interval of such `s`. Where no ramp at that rate agrees with
//! the samples, the transition is left as recorded and the caller is told.

/// A record is coarse, and rebuilt here, when its step is at least this part
/// of the control's travel (a gear discrete's is a half; a flap angle's a few
/// thousandths).
pub const COARSE_FRACTION_OF_TRAVEL: f64 = 0.1;

/// The step between recorded levels, SI: the stated resolution, or else the
/// closest spacing of a discrete's states.
pub fn record_step(ch: &crate::recording::Channel) -> Option<f64> {
    if let Some(r) = ch.resolution_si.filter(|r| *r > 0.0) {
        return Some(r);
    }
    let mut levels: Vec<f64> = ch.states.iter().map(|(_, v)| ch.unit.to_si(*v)).collect();
    levels.sort_by(f64::total_cmp);
    levels
        .windows(2)
        .map(|w| w[1] - w[0])
        .filter(|d| *d > 0.0)
        .min_by(f64::total_cmp)
}

/// A rebuilt drive: breakpoints (s, SI) to interpolate linearly, and the
/// transitions that did not fit a ramp at the actuator rate (their first
/// sample time, s).
#[derive(Debug, Clone, PartialEq)]
pub struct ActuatorMotion {
    pub times_s: Vec<f64>,
    pub values: Vec<f64>,
    pub inconsistent_at_s: Vec<f64>,
}

/// Rebuilds the transitions of a discrete record (`times_s` increasing,
/// `values` SI) as ramps at `rate_per_s` (SI per second, > 0), each sample
/// being within `half_resolution` of the actuator's position at its time.
pub fn ramps_at_actuator_rate(
    times_s: &[f64],
    values: &[f64],
    half_resolution: f64,
    rate_per_s: f64,
) -> ActuatorMotion {
    let n = times_s.len().min(values.len());
    let mut out = ActuatorMotion {
        times_s: Vec::with_capacity(n + 4),
        values: Vec::with_capacity(n + 4),
        inconsistent_at_s: Vec::new(),
    };
    let usable = rate_per_s > 0.0 && half_resolution >= 0.0; // false for NaN too
    if n == 0 || !usable {
        out.times_s.extend_from_slice(&times_s[..n]);
        out.values.extend_from_slice(&values[..n]);
        return out;
    }
    let push = |out: &mut ActuatorMotion, t: f64, v: f64| {
        if out.times_s.last().is_none_or(|&last| t > last) {
            out.times_s.push(t);
            out.values.push(v);
        }
    };
    // `a`: the last sample of a steady level; the transition passes through
    // levels in the same direction that are held no longer than the actuator
    // takes to cross one (2h / rate), and ends at the first sample `b` of the
    // next level it stays at (or the record's last level)
    let crossing_s = 2.0 * half_resolution / rate_per_s + 1e-9;
    let run_end = |k: usize| {
        let mut e = k;
        while e + 1 < n && values[e + 1] == values[k] {
            e += 1;
        }
        e
    };
    let mut i = 0;
    push(&mut out, times_s[0], values[0]);
    while i + 1 < n {
        if values[i + 1] == values[i] {
            i += 1;
            continue;
        }
        let a = i;
        let rising = values[a + 1] > values[a];
        let mut b = a + 1;
        loop {
            let e = run_end(b);
            let passes_on = e + 1 < n
                && (values[e + 1] > values[e]) == rising
                && times_s[e] - times_s[b] <= crossing_s;
            if !passes_on {
                break;
            }
            b = e + 1;
        }
        let (from, to) = (values[a], values[b]);
        match ramp_start_s(&times_s[a..=b], &values[a..=b], half_resolution, rate_per_s) {
            Some(s) => {
                // the ramp may start before the last steady sample (even
                // before the window) and end after the first one of the next
                // level: the steady points it passes are dropped
                while out.times_s.last().is_some_and(|&t| t >= s)
                    && out.values.last() == Some(&from)
                {
                    out.times_s.pop();
                    out.values.pop();
                }
                push(&mut out, s, from);
                push(&mut out, s + (to - from).abs() / rate_per_s, to);
            }
            _ => {
                out.inconsistent_at_s.push(times_s[a]);
                for k in a..b {
                    push(&mut out, times_s[k], values[k]);
                }
            }
        }
        push(&mut out, times_s[b], to);
        i = b;
    }
    push(&mut out, times_s[n - 1], values[n - 1]);
    out
}

/// Start time of a ramp from `values[0]` to the last value at `rate_per_s`
/// that passes within `h` of every sample, the middle of the feasible
/// interval; `None` if there is none.
fn ramp_start_s(times_s: &[f64], values: &[f64], h: f64, rate_per_s: f64) -> Option<f64> {
    let (from, to) = (values[0], *values.last()?);
    let travel = (to - from).abs();
    if travel == 0.0 {
        return None;
    }
    // the progress d(t) = clamp(rate (t − s), 0, travel) must lie in
    // [|v − from| − h, |v − from| + h] at every sample
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (&t, &v) in times_s.iter().zip(values) {
        let progress = (v - from).abs();
        let (need_at_least, allow_at_most) = (progress - h, progress + h);
        if need_at_least > travel || allow_at_most < 0.0 {
            return None;
        }
        if need_at_least > 0.0 {
            hi = hi.min(t - need_at_least / rate_per_s);
        }
        if allow_at_most < travel {
            lo = lo.max(t - allow_at_most / rate_per_s);
        }
    }
    (lo.is_finite() && hi.is_finite() && lo <= hi).then_some(0.5 * (lo + hi))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The position of a gear retracting at 0.2/s from `start_s`.
    fn gear_at(t: f64, start_s: f64) -> f64 {
        (1.0 - 0.2 * (t - start_s)).clamp(0.0, 1.0)
    }

    /// `n` samples at 1 Hz from `first_s` of that gear, recorded as the nearest of
    /// up / in transit / down (0, 0.5, 1: half resolution 0.25).
    fn recorded_gear(first_s: f64, n: usize, start_s: f64) -> (Vec<f64>, Vec<f64>) {
        let times: Vec<f64> = (0..n).map(|k| first_s + k as f64).collect();
        let values = times
            .iter()
            .map(|&t| (gear_at(t, start_s) * 2.0).round() / 2.0)
            .collect();
        (times, values)
    }

    #[test]
    fn a_gear_discrete_at_one_hertz_gives_back_its_retraction_within_the_sampling_bound() {
        let start = 31.24;
        let (times, values) = recorded_gear(28.36, 12, start);
        let m = ramps_at_actuator_rate(&times, &values, 0.25, 0.2);
        assert!(m.inconsistent_at_s.is_empty());
        // the feasible starts are [31.11, 31.61] (worked by hand from the four
        // samples 32.36 … 35.36): the middle, 31.36, is 0.12 s from the truth
        let interp = |t: f64| {
            let i = m
                .times_s
                .partition_point(|x| *x <= t)
                .clamp(1, m.times_s.len() - 1);
            let f = ((t - m.times_s[i - 1]) / (m.times_s[i] - m.times_s[i - 1])).clamp(0.0, 1.0);
            m.values[i - 1] + (m.values[i] - m.values[i - 1]) * f
        };
        let mut worst: f64 = 0.0;
        for k in 0..1000 {
            let t = 29.0 + k as f64 * 0.01;
            worst = worst.max((interp(t) - gear_at(t, start)).abs());
        }
        // 0.12 s at 0.2/s is 0.024 of travel; straight lines between the
        // samples are off by up to 0.37
        assert!(worst < 0.03, "worst {worst}");
    }

    #[test]
    fn a_retraction_that_began_before_the_first_sample_starts_there() {
        // the window opens at 32.36 s with the gear already 0.22 of the way up
        let (times, values) = recorded_gear(32.36, 8, 31.24);
        let m = ramps_at_actuator_rate(&times, &values, 0.25, 0.2);
        assert!(m.inconsistent_at_s.is_empty());
        // the ramp starts at 31.36 s (the middle of [31.11, 31.61]), before the first sample
        assert!((m.times_s[0] - 31.36).abs() < 1e-9, "{:?}", m.times_s);
        assert_eq!(m.values[0], 1.0);
        assert!((m.times_s[1] - 36.36).abs() < 1e-9 && m.values[1] == 0.0);
    }

    #[test]
    fn a_record_that_no_ramp_at_the_rate_explains_is_kept_as_recorded() {
        // down to up within one second: faster than a 5 s travel can go
        let times = [0.0, 1.0, 2.0, 3.0];
        let values = [1.0, 1.0, 0.0, 0.0];
        let m = ramps_at_actuator_rate(&times, &values, 0.25, 0.2);
        assert_eq!(m.inconsistent_at_s, vec![1.0]);
        assert_eq!(m.times_s, times.to_vec());
        assert_eq!(m.values, values.to_vec());
    }

    #[test]
    fn extension_and_retraction_both_rebuild() {
        // up, extends from 2.5 s (down at 7.5 s), retracts from 20.2 s
        let times: Vec<f64> = (0..30).map(|k| k as f64).collect();
        let truth = |t: f64| {
            if t < 20.2 {
                (0.2 * (t - 2.5)).clamp(0.0, 1.0)
            } else {
                gear_at(t, 20.2)
            }
        };
        let values: Vec<f64> = times
            .iter()
            .map(|&t| (truth(t) * 2.0).round() / 2.0)
            .collect();
        let m = ramps_at_actuator_rate(&times, &values, 0.25, 0.2);
        assert!(m.inconsistent_at_s.is_empty());
        for (t, v) in m.times_s.iter().zip(&m.values) {
            // every breakpoint within 0.5 s of travel (0.1) of the truth
            assert!((v - truth(*t)).abs() <= 0.1, "{t}: {v} vs {}", truth(*t));
        }
    }
}
