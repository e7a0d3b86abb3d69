//! The simulator's seeded random sources (ChaCha8): Gaussian noise, uniform draws and Bernoulli
//! flips. A zero standard deviation draws nothing, so noise-free runs do not consume the stream
//! for that sensor. A source is one ChaCha8 stream of a seed: [`SimRng::stream`] gives each
//! robot streams of its own, independent of the other robots.

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::StandardNormal;

#[derive(Debug, Clone)]
pub struct SimRng {
    rng: ChaCha8Rng,
}

impl SimRng {
    pub fn new(seed: u64) -> SimRng {
        SimRng {
            rng: ChaCha8Rng::seed_from_u64(seed),
        }
    }

    /// Stream `stream` of the ChaCha8 generator of `seed` (stream 0 is [`SimRng::new`]'s).
    pub fn stream(seed: u64, stream: u64) -> SimRng {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(stream);
        SimRng { rng }
    }

    /// N(0, std); exactly 0 (and no draw) when `std` is 0 or not finite.
    pub fn gaussian(&mut self, std: f64) -> f64 {
        if std == 0.0 || !std.is_finite() {
            return 0.0;
        }
        let z: f64 = self.rng.sample(StandardNormal);
        z * std
    }

    /// Uniform in [min, max).
    pub fn uniform(&mut self, min: f64, max: f64) -> f64 {
        let u: f64 = self.rng.random();
        min + u * (max - min)
    }

    /// True with probability `p`; no draw when `p` ≥ 1 (always true) or ≤ 0 (always false).
    pub fn keep(&mut self, p: f64) -> bool {
        if p >= 1.0 {
            return true;
        }
        if p <= 0.0 || p.is_nan() {
            return false;
        }
        self.uniform(0.0, 1.0) < p
    }
}
