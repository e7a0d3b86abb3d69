//! One robot of a stress run: a task that owns its link, answers every Measures and timestamps
//! each receive and send into buffers preallocated for the whole run.

use std::collections::VecDeque;
use std::net::SocketAddr;
use std::time::Instant;

use tokio::sync::mpsc::UnboundedSender;
use tokio_util::sync::CancellationToken;

use super::{AgentKind, RobotRecord, Sample, StressConfig};
use crate::agent::{Agent, AgentConfig};
use crate::link::{Link, LinkError, LinkStats};
use crate::protocol::{Actions, Measures, Parameters, SimMessage};
use crate::sensors::{Freshness, SensorCache};

/// An answer held back by the reply delay.
struct PendingAnswer {
    due: Instant,
    /// Index of the sample it answers, if that Measures was recorded.
    sample: Option<usize>,
    actions: Actions,
}

/// What answers the Measures: fixed Actions, or the real agent.
enum Answerer {
    Trivial(Actions),
    Full(Box<FullAgent>),
}

/// The real agent with its sensor cache and its last decision.
struct FullAgent {
    agent: Agent,
    cache: SensorCache,
    last: Actions,
}

impl Answerer {
    fn new(kind: AgentKind, config: AgentConfig, params: &Parameters) -> Answerer {
        match kind {
            AgentKind::Trivial => Answerer::Trivial(zero_motors()),
            AgentKind::Full => Answerer::Full(Box::new(FullAgent {
                agent: Agent::new(config, params),
                cache: SensorCache::new(),
                last: zero_motors(),
            })),
        }
    }

    fn answer(&mut self, measures: &Measures) -> Actions {
        match self {
            Answerer::Trivial(fixed) => fixed.clone(),
            Answerer::Full(full) => {
                let freshness = full.cache.update(measures);
                // Every Measures gets an answer, so that answers and Measures pair one to one.
                if freshness != Freshness::Stale {
                    full.last = full.agent.decide(&full.cache, freshness);
                }
                full.last.clone()
            }
        }
    }
}

/// Both motors at 0.
fn zero_motors() -> Actions {
    Actions {
        left_motor: Some(0.0),
        right_motor: Some(0.0),
        ..Actions::default()
    }
}

/// One robot to field: its position, name and the run's settings.
pub(super) struct RobotTask {
    pub(super) pos: u32,
    pub(super) name: String,
    pub(super) config: StressConfig,
    pub(super) stop: CancellationToken,
    /// Told whether the registration succeeded, once it is over.
    pub(super) registered: UnboundedSender<bool>,
}

impl RobotTask {
    /// Registers, then answers and records until enough cycles, SimTime, a full buffer, an
    /// error or the stop token.
    pub(super) async fn run(self, simulator: SocketAddr) -> RobotRecord {
        let capacity = (self.config.cycles as usize)
            .saturating_mul(2)
            .saturating_add(16);
        let mut record = RobotRecord {
            pos: self.pos,
            name: self.name.clone(),
            samples: Vec::with_capacity(capacity),
            actions_sent: 0,
            cycle_time_ms: None,
            link: LinkStats::default(),
            error: None,
        };
        let agent_config = AgentConfig {
            seed: self.config.seed.wrapping_add(u64::from(self.pos)),
            id: Some(self.pos),
            ..AgentConfig::default()
        };
        let link = match self.register(simulator, &agent_config).await {
            Ok(link) => link,
            Err(e) => {
                record.error = Some(e.to_string());
                return record;
            }
        };
        let params = link.parameters().clone();
        record.cycle_time_ms = Some(params.cycle_time);
        let mut session = Session {
            answerer: Answerer::new(self.config.agent, agent_config, &params),
            link,
            record,
            params,
            config: &self.config,
            pending: VecDeque::with_capacity(capacity.min(4096)),
            capacity,
            first_time: None,
            done: false,
        };
        session.serve(&self.stop).await;
        session.record.link = session.link.stats();
        session.record
    }

    /// The link, unless the registration failed or the stop token came first; the outcome is
    /// reported on `registered` either way.
    async fn register(
        &self,
        simulator: SocketAddr,
        agent_config: &AgentConfig,
    ) -> Result<Link, LinkError> {
        let registration = agent_config.registration(self.name.clone(), self.pos);
        let registering = tokio::select! {
            r = Link::register(simulator, &registration, &self.config.link) => r,
            _ = self.stop.cancelled() => Err(LinkError::Unexpected("cancelled before registration")),
        };
        let _ = self.registered.send(registering.is_ok());
        registering
    }
}

/// What wakes a robot up.
enum Event {
    Received(Result<SimMessage, LinkError>, Instant),
    /// The first held-back answer is due.
    Due,
    Stop,
}

/// A registered robot's run: its link, its record so far and the answers held back.
struct Session<'a> {
    link: Link,
    record: RobotRecord,
    params: Parameters,
    config: &'a StressConfig,
    answerer: Answerer,
    pending: VecDeque<PendingAnswer>,
    /// Samples the record has room for.
    capacity: usize,
    /// The first Time recorded (Times before 1 are not).
    first_time: Option<u32>,
    done: bool,
}

impl Session<'_> {
    /// Handles events until done; an error of the link ends the run and is recorded. The last
    /// answers of a delayed run are dropped, not waited for.
    async fn serve(&mut self, stop: &CancellationToken) {
        // Waited on across events: a wait made afresh every time takes the token's lock twice.
        let stopped = stop.cancelled();
        tokio::pin!(stopped);
        while !self.done {
            let next_due = self.pending.front().map(|p| p.due);
            let event = tokio::select! {
                biased;
                () = &mut stopped => Event::Stop,
                r = self.link.recv(self.config.silence), if !self.done => {
                    let at = Instant::now();
                    Event::Received(r, at)
                }
                _ = tokio::time::sleep_until(tokio::time::Instant::from_std(next_due.unwrap_or_else(Instant::now))), if next_due.is_some() => Event::Due,
            };
            let handled = match event {
                Event::Stop => break,
                Event::Due => self.send_due().await,
                Event::Received(Ok(SimMessage::Measures(measures)), received) => {
                    self.on_measures(&measures, received).await
                }
                Event::Received(Ok(_), _) => Ok(()),
                Event::Received(Err(LinkError::BadDatagram(_)), _) => Ok(()),
                Event::Received(Err(e), _) => Err(e),
            };
            if let Err(e) = handled {
                self.record.error = Some(e.to_string());
                break;
            }
        }
    }

    /// Sends the first held-back answer.
    async fn send_due(&mut self) -> Result<(), LinkError> {
        match self.pending.pop_front() {
            Some(answer) => self.send(&answer.actions, answer.sample).await,
            None => Ok(()),
        }
    }

    /// Records the Measures, then answers it now or holds the answer back for the reply delay.
    async fn on_measures(
        &mut self,
        measures: &Measures,
        received: Instant,
    ) -> Result<(), LinkError> {
        let sample = self.record_sample(measures.time, received);
        let actions = self.answerer.answer(measures);
        let delay = self.config.reply_delay;
        if delay.is_zero() {
            self.send(&actions, sample).await?;
        } else if !self.done {
            self.pending.push_back(PendingAnswer {
                due: received + delay,
                sample,
                actions,
            });
        }
        Ok(())
    }

    /// The index of the sample of Time `time`, if recorded (from the first Time ≥ 1, while there
    /// is room); marks the run done once enough cycles, SimTime or a full record is reached.
    fn record_sample(&mut self, time: u32, received: Instant) -> Option<usize> {
        if self.first_time.is_none() && time < 1 {
            return None;
        }
        let first = *self.first_time.get_or_insert(time);
        let samples = &mut self.record.samples;
        let mut sample = None;
        if samples.len() < self.capacity {
            sample = Some(samples.len());
            samples.push(Sample {
                time,
                received,
                sent: None,
            });
        }
        let enough = time >= first.saturating_add(self.config.cycles.saturating_sub(1));
        let frozen = self.params.sim_time > 0 && time >= self.params.sim_time;
        self.done = enough || frozen || samples.len() >= self.capacity;
        sample
    }

    /// Sends `actions`, counts it and timestamps the sample it answers.
    async fn send(&mut self, actions: &Actions, sample: Option<usize>) -> Result<(), LinkError> {
        self.link.send_actions(actions).await?;
        let sent = Instant::now();
        self.record.actions_sent += 1;
        if let Some(s) = sample.and_then(|i| self.record.samples.get_mut(i)) {
            s.sent = Some(sent);
        }
        Ok(())
    }
}
