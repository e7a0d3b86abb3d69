//! `ciberrato variants` on the real competition labs: every variant is the original lab mirrored
//! as its index says, its starts are where a robot fits, away from the target, connected to it
//! and far along the way from it (checked here on a finer grid than the tool's), the set is
//! reproducible from its seed, and `eval` takes its index.

use std::collections::VecDeque;
use std::path::PathBuf;

use ciberrato::agent::default_behaviours;
use ciberrato::protocol::Lab;
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::tools::eval::{EvalConfig, eval_parameters, load_cases, run_eval};
use ciberrato::tools::variants::{Mirror, VariantConfig, mirror_lab, write_variants};

use crate::support::fixtures::fixtures_dir;
use crate::support::scratch::{self, dir_files};

fn temp_dir(tag: &str) -> PathBuf {
    scratch::temp_dir(&format!("variants-{tag}"))
}

fn labs_index() -> PathBuf {
    fixtures_dir().join("labs").join("INDEX.tsv")
}

/// How far (steps of 0.2) a disc of radius 0.5 rolls from within `reach` of `from`, by point
/// (`None`: it never gets there), and the farthest it gets.
fn rolling_distance(lab: &Lab, from: Point, reach: f64) -> (impl Fn(Point) -> Option<u32>, u32) {
    let geometry = WorldGeometry::from_lab(lab);
    let step = 0.2;
    let (cols, rows) = (
        (lab.width / step) as i64 + 1,
        (lab.height / step) as i64 + 1,
    );
    let centre = |i: i64, j: i64| Point::new(i as f64 * step, j as f64 * step);
    let fits = |p: Point| {
        geometry.distance_to_solid(p) >= 0.5
            && !geometry
                .solid_walls()
                .any(|w| !w.is_border && w.contains(p))
    };
    let mut steps: Vec<Option<u32>> = vec![None; (cols * rows) as usize];
    let mut queue = VecDeque::new();
    for j in 0..rows {
        for i in 0..cols {
            if centre(i, j).dist(from) <= reach && fits(centre(i, j)) {
                steps[(j * cols + i) as usize] = Some(0);
                queue.push_back((i, j));
            }
        }
    }
    let mut farthest = 0;
    while let Some((i, j)) = queue.pop_front() {
        let here = steps[(j * cols + i) as usize].unwrap_or(0);
        farthest = farthest.max(here);
        for (ni, nj) in [(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)] {
            if ni < 0 || nj < 0 || ni >= cols || nj >= rows {
                continue;
            }
            let k = (nj * cols + ni) as usize;
            if steps[k].is_none() && fits(centre(ni, nj)) {
                steps[k] = Some(here + 1);
                queue.push_back((ni, nj));
            }
        }
    }
    let at = move |p: Point| {
        let (i, j) = ((p.x / step).round() as i64, (p.y / step).round() as i64);
        ((0..cols).contains(&i) && (0..rows).contains(&j))
            .then(|| steps[(j * cols + i) as usize])
            .flatten()
    };
    (at, farthest)
}

#[test]
fn variants_of_the_competition_labs_are_mirrors_with_sound_starts() {
    let dir = temp_dir("sound");
    let index = write_variants(&labs_index(), &dir, 2, 5, &VariantConfig::default())
        .expect("variants of the competition labs");
    let originals = load_cases(&labs_index(), None).expect("competition labs");
    let variants = load_cases(&index, None).expect("the variants load as eval loads them");
    assert_eq!(variants.len(), 2 * originals.len());
    let mut mirrors = std::collections::BTreeSet::new();
    for case in &variants {
        let (lab, variant) = (&case.name, &case.lab);
        let original = originals
            .iter()
            .find(|o| Some(&o.name) == case.notes.get("of"))
            .expect("the of= note names a lab of the index");
        let mirror = Mirror::ALL
            .into_iter()
            .find(|m| case.notes.get("mirror").map(String::as_str) == Some(m.name()))
            .expect("a known mirror= note");
        mirrors.insert(mirror.name());
        let expected = mirror_lab(&original.lab, mirror);
        // The files hold 6 significant digits.
        assert_eq!(variant.walls.len(), expected.walls.len(), "{lab}");
        for (a, b) in variant.walls.iter().zip(&expected.walls) {
            for (p, q) in a.corners.iter().zip(&b.corners) {
                assert!(
                    (p.0 - q.0).abs() < 1e-3 && (p.1 - q.1).abs() < 1e-3,
                    "{lab}"
                );
            }
        }
        let target = &variant.targets[0];
        assert!((target.x - expected.targets[0].x).abs() < 1e-3, "{lab}");
        assert!((target.y - expected.targets[0].y).abs() < 1e-3, "{lab}");
        let starts = &case.grid.positions;
        assert_eq!(starts.len(), original.grid.positions.len(), "{lab}");
        let geometry = WorldGeometry::from_lab(variant);
        let (from_target, farthest) =
            rolling_distance(variant, Point::new(target.x, target.y), target.radius);
        for p in starts {
            let at = Point::new(p.x, p.y);
            assert!(geometry.distance_to_solid(at) >= 0.8 - 1e-9, "{lab} {p:?}");
            assert!(at.dist(Point::new(target.x, target.y)) > target.radius + 1.0);
            let steps =
                from_target(at).unwrap_or_else(|| panic!("{lab}: {p:?} cannot reach the target"));
            // At least half the longest way on the tool's coarser lattice; some slack here.
            assert!(4 * steps >= farthest, "{lab}: {p:?} {steps} of {farthest}");
        }
    }
    assert!(mirrors.len() >= 3, "mirrors drawn: {mirrors:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_set_is_reproducible_and_feeds_eval() {
    let (a, b) = (temp_dir("a"), temp_dir("b"));
    let config = VariantConfig::default();
    let index = write_variants(&labs_index(), &a, 1, 9, &config).expect("set a");
    write_variants(&labs_index(), &b, 1, 9, &config).expect("set b");
    assert_eq!(dir_files(&a), dir_files(&b));
    let c = temp_dir("c");
    write_variants(&labs_index(), &c, 1, 10, &config).expect("set c");
    assert_ne!(dir_files(&a), dir_files(&c), "another seed, other variants");

    let cases: Vec<_> = load_cases(&index, None)
        .expect("cases")
        .into_iter()
        .filter(|c| c.name.starts_with("Ciber2005_FinalLab"))
        .collect();
    assert_eq!(cases.len(), 1);
    let eval = EvalConfig {
        labs: cases,
        params: eval_parameters(None, Some(100)).expect("params"),
        seeds: 1,
        robots: 1,
        behaviours: default_behaviours(),
        base_seed: 1,
        jobs: 1,
        svg_dir: None,
        group_by: vec!["mirror".into()],
        shard: None,
    };
    let report = run_eval(&eval, &|_, _| {}).expect("eval");
    assert_eq!(report.runs.len(), 3, "one run per start of the 2005 final");
    assert!(
        report
            .runs
            .iter()
            .all(|r| r.error.is_none() && r.cycles == 100)
    );
    for dir in [a, b, c] {
        let _ = std::fs::remove_dir_all(dir);
    }
}
