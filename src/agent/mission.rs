//! What the robot knows of its mission (spec §7.1): which targets exist, which it has visited,
//! where it saw them, and whether a home area may still lie unseen around the start grid.
//!
//! The robot is not told how many targets a lab has. Targets 0..B−1 sit at the B beacons of the
//! Reply (`NBeacons`); a lab may have more, without a beacon: in the 2011–2014 labs a *home area*
//! centred on grid position 1. So the count is a lower bound raised by what the robot learns: the
//! indices the ground sensor shows, a team-mate's word (`Word::Start`, see [`crate::agent::words`]),
//! and the Score sensor's VisitedMask (its length is the exact count) when the parameters switch
//! it on. ReturningLed while a target is unvisited ends the run, so the return waits until the
//! home area is settled: seen, or ruled out by robot 1 (whose start it would be centred on) or by
//! the robot's own search round its start (see `behaviours::plan`, `agent::sweep`).

use super::pose::Pose;

/// Home areas are centred on this grid position (spec §7.1).
pub const HOME_POSITION: u32 = 1;

/// What is known of a home area (a target without a beacon).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Home {
    /// Nothing yet: there may be one.
    Unknown,
    /// There is none (robot 1 starts on no target, or the search round the start found none).
    Absent,
    /// Target k is one.
    Present(usize),
}

/// Where the ground sensor showed a target: the mean of the poses it showed it at.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Place {
    sum_x: f64,
    sum_y: f64,
    readings: u32,
}

impl Place {
    fn centre(&self) -> (f64, f64) {
        let n = f64::from(self.readings.max(1));
        (self.sum_x / n, self.sum_y / n)
    }
}

/// Targets beyond this index are ignored (a garbled ground reading must not grow the lists).
const MAX_TARGETS: usize = 64;

/// The mission's state.
#[derive(Debug, Clone, PartialEq)]
pub struct Mission {
    beacons: usize,
    /// Targets known to exist: 0..known.
    known: usize,
    /// The exact count, from the Score sensor.
    exact: Option<usize>,
    /// Per target: the cycle its visit was confirmed.
    visits: Vec<Option<u32>>,
    places: Vec<Option<Place>>,
    home: Home,
}

impl Mission {
    /// A mission in a lab with `beacons` beacons (at least one target is assumed).
    pub fn new(beacons: usize) -> Mission {
        let beacons = beacons.clamp(1, MAX_TARGETS);
        Mission {
            beacons,
            known: beacons,
            exact: None,
            visits: vec![None; beacons],
            places: vec![None; beacons],
            home: Home::Unknown,
        }
    }

    fn grow(&mut self, count: usize) {
        let count = count.min(MAX_TARGETS);
        if count > self.known {
            self.known = count;
        }
        if self.visits.len() < self.known {
            self.visits.resize(self.known, None);
            self.places.resize(self.known, None);
        }
    }

    pub fn beacons(&self) -> usize {
        self.beacons
    }

    pub fn home(&self) -> Home {
        self.home
    }

    /// The ground sensor showed target `k` with the robot at `pose`.
    pub fn saw(&mut self, k: usize, pose: Pose) {
        if k >= MAX_TARGETS {
            return;
        }
        self.grow(k + 1);
        if let Some(slot) = self.places.get_mut(k) {
            let place = slot.get_or_insert(Place {
                sum_x: 0.0,
                sum_y: 0.0,
                readings: 0,
            });
            place.sum_x += pose.x;
            place.sum_y += pose.y;
            place.readings += 1;
        }
        if k >= self.beacons {
            self.home = Home::Present(k);
        }
    }

    /// The simulator has scored the visit of target `k` (seen in the LED echo and the ground
    /// reading of one step, or in the Score sensor).
    pub fn visited(&mut self, k: usize, cycle: u32) {
        if k >= MAX_TARGETS {
            return;
        }
        self.grow(k + 1);
        if let Some(slot) = self.visits.get_mut(k) {
            slot.get_or_insert(cycle);
        }
    }

    pub fn is_visited(&self, k: usize) -> bool {
        self.visits.get(k).is_some_and(Option::is_some)
    }

    /// The cycle target `k`'s visit was confirmed.
    pub fn visit_cycle(&self, k: usize) -> Option<u32> {
        self.visits.get(k).copied().flatten()
    }

    /// The Score sensor's VisitedMask (one `0`/`1` per target, target 0 first): the exact count
    /// and the visits.
    pub fn score_mask(&mut self, mask: &str, cycle: u32) {
        if mask.is_empty()
            || mask.len() > MAX_TARGETS
            || !mask.bytes().all(|b| b == b'0' || b == b'1')
        {
            return;
        }
        self.exact = Some(mask.len());
        self.grow(mask.len());
        for (k, b) in mask.bytes().enumerate() {
            if b == b'1' {
                self.visited(k, cycle);
            }
        }
        if mask.len() <= self.beacons && self.home == Home::Unknown {
            self.home = Home::Absent;
        } else if mask.len() > self.beacons && !matches!(self.home, Home::Present(_)) {
            self.home = Home::Present(self.beacons);
        }
    }

    /// Robot `from` said its start lies on `target` (or on none).
    pub fn heard_start(&mut self, from: u32, target: Option<usize>) {
        match target {
            Some(k) if k < MAX_TARGETS => {
                self.grow(k + 1);
                if k >= self.beacons {
                    self.home = Home::Present(k);
                }
            }
            None if from == HOME_POSITION && self.home == Home::Unknown => {
                self.home = Home::Absent;
            }
            _ => {}
        }
    }

    /// The robot's own search round its start ended without a target.
    pub fn searched_home_in_vain(&mut self) {
        if self.home == Home::Unknown {
            self.home = Home::Absent;
        }
    }

    /// Every target there is, as far as the robot can tell, is visited: ReturningLed is safe.
    pub fn all_visited(&self) -> bool {
        let count = self.exact.unwrap_or(self.known);
        let settled = self.exact.is_some() || self.home != Home::Unknown;
        settled && (0..count).all(|k| self.is_visited(k))
    }

    /// Where an unvisited target without a beacon was seen (the nearest to `from`).
    pub fn unvisited_place(&self, from: (f64, f64)) -> Option<(f64, f64)> {
        self.places_where(from, |k| !self.is_visited(k) && k >= self.beacons)
    }

    /// The nearest place any target was seen at.
    pub fn nearest_place(&self, from: (f64, f64)) -> Option<(f64, f64)> {
        self.places_where(from, |_| true)
    }

    fn places_where(&self, from: (f64, f64), keep: impl Fn(usize) -> bool) -> Option<(f64, f64)> {
        self.places
            .iter()
            .enumerate()
            .filter(|&(k, _)| keep(k))
            .filter_map(|(_, p)| p.map(|p| p.centre()))
            .min_by(|a, b| {
                let d = |p: &(f64, f64)| (p.0 - from.0).hypot(p.1 - from.1);
                d(a).total_cmp(&d(b))
            })
    }

    /// A home area exists, unvisited, and nobody has seen where.
    pub fn home_unplaced(&self) -> bool {
        matches!(self.home, Home::Present(k) if !self.is_visited(k) && self.places.get(k).is_none_or(Option::is_none))
    }

    /// One character per known target, target 0 first: `1` visited, `0` not.
    pub fn mask(&self) -> String {
        (0..self.known)
            .map(|k| if self.is_visited(k) { '1' } else { '0' })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn at(x: f64, y: f64) -> Pose {
        Pose { x, y, heading: 0.0 }
    }

    #[test]
    fn one_beacon_lab_needs_the_home_area_settled_before_returning() {
        let mut m = Mission::new(1);
        m.visited(0, 400);
        assert!(!m.all_visited(), "a home area may still be unseen");
        m.searched_home_in_vain();
        assert!(m.all_visited());
        assert_eq!(m.mask(), "1");
    }

    #[test]
    fn a_target_without_beacon_is_a_home_area_and_must_be_visited() {
        let mut m = Mission::new(1);
        m.saw(1, at(0.2, 0.0));
        m.saw(1, at(0.4, 0.2));
        assert_eq!(m.home(), Home::Present(1));
        assert_eq!(m.known, 2);
        m.visited(0, 500);
        assert!(!m.all_visited());
        let (x, y) = m.unvisited_place((9.0, 9.0)).expect("seen");
        assert!(
            (x - 0.3).abs() < 1e-12 && (y - 0.1).abs() < 1e-12,
            "the mean: ({x}, {y})"
        );
        m.visited(1, 700);
        assert!(m.all_visited());
        assert_eq!(m.mask(), "11");
        assert_eq!(m.unvisited_place((0.0, 0.0)), None);
    }

    #[test]
    fn robot_one_rules_a_home_area_in_or_out_others_only_in() {
        let mut m = Mission::new(1);
        m.heard_start(3, None);
        assert_eq!(
            m.home(),
            Home::Unknown,
            "only robot 1's start says there is none"
        );
        m.heard_start(HOME_POSITION, None);
        assert_eq!(m.home(), Home::Absent);
        let mut m = Mission::new(1);
        m.heard_start(4, Some(1));
        assert_eq!(m.home(), Home::Present(1));
        assert!(m.home_unplaced());
        // A start on a beacon's target says nothing of a home area.
        let mut m = Mission::new(2);
        m.heard_start(HOME_POSITION, Some(1));
        assert_eq!(m.home(), Home::Unknown);
    }

    #[test]
    fn the_score_mask_gives_the_exact_count() {
        let mut m = Mission::new(1);
        m.score_mask("10", 33);
        assert_eq!((m.known, m.home()), (2, Home::Present(1)));
        assert_eq!(m.visit_cycle(0), Some(33));
        assert!(!m.all_visited());
        let mut m = Mission::new(1);
        m.score_mask("1", 40);
        assert!(m.all_visited());
        // Garbage changes nothing.
        let mut m = Mission::new(1);
        m.score_mask("1x", 40);
        m.score_mask("", 40);
        assert_eq!((m.known, m.home()), (1, Home::Unknown));
    }

    #[test]
    fn every_beacon_visited_in_any_order_and_no_home_area_is_all_visited() {
        let mut m = Mission::new(3);
        m.visited(0, 1);
        m.visited(2, 2);
        m.visited(1, 3);
        assert!(!m.all_visited(), "a home area may still be unseen");
        m.heard_start(HOME_POSITION, None);
        assert!(m.all_visited());
    }

    #[test]
    fn out_of_range_target_indices_are_dropped() {
        let mut m = Mission::new(1);
        m.saw(1000, at(0.0, 0.0));
        m.visited(1000, 5);
        assert_eq!(m.known, 1, "out-of-range indices are dropped");
    }
}
