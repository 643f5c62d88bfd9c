//! Sensor models for synthetic recordings: what a recorder adds to the truth
//! before it quantises it. Used by `recon export --sensors` to make twin-
//! experiment recordings (issue 5: a known truth "recorded as the recorder
//! would", with rates and resolution from the frame layout, and the noise and
//! bias given here).
//!
//! ```toml
//! seed = 191                      # the noise is reproducible from it
//! [[sensor]]
//! channel = "pressure_altitude"   # a channel of the recorder map
//! noise = "4 ft"                  # 1σ of white Gaussian noise per sample
//! bias = "30 ft"                  # a constant offset
//! ```
//!
//! Each channel draws from its own stream (seeded by the seed and the channel
//! name), so adding or removing a sensor does not change the others' noise.

use crate::recording::ResolvedChannel;
use crate::units;
use rand::SeedableRng;
use rand::rngs::StdRng;
use rand_distr::{Distribution, Normal};
use serde::Deserialize;
use std::path::Path;

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorsFile {
    seed: u64,
    #[serde(default)]
    sensor: Vec<SensorDef>,
}

#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct SensorDef {
    channel: String,
    #[serde(default)]
    noise: Option<String>,
    #[serde(default)]
    bias: Option<String>,
}

/// One channel's error model, SI.
#[derive(Debug, Clone)]
pub struct Sensor {
    pub channel: String,
    pub noise_sigma_si: f64,
    pub bias_si: f64,
}

/// The sensors of a synthetic recorder.
#[derive(Debug, Clone, Default)]
pub struct SensorModel {
    pub seed: u64,
    pub sensors: Vec<Sensor>,
}

/// The noise source of one channel.
pub struct SensorStream {
    rng: StdRng,
    noise: Option<Normal<f64>>,
    bias_si: f64,
}

impl SensorStream {
    /// The recorded value of a true SI value.
    pub fn measure(&mut self, truth_si: f64) -> f64 {
        let n = self.noise.map_or(0.0, |d| d.sample(&mut self.rng));
        truth_si + self.bias_si + n
    }
}

impl SensorModel {
    /// Reads a sensors file and checks it against the recorder map's channels
    /// (names exist, units are of each channel's dimension).
    pub fn load(
        path: &Path,
        channels: &[ResolvedChannel],
    ) -> Result<SensorModel, crate::files::FileError> {
        let (file, text): (SensorsFile, String) = crate::files::load_toml(path)?;
        let mut sensors = Vec::new();
        for (k, s) in file.sensor.iter().enumerate() {
            let at = |f: &str, m: String| {
                crate::files::FileError::at_key(path, &text, &format!("sensor[{k}].{f}"), m)
            };
            let Some(rc) = channels.iter().find(|c| c.name == s.channel) else {
                let names: Vec<&str> = channels.iter().map(|c| c.name.as_str()).collect();
                return Err(at(
                    "channel",
                    format!(
                        "'{}' is not a channel of the recorder map (expected one of {})",
                        s.channel,
                        names.join(", ")
                    ),
                ));
            };
            let dim = rc.display_unit.dimension;
            // noise and bias are differences: a unit's offset (degC) does not apply
            let q = |f: &str, t: &Option<String>| -> Result<f64, crate::files::FileError> {
                let Some(t) = t else { return Ok(0.0) };
                let (si, unit) = units::parse_quantity(t).map_err(|e| at(f, e.to_string()))?;
                if unit.dimension != dim {
                    return Err(at(
                        f,
                        format!("expected a {dim} quantity for channel '{}'", s.channel),
                    ));
                }
                Ok(si - unit.to_si(0.0))
            };
            let noise = q("noise", &s.noise)?;
            let bias = q("bias", &s.bias)?;
            if !(noise.is_finite() && noise >= 0.0) {
                return Err(at("noise", "expected a non-negative 1σ noise".into()));
            }
            if !bias.is_finite() {
                return Err(at("bias", "expected a finite bias".into()));
            }
            sensors.push(Sensor {
                channel: s.channel.clone(),
                noise_sigma_si: noise,
                bias_si: bias,
            });
        }
        Ok(SensorModel {
            seed: file.seed,
            sensors,
        })
    }

    /// The noise stream of a channel (none: the channel is recorded exactly).
    pub fn stream(&self, channel: &str) -> Option<SensorStream> {
        let s = self.sensors.iter().find(|s| s.channel == channel)?;
        // FNV-1a of the name: a stream per channel, independent of the others
        let mut h: u64 = 0xcbf2_9ce4_8422_2325;
        for b in channel.bytes() {
            h = (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
        Some(SensorStream {
            rng: StdRng::seed_from_u64(self.seed ^ h),
            noise: (s.noise_sigma_si > 0.0)
                .then(|| Normal::new(0.0, s.noise_sigma_si).ok())
                .flatten(),
            bias_si: s.bias_si,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn noise_has_its_sigma_and_the_bias_its_offset() {
        let m = SensorModel {
            seed: 7,
            sensors: vec![Sensor {
                channel: "cas".into(),
                noise_sigma_si: 0.5,
                bias_si: 2.0,
            }],
        };
        let mut s = m.stream("cas").unwrap();
        let n = 20_000;
        let x: Vec<f64> = (0..n).map(|_| s.measure(100.0) - 100.0).collect();
        let mean = x.iter().sum::<f64>() / n as f64;
        let sd = (x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        // standard errors: mean 0.5/√n = 0.0035, sd 0.5/√(2n) = 0.0025; 4σ bounds
        assert!((mean - 2.0).abs() < 0.014, "{mean}");
        assert!((sd - 0.5).abs() < 0.01, "{sd}");
        // reproducible, and independent of other channels
        let again: Vec<f64> = {
            let mut s = m.stream("cas").unwrap();
            (0..5).map(|_| s.measure(100.0) - 100.0).collect()
        };
        assert_eq!(&x[..5], &again[..]);
        assert!(m.stream("theta").is_none());
    }
}
