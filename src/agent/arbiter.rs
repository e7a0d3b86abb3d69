//! The subsumption arbiter: each cycle the first behaviour in priority order that wants control
//! acts; it records who acted and how many cycles each behaviour acted.

use super::memory::Memory;
use super::motion::Command;
use super::percept::Percept;

/// A behaviour of the library. Add one by writing a file in `behaviours/` that implements this.
pub trait Behaviour: Send {
    /// The name used in `--behaviours` lists and reports.
    fn name(&self) -> &'static str;
    /// Whether it wants to act this cycle. Asked only while no higher-priority behaviour took
    /// control this cycle.
    fn wants_control(&mut self, p: &Percept, m: &Memory) -> bool;
    /// Its command for this cycle (called right after it won arbitration).
    fn command(&mut self, p: &Percept, m: &mut Memory) -> Command;
}

/// Priority-ordered behaviours with per-behaviour counters.
pub struct Arbiter {
    behaviours: Vec<Box<dyn Behaviour>>,
    counts: Vec<u64>,
    active: Option<usize>,
}

impl Arbiter {
    /// Highest priority first.
    pub fn new(behaviours: Vec<Box<dyn Behaviour>>) -> Arbiter {
        let counts = vec![0; behaviours.len()];
        Arbiter {
            behaviours,
            counts,
            active: None,
        }
    }

    /// Run one cycle of arbitration. With nobody wanting control the robot idles.
    pub fn step(&mut self, p: &Percept, m: &mut Memory) -> Command {
        self.active = None;
        for (i, behaviour) in self.behaviours.iter_mut().enumerate() {
            if behaviour.wants_control(p, m) {
                self.active = Some(i);
                if let Some(count) = self.counts.get_mut(i) {
                    *count += 1;
                }
                let command = behaviour.command(p, m);
                m.last_behaviour = Some(behaviour.name());
                return command;
            }
        }
        m.last_behaviour = None;
        Command::idle()
    }

    /// Who acted in the latest step.
    pub fn active(&self) -> Option<&'static str> {
        self.active
            .and_then(|i| self.behaviours.get(i))
            .map(|b| b.name())
    }

    /// Cycles each behaviour acted, in priority order.
    pub fn counts(&self) -> Vec<(&'static str, u64)> {
        self.behaviours
            .iter()
            .zip(&self.counts)
            .map(|(b, c)| (b.name(), *c))
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::protocol::Parameters;
    use crate::sensors::SensorCache;

    use super::super::tuning::Tuning;

    /// Wants control on the cycles listed.
    struct Scripted {
        name: &'static str,
        on: Vec<u32>,
        asked: u32,
    }

    impl Behaviour for Scripted {
        fn name(&self) -> &'static str {
            self.name
        }
        fn wants_control(&mut self, _p: &Percept, m: &Memory) -> bool {
            self.asked += 1;
            self.on.contains(&m.cycle)
        }
        fn command(&mut self, _p: &Percept, _m: &mut Memory) -> Command {
            Command::forward(if self.name == "high" { 0.1 } else { 0.05 })
        }
    }

    #[test]
    fn first_willing_behaviour_acts_and_is_counted() {
        let mut arbiter = Arbiter::new(vec![
            Box::new(Scripted {
                name: "high",
                on: vec![1, 3],
                asked: 0,
            }),
            Box::new(Scripted {
                name: "low",
                on: vec![1, 2, 3],
                asked: 0,
            }),
        ]);
        let cache = SensorCache::new();
        let params = Parameters::default();
        let p = Percept::from_cache(&cache, &params, &Tuning::default(), [0.0; 4], 0);
        let mut m = Memory::new(Tuning::default(), params.clone());
        let mut drives = Vec::new();
        for cycle in 1..=4 {
            m.cycle = cycle;
            drives.push(arbiter.step(&p, &mut m).wheel_inputs(0.0, 0.0).0);
            drives.push(f64::from(arbiter.active().map_or(0, |n| n.len() as u32)));
        }
        assert_eq!(drives, vec![0.1, 4.0, 0.05, 3.0, 0.1, 4.0, 0.0, 0.0]);
        assert_eq!(arbiter.counts(), vec![("high", 2), ("low", 1)]);
        assert_eq!(m.last_behaviour, None);
    }
}
