//! Wander: always wants control. Drives straight on about a quarter of the cycles and turns on
//! the others; the turn side is drawn at start and flips with a small probability each cycle.
//! Deterministic from the seed (ChaCha8).

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use crate::agent::arbiter::Behaviour;
use crate::agent::memory::{Memory, Side};
use crate::agent::motion::Command;
use crate::agent::percept::Percept;

#[derive(Debug)]
pub struct Wander {
    rng: ChaCha8Rng,
    side: Side,
}

impl Wander {
    pub fn new(seed: u64) -> Wander {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let side = if rng.random_bool(0.5) {
            Side::Left
        } else {
            Side::Right
        };
        Wander { rng, side }
    }
}

impl Behaviour for Wander {
    fn name(&self) -> &'static str {
        "wander"
    }

    fn wants_control(&mut self, _p: &Percept, _m: &Memory) -> bool {
        true
    }

    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command {
        let t = &m.tuning;
        let straight = self.rng.random::<f64>() < t.wander.straight_fraction;
        if self.rng.random::<f64>() < t.wander.flip_probability {
            self.side = self.side.flipped();
        }
        let speed = if p.front() < 2.0 * t.follow_wall.engage_distance {
            t.speed.careful
        } else {
            t.speed.cruise
        };
        if straight {
            Command::forward(speed)
        } else {
            Command::arc(speed, self.side.sign() * t.wander.turn_rate)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::agent::behaviours::testkit::{Scene, wheels};

    fn run(seed: u64, cycles: usize) -> (Vec<(f64, f64)>, usize) {
        let scene = Scene::new(1).build();
        let mut m = scene.memory();
        let mut w = Wander::new(seed);
        let mut flips = 0;
        let mut out = Vec::new();
        for _ in 0..cycles {
            let before = w.side;
            assert!(w.wants_control(&scene.percept(), &m));
            out.push(wheels(&w.command(&scene.percept(), &mut m)));
            flips += usize::from(w.side != before);
        }
        (out, flips)
    }

    #[test]
    fn straight_a_quarter_of_the_time_and_rare_flips() {
        let (out, flips) = run(7, 4000);
        let straight = out.iter().filter(|(l, r)| l == r).count();
        let fraction = straight as f64 / out.len() as f64;
        assert!(
            (0.22..0.28).contains(&fraction),
            "straight fraction {fraction}"
        );
        assert!((150..250).contains(&flips), "flips {flips}");
        let rate = crate::agent::Tuning::default().wander.turn_rate;
        assert!(
            out.iter()
                .all(|(l, r)| l == r || ((r - l).abs() - rate).abs() < 1e-12)
        );
    }

    #[test]
    fn same_seed_same_walk() {
        assert_eq!(run(3, 200), run(3, 200));
        assert_ne!(run(3, 200).0, run(4, 200).0);
    }
}
