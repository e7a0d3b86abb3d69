//! `ciberrato variants` on the real competition labs: every variant is the original lab mirrored
//! as its index says, its starts are where a robot fits, away from the target and connected to
//! it (checked here on a finer grid than the tool's), the set is reproducible from its seed,
//! and `eval` takes its index.

use std::collections::VecDeque;
use std::path::{Path, PathBuf};

use ciberrato::agent::default_behaviours;
use ciberrato::protocol::Lab;
use ciberrato::protocol::files::{load_grid, load_lab};
use ciberrato::sim::geometry::{Point, WorldGeometry};
use ciberrato::tools::eval::{EvalConfig, eval_parameters, load_cases, run_eval};
use ciberrato::tools::variants::{Mirror, VariantConfig, mirror_lab, read_index, write_variants};

mod common;

fn temp_dir(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("ciberrato-variants-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

fn shared_index() -> PathBuf {
    common::shared_dir().join("labs").join("INDEX.tsv")
}

/// Where a disc of radius 0.5 can roll to from within `reach` of `from` (grid of 0.2): a
/// predicate on points.
fn reachable_from(lab: &Lab, from: Point, reach: f64) -> impl Fn(Point) -> bool {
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
    let mut seen = vec![false; (cols * rows) as usize];
    let mut queue: VecDeque<(i64, i64)> = (0..rows)
        .flat_map(|j| (0..cols).map(move |i| (i, j)))
        .filter(|&(i, j)| centre(i, j).dist(from) <= reach && fits(centre(i, j)))
        .collect();
    while let Some((i, j)) = queue.pop_front() {
        if i < 0 || j < 0 || i >= cols || j >= rows || seen[(j * cols + i) as usize] {
            continue;
        }
        if !fits(centre(i, j)) {
            continue;
        }
        seen[(j * cols + i) as usize] = true;
        queue.extend([(i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)]);
    }
    move |p: Point| {
        let (i, j) = ((p.x / step).round() as i64, (p.y / step).round() as i64);
        (0..cols).contains(&i) && (0..rows).contains(&j) && seen[(j * cols + i) as usize]
    }
}

fn mirror_named(notes: &str) -> Mirror {
    let name = notes
        .split_whitespace()
        .find_map(|t| t.strip_prefix("mirror="))
        .expect("a mirror note");
    Mirror::ALL
        .into_iter()
        .find(|m| m.name() == name)
        .expect("a known mirror")
}

fn original_named(notes: &str) -> PathBuf {
    PathBuf::from(
        notes
            .split_whitespace()
            .find_map(|t| t.strip_prefix("of="))
            .expect("an of= note"),
    )
}

#[test]
fn variants_of_the_competition_labs_are_mirrors_with_sound_starts() {
    let dir = temp_dir("sound");
    let index = write_variants(&shared_index(), &dir, 2, 5, &VariantConfig::default())
        .expect("variants of the shared labs");
    let originals = read_index(&shared_index()).expect("shared index");
    let text = std::fs::read_to_string(&index).expect("index");
    let rows: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    assert_eq!(rows.len(), 2 * originals.len());
    let mut mirrors = std::collections::BTreeSet::new();
    for row in rows {
        let cols: Vec<&str> = row.split('\t').collect();
        let (lab, grid, notes) = (cols[0], cols[1], cols[2]);
        let variant = load_lab(&dir.join(lab)).expect("variant lab decodes");
        let starts = load_grid(&dir.join(grid)).expect("variant grid decodes");
        let original_path = original_named(notes);
        let original = load_lab(&original_path).expect("original");
        let original_grid = originals
            .iter()
            .find(|(l, _)| *l == original_path)
            .map(|(_, g)| load_grid(g).expect("original grid"))
            .expect("the original is in the index");
        let mirror = mirror_named(notes);
        mirrors.insert(mirror.name());
        let expected = mirror_lab(&original, mirror);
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
        assert_eq!(
            starts.positions.len(),
            original_grid.positions.len(),
            "{lab}"
        );
        let geometry = WorldGeometry::from_lab(&variant);
        let reaches_target =
            reachable_from(&variant, Point::new(target.x, target.y), target.radius);
        for p in &starts.positions {
            let at = Point::new(p.x, p.y);
            assert!(geometry.distance_to_solid(at) >= 0.8 - 1e-9, "{lab} {p:?}");
            assert!(at.dist(Point::new(target.x, target.y)) > target.radius + 1.0);
            assert!(reaches_target(at), "{lab}: {p:?} cannot reach the target");
        }
    }
    assert!(mirrors.len() >= 3, "mirrors drawn: {mirrors:?}");
}

fn files(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("dir")
        .map(|e| {
            let path = e.expect("entry").path();
            let name = path
                .file_name()
                .expect("name")
                .to_string_lossy()
                .into_owned();
            (name, std::fs::read(&path).expect("read"))
        })
        .collect();
    files.sort();
    files
}

#[test]
fn a_set_is_reproducible_and_feeds_eval() {
    let (a, b) = (temp_dir("a"), temp_dir("b"));
    let config = VariantConfig::default();
    let index = write_variants(&shared_index(), &a, 1, 9, &config).expect("set a");
    write_variants(&shared_index(), &b, 1, 9, &config).expect("set b");
    assert_eq!(files(&a), files(&b));
    let c = temp_dir("c");
    write_variants(&shared_index(), &c, 1, 10, &config).expect("set c");
    assert_ne!(files(&a), files(&c), "another seed, other variants");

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
    };
    let report = run_eval(&eval, &|_, _| {}).expect("eval");
    assert_eq!(report.runs.len(), 3, "one run per start of the 2005 final");
    assert!(
        report
            .runs
            .iter()
            .all(|r| r.error.is_none() && r.cycles == 100)
    );
}
