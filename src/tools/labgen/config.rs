//! The generator's knobs, their defaults and checks, and the kind drawn for each lab.

use std::ops::RangeInclusive;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::{HOME_START_MAX, KIND_STREAM, LabGenError, MAX_SIDE, MIN_CORRIDOR, ROBOT_RADIUS};

/// The knobs of the generator, in one place.
#[derive(Debug, Clone, PartialEq)]
pub struct LabGenConfig {
    /// Lab width (x extent).
    pub width: f64,
    /// Lab height (y extent).
    pub height: f64,
    /// Side of the square maze cells, drawn per lab (on multiples of
    /// [`SIZE_STEP`](super::SIZE_STEP)).
    pub cell_size: RangeInclusive<f64>,
    /// Wall thickness, drawn per lab (on multiples of [`SIZE_STEP`](super::SIZE_STEP)).
    pub wall_thickness: RangeInclusive<f64>,
    /// Fraction of the internal walls left by the spanning tree that is then removed.
    pub removed_wall_fraction: f64,
    /// Probability that a lab's walls are [`HIGH_WALL_HEIGHT`](super::HIGH_WALL_HEIGHT) (else
    /// [`LOW_WALL_HEIGHT`](super::LOW_WALL_HEIGHT)).
    pub high_wall_probability: f64,
    /// Target radii to draw from, uniformly (the target disc stays inside the lab).
    pub target_radii: Vec<f64>,
    /// Number of start positions (fewer if the maze has too few cells).
    pub starts: usize,
    /// Beacon targets per lab, drawn uniformly per lab: target k is centred on beacon k.
    pub beacon_targets: RangeInclusive<usize>,
    /// Probability that a lab has a home area: one more target, after the beacon targets, with
    /// no beacon, centred on start position 1.
    pub home_area_probability: f64,
    /// Home-area radii to draw from, uniformly (the disc stays inside the lab).
    pub home_radii: Vec<f64>,
}

impl LabGenConfig {
    /// Whether every lab is of the default kind (one beacon target, no home area). The notes of
    /// such labs carry no kind keys, so a default set's INDEX.tsv is what it always was.
    pub fn default_kind(&self) -> bool {
        self.beacon_targets == (1..=1) && self.home_area_probability == 0.0
    }
}

impl Default for LabGenConfig {
    /// The competition size 28 × 14, cells 2.0..=3.0, walls 0.2..=0.5 thick, 30 % of the
    /// tree's remaining walls removed, high walls in half the labs, target radius 1.0, 1.5 or 2.0,
    /// 5 starts, one beacon target and no home area (radius 2.0 or 2.5 when enabled).
    fn default() -> Self {
        LabGenConfig {
            width: 28.0,
            height: 14.0,
            cell_size: 2.0..=3.0,
            wall_thickness: 0.2..=0.5,
            removed_wall_fraction: 0.3,
            high_wall_probability: 0.5,
            target_radii: vec![1.0, 1.5, 2.0],
            starts: 5,
            beacon_targets: 1..=1,
            home_area_probability: 0.0,
            home_radii: vec![2.0, 2.5],
        }
    }
}

/// Checks every knob: sizes, ranges, probabilities, radii, counts.
pub(super) fn validate(config: &LabGenConfig) -> Result<(), LabGenError> {
    let bad = |what: String| Err(LabGenError::InvalidConfig(what));
    let side_ok = |v: f64| v.is_finite() && v > 0.0 && v <= MAX_SIDE;
    if !side_ok(config.width) || !side_ok(config.height) {
        return bad(format!(
            "lab size {} x {} (each side in (0, {MAX_SIDE}])",
            config.width, config.height
        ));
    }
    for (name, range) in [
        ("cell size", &config.cell_size),
        ("wall thickness", &config.wall_thickness),
    ] {
        let (lo, hi) = (*range.start(), *range.end());
        if !(lo.is_finite() && hi.is_finite() && lo > 0.0 && lo <= hi) {
            return bad(format!("{name} range {lo}..={hi}"));
        }
    }
    let corridor = config.cell_size.start() - config.wall_thickness.end();
    if corridor < MIN_CORRIDOR {
        return bad(format!(
            "narrowest corridor {corridor} (smallest cell minus thickest wall) below {MIN_CORRIDOR}"
        ));
    }
    for (name, p) in [
        ("removed wall fraction", config.removed_wall_fraction),
        ("high wall probability", config.high_wall_probability),
    ] {
        if !(0.0..=1.0).contains(&p) {
            return bad(format!("{name} {p} (must be in 0..=1)"));
        }
    }
    if config.target_radii.is_empty()
        || config
            .target_radii
            .iter()
            .any(|r| !r.is_finite() || *r <= 0.5)
    {
        return bad(format!(
            "target radii {:?} (at least one, each above the robot's radius 0.5)",
            config.target_radii
        ));
    }
    if config.starts == 0 {
        return bad("0 start positions".into());
    }
    let beacons = &config.beacon_targets;
    if *beacons.start() == 0 || beacons.start() > beacons.end() {
        return bad(format!(
            "beacon targets {}..={} (at least 1 per lab, the range not empty)",
            beacons.start(),
            beacons.end()
        ));
    }
    if !(0.0..=1.0).contains(&config.home_area_probability) {
        return bad(format!(
            "home area probability {} (must be in 0..=1)",
            config.home_area_probability
        ));
    }
    let home_room = HOME_START_MAX - 1.0;
    if config.home_radii.is_empty()
        || config
            .home_radii
            .iter()
            .any(|r| !r.is_finite() || *r <= ROBOT_RADIUS || *r > home_room)
    {
        return bad(format!(
            "home radii {:?} (at least one, each above the robot's radius 0.5 and at most \
             {home_room}, leaving room for the other starts)",
            config.home_radii
        ));
    }
    Ok(())
}

/// A beacon-target count from the command line: `N`, or `A..B` (also `A..=B`), both ends
/// included.
pub fn parse_beacon_targets(text: &str) -> Result<RangeInclusive<usize>, LabGenError> {
    let bad = || {
        LabGenError::InvalidConfig(format!(
            "beacon targets {text:?} (expected N or A..B, e.g. 2 or 1..3)"
        ))
    };
    let number = |s: &str| s.trim().parse::<usize>().map_err(|_| bad());
    let range = match text.split_once("..") {
        Some((lo, hi)) => number(lo)?..=number(hi.strip_prefix('=').unwrap_or(hi))?,
        None => {
            let n = number(text)?;
            n..=n
        }
    };
    if *range.start() == 0 || range.start() > range.end() {
        return Err(LabGenError::InvalidConfig(format!(
            "beacon targets {text:?} (at least 1 per lab, the range not empty)"
        )));
    }
    Ok(range)
}

/// The kind drawn for lab `seed`: its number of beacon targets and, with a home area, the radius
/// drawn for it. A stream of its own, so the lab's other draws do not depend on the kind options.
pub(super) fn draw_kind(seed: u64, config: &LabGenConfig) -> (usize, Option<f64>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(KIND_STREAM);
    let beacons = rng.random_range(config.beacon_targets.clone());
    let home = rng.random_bool(config.home_area_probability);
    let radius = config
        .home_radii
        .get(rng.random_range(0..config.home_radii.len().max(1)))
        .copied();
    (beacons, radius.filter(|_| home))
}
