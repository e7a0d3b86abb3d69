//! Tests of the planner: searches on small hand-drawn grids.

use super::flood::Flood;
use super::*;
use crate::agent::map::MapTuning;

/// A map with 1-unit cells; `rows` top first, `#` obstacle, `w` weak obstacle, `.` observed
/// free, ` ` unknown;
/// row 0 of the list is the highest y. Cell (col, row-from-bottom).
fn grid(rows: &[&str]) -> OccupancyMap {
    let mut m = OccupancyMap::new(MapTuning {
        cell: 1.0,
        half_extent: 16.0,
        ..MapTuning::default()
    });
    let height = rows.len() as i32;
    for (r, row) in rows.iter().enumerate() {
        for (c, ch) in row.chars().enumerate() {
            let cell = (c as i32, height - 1 - r as i32);
            match ch {
                '#' => m.add(cell, 12),
                'w' => m.add(cell, 6),
                '.' => m.add(cell, -1),
                _ => {}
            }
        }
    }
    m
}

fn cells(m: &OccupancyMap, path: &[(f64, f64)]) -> Vec<Cell> {
    path.iter().map(|&(x, y)| m.cell_of(x, y)).collect()
}

/// No clearance costs and no pull outwards: the bare grid search.
fn bare() -> PlanTuning {
    PlanTuning {
        hard_clearance: 0.0,
        soft_clearance: 0.0,
        goal_tolerance: 0.0,
        frontier_away_weight: 0.0,
        window_margin: 1,
        ..PlanTuning::default()
    }
}

#[test]
fn goes_round_a_wall_by_the_shortest_way() {
    // A wall at column 3 from row 0 to row 3; start (1,1), goal (5,1).
    let m = grid(&[
        ".......", // row 4
        "...#...", // row 3
        "...#...", // row 2
        "...#...", // row 1
        "...#...", // row 0
    ]);
    let mut p = Planner::new();
    let t = PlanTuning {
        window_margin: 0,
        ..bare()
    };
    let path = p
        .plan(&m, (1.5, 1.5), PlanGoal::Point { x: 5.5, y: 1.5 }, &t)
        .expect("a path");
    let cells = cells(&m, &path);
    assert_eq!(cells.last(), Some(&(5, 1)));
    assert!(
        cells.contains(&(3, 4)),
        "over the top of the wall: {cells:?}"
    );
    assert!(cells.iter().all(|&c| !m.occupied(c)));
    // Up to (2, 4) (a diagonal, two straight), across the top (two), down alike: 6 + 2·√2.
    let length: f64 = std::iter::once((1.5, 1.5))
        .chain(path.iter().copied())
        .collect::<Vec<_>>()
        .windows(2)
        .map(|w| (w[1].0 - w[0].0).hypot(w[1].1 - w[0].1))
        .sum();
    assert!(
        (length - (6.0 + 2.0 * 2f64.sqrt())).abs() < 1e-9,
        "{length}"
    );
}

#[test]
fn a_gap_narrower_than_the_robot_is_crossed_only_when_nothing_else_leads_there() {
    // A wall at column 3 from row 0 to row 12 with one weak cell at row 1 between solid
    // ones; open above it, at row 13. Start (1, 1), goal (5, 1).
    let mut rows = vec!["......."];
    rows.extend(std::iter::repeat_n("...#...", 11));
    rows.extend(["...w...", "...#..."]);
    let m = grid(&rows);
    assert!(m.occupied((3, 1)) && m.evidence((3, 1)) < m.tuning().solid_at);
    let t = PlanTuning {
        window_margin: 0,
        weak_weight: 10.0,
        gap_reach: 1.0,
        ..bare()
    };
    let goal = PlanGoal::Point { x: 5.5, y: 1.5 };
    let mut p = Planner::new();
    let round = p.plan(&m, (1.5, 1.5), goal, &t).expect("a path");
    assert!(!cells(&m, &round).contains(&(3, 1)), "{round:?}");
    assert!(
        cells(&m, &round).contains(&(3, 13)),
        "over the top: {round:?}"
    );
    // Without the rule the weak cell (cost 10) is cheaper than the way round (about 26).
    let open = PlanTuning {
        gap_reach: 0.0,
        ..t.clone()
    };
    let through = p.plan(&m, (1.5, 1.5), goal, &open).expect("a path");
    assert!(cells(&m, &through).contains(&(3, 1)), "{through:?}");
    // The way round closed: the gap is all there is, so it is crossed after all.
    let mut closed = rows.clone();
    closed[0] = "...#...";
    let m = grid(&closed);
    let only = p.plan(&m, (1.5, 1.5), goal, &t).expect("the gap");
    assert!(cells(&m, &only).contains(&(3, 1)), "{only:?}");
    assert_eq!(cells(&m, &only).last(), Some(&(5, 1)));
}

#[test]
fn unknown_space_is_free_and_a_closed_box_has_no_path() {
    // Unknown everywhere but a wall segment: the path goes straight through the unknown.
    let m = grid(&["#", " "]);
    let mut p = Planner::new();
    let path = p
        .plan(&m, (3.5, 0.5), PlanGoal::Point { x: 6.5, y: 0.5 }, &bare())
        .expect("a path");
    assert_eq!(cells(&m, &path), vec![(4, 0), (5, 0), (6, 0)]);
    // The start sealed in a box of obstacles: no path.
    let boxed = grid(&["###", "#.#", "###"]);
    let goal = PlanGoal::Point { x: 10.5, y: 1.5 };
    assert_eq!(p.plan(&boxed, (1.5, 1.5), goal, &bare()), None);
}

#[test]
fn an_unreachable_goal_gives_the_path_to_the_nearest_reachable_cell() {
    // The goal (5, 1) sealed in a box of obstacles; the start at (0, 1), west of it.
    let m = grid(&[
        "....###", // row 2
        "....#.#", // row 1
        "....###", // row 0
    ]);
    let t = PlanTuning {
        window_margin: 0,
        ..bare()
    };
    let mut p = Planner::new();
    let path = p
        .plan(&m, (0.5, 1.5), PlanGoal::Point { x: 5.5, y: 1.5 }, &t)
        .expect("a path towards it");
    assert_eq!(cells(&m, &path), vec![(1, 1), (2, 1), (3, 1)]);
    let without = PlanTuning {
        nearest_fallback: false,
        ..t
    };
    assert_eq!(
        p.plan(&m, (0.5, 1.5), PlanGoal::Point { x: 5.5, y: 1.5 }, &without),
        None
    );
}

#[test]
fn clearance_keeps_the_path_off_the_walls_when_there_is_room() {
    // A corridor of 5 free rows between two walls; the path keeps to the middle row.
    let m = grid(&[
        "##########",
        "..........",
        "..........",
        "..........",
        "..........",
        "..........",
        "##########",
    ]);
    let t = PlanTuning {
        hard_clearance: 0.6,
        soft_clearance: 2.6,
        goal_tolerance: 0.0,
        window_margin: 0,
        ..PlanTuning::default()
    };
    let mut p = Planner::new();
    let path = p
        .plan(&m, (0.5, 3.5), PlanGoal::Point { x: 9.5, y: 3.5 }, &t)
        .expect("a path");
    assert!(cells(&m, &path).iter().all(|c| c.1 == 3), "{path:?}");
}

#[test]
fn simplify_keeps_the_corners_and_drops_the_cells_between() {
    let m = grid(&[
        ".......", // row 4
        "...#...", // row 3
        "...#...", // row 2
        "...#...", // row 1
        "...#...", // row 0
    ]);
    let t = PlanTuning {
        window_margin: 0,
        ..bare()
    };
    let mut p = Planner::new();
    let start = (1.5, 1.5);
    let path = p
        .plan(&m, start, PlanGoal::Point { x: 5.5, y: 1.5 }, &t)
        .expect("a path");
    let waypoints = p.simplify(&m, start, &path, 80, 100.0);
    assert!(waypoints.len() < path.len());
    assert_eq!(waypoints.last(), Some(&(5.5, 1.5)));
    // Every leg stays off the wall.
    let mut from = start;
    for &to in &waypoints {
        for k in 0..=20 {
            let f = f64::from(k) / 20.0;
            let c = m.cell_of(from.0 + f * (to.0 - from.0), from.1 + f * (to.1 - from.1));
            assert!(!m.occupied(c), "{from:?} → {to:?}");
        }
        from = to;
    }
    // Open space: one leg, unless the scan or the legs are shorter than the path.
    let open = grid(&["."]);
    let path = p
        .plan(
            &open,
            (0.5, 0.5),
            PlanGoal::Point { x: 6.5, y: 3.5 },
            &bare(),
        )
        .expect("a path");
    assert_eq!(
        p.simplify(&open, (0.5, 0.5), &path, 80, 100.0),
        vec![(6.5, 3.5)]
    );
    assert_eq!(p.simplify(&open, (0.5, 0.5), &path, 2, 100.0).len(), 3);
    // Legs of at most 2.5 along the same straight line.
    let legs = p.simplify(&open, (0.5, 0.5), &path, 80, 2.5);
    assert_eq!(legs.len(), 3);
    assert_eq!(legs.last(), Some(&(6.5, 3.5)));
    assert!(
        legs.iter()
            .all(|&(x, y)| ((y - 0.5) * 6.0 - (x - 0.5) * 3.0).abs() < 1e-9)
    );
}
#[test]
fn the_cost_field_updated_from_the_change_log_equals_one_computed_afresh() {
    let mut m = grid(&[
        "..............",
        "..####........",
        "..............",
        "......#####...",
        "..............",
        "..#...........",
    ]);
    let t = PlanTuning {
        hard_clearance: 0.6,
        soft_clearance: 2.6,
        ..PlanTuning::default()
    };
    let (start, goal) = ((0.5, 0.5), PlanGoal::Point { x: 13.5, y: 5.5 });
    let mut kept = Planner::new();
    kept.plan(&m, start, goal, &t).expect("a path");
    let before = kept.factor.clone();
    // A new wall, an erased one, a solid cell weakened.
    for x in 8..12 {
        m.add((x, 0), 12);
    }
    m.add((2, 0), -24);
    m.add((7, 2), -4);
    kept.plan(&m, start, goal, &t).expect("a path");
    let mut fresh = Planner::new();
    fresh.plan(&m, start, goal, &t).expect("a path");
    assert_eq!(kept.factor, fresh.factor);
    assert_ne!(kept.factor, before);
}

#[test]
fn frontier_search_finds_the_nearest_unknown_next_to_free_space() {
    let m = grid(&[
        "#####",  // row 3
        "#...#",  // row 2
        "#.... ", // row 1: open to the east at column 5
        "#####",  // row 0
    ]);
    let mut p = Planner::new();
    let goal = PlanGoal::Frontier {
        min_distance: 1.0,
        heading: None,
        skip_pockets: true,
        covered: None,
    };
    let path = p.plan(&m, (1.5, 1.5), goal, &bare()).expect("a frontier");
    assert_eq!(cells(&m, &path).last(), Some(&(5, 1)));
    assert_eq!(path.len(), 4);
}

#[test]
fn with_a_heading_a_frontier_behind_costs_the_turn_towards_it() {
    let m = grid(&[
        "  ########", // row 2
        "  ........", // row 1: unknown at column 1 (behind) and 10 (ahead)
        "  ########", // row 0
    ]);
    let frontier = |heading| PlanGoal::Frontier {
        min_distance: 1.0,
        heading,
        skip_pockets: false,
        covered: None,
    };
    let mut p = Planner::new();
    // From column 5: the frontier behind is 4 steps away, the one ahead 5.
    let nearest = p.plan(&m, (5.5, 1.5), frontier(None), &bare());
    assert_eq!(
        cells(&m, &nearest.expect("a frontier")).last(),
        Some(&(1, 1))
    );
    // Facing east, turning round costs more than the extra step.
    let east = p.plan(&m, (5.5, 1.5), frontier(Some(0.0)), &bare());
    assert_eq!(cells(&m, &east.expect("a frontier")).last(), Some(&(10, 1)));
    // Facing west, the nearer one is ahead too.
    let west = p.plan(&m, (5.5, 1.5), frontier(Some(3.0)), &bare());
    assert_eq!(cells(&m, &west.expect("a frontier")).last(), Some(&(1, 1)));
    // Without a turn cost the heading changes nothing.
    let no_turn_cost = PlanTuning {
        frontier_turn_cost: 0.0,
        ..bare()
    };
    let east = p.plan(&m, (5.5, 1.5), frontier(Some(0.0)), &no_turn_cost);
    assert_eq!(cells(&m, &east.expect("a frontier")).last(), Some(&(1, 1)));
}

#[test]
fn a_frontier_outside_every_lab_size_is_a_goal_only_when_no_other_is() {
    let m = grid(&[
        "#############", // row 2
        "#  .......   ", // row 1: unknown at columns 1-2 (near the origin) and 10-12
        "#############", // row 0
    ]);
    let mut covered = Covered::at(3.5, 1.5);
    covered.include(5.5, 1.5);
    let goal = |covered| PlanGoal::Frontier {
        min_distance: 1.0,
        heading: None,
        skip_pockets: false,
        covered,
    };
    let last = |t: &PlanTuning, covered| {
        let path = Planner::new()
            .plan(&m, (5.5, 1.5), goal(covered), t)
            .expect("a frontier");
        cells(&m, &path).last().copied()
    };
    let pulled = |lab_sizes| PlanTuning {
        frontier_away_weight: 1.0,
        lab_sizes,
        ..bare()
    };
    // Pulled outwards, the far frontier (column 10) wins...
    assert_eq!(last(&pulled(vec![]), Some(covered)), Some((10, 1)));
    assert_eq!(last(&pulled(vec![(7.0, 4.0)]), None), Some((10, 1)));
    // ...unless a lab 7 wide that holds x 3 to 6 cannot reach column 10 (x 10.5).
    assert_eq!(last(&pulled(vec![(7.0, 4.0)]), Some(covered)), Some((2, 1)));
    // Both outside a lab 3.2 wide: still a goal, the one the pull prefers.
    assert_eq!(
        last(&pulled(vec![(3.2, 4.0)]), Some(covered)),
        Some((10, 1))
    );
}

#[test]
fn the_away_weight_prefers_the_frontier_farther_from_the_start() {
    let m = grid(&[
        "#############", // row 2
        "#  .......   ", // row 1: unknown at columns 1-2 (near the origin) and 10-12
        "#############", // row 0
    ]);
    let goal = PlanGoal::Frontier {
        min_distance: 1.0,
        heading: None,
        skip_pockets: false,
        covered: None,
    };
    let mut p = Planner::new();
    let last = |p: &mut Planner, t: &PlanTuning| {
        let path = p.plan(&m, (5.5, 1.5), goal, t).expect("a frontier");
        cells(&m, &path).last().copied()
    };
    // From column 5 the frontier at column 2 is 3 steps away, the one at column 10, 5.
    assert_eq!(last(&mut p, &bare()), Some((2, 1)));
    // Going out costs half: about 5 − 0.5·5 = 2.5 against 3 + 0.5·3 = 4.5.
    let half = PlanTuning {
        frontier_away_weight: 0.5,
        ..bare()
    };
    assert_eq!(last(&mut p, &half), Some((10, 1)));
    // A little pull does not outweigh two steps more.
    let little = PlanTuning {
        frontier_away_weight: 0.1,
        ..bare()
    };
    assert_eq!(last(&mut p, &little), Some((2, 1)));
    // Above 1 steps would cost less than nothing; the weight is held at 1.
    let over = PlanTuning {
        frontier_away_weight: 5.0,
        ..bare()
    };
    assert_eq!(last(&mut p, &over), Some((10, 1)));
    // A point goal is not pulled anywhere.
    let point = PlanGoal::Point { x: 2.5, y: 1.5 };
    let path = p.plan(&m, (5.5, 1.5), point, &over).expect("a path");
    assert_eq!(path.len(), 3);
}

#[test]
fn a_pocket_walled_in_is_a_goal_only_when_no_frontier_leads_anywhere() {
    let rows = [
        "#######", // row 4
        "# #....", // row 3: the unknown cell (1, 3) is walled in on three sides
        "#......", // row 2
        "#......", // row 1: unknown to the east of column 6
        "#######", // row 0
    ];
    let t = PlanTuning {
        frontier_min_unknown: 10,
        ..bare()
    };
    let goal = PlanGoal::Frontier {
        min_distance: 1.0,
        heading: None,
        skip_pockets: true,
        covered: None,
    };
    let m = grid(&rows);
    let mut p = Planner::new();
    assert!(!p.leads_somewhere(&m, (1, 3), 10));
    assert!(p.leads_somewhere(&m, (7, 2), 10));
    // Every frontier counts: the pocket is nearer than the way east.
    let all = PlanTuning {
        frontier_min_unknown: 0,
        ..t.clone()
    };
    let path = p.plan(&m, (3.5, 1.5), goal, &all).expect("a frontier");
    assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
    // The pocket leads nowhere: east first.
    let path = p.plan(&m, (3.5, 1.5), goal, &t).expect("a frontier");
    assert_eq!(cells(&m, &path).last().map(|c| c.0), Some(7));
    // A pocket cost below the difference lets the nearer pocket win again.
    let cheap = PlanTuning {
        frontier_pocket_cost: 0.1,
        ..t.clone()
    };
    let path = p.plan(&m, (3.5, 1.5), goal, &cheap).expect("a frontier");
    assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
    // Without the beacon sensor a pocket can hide the target: nearest first again.
    let blind = PlanGoal::Frontier {
        min_distance: 1.0,
        heading: None,
        skip_pockets: false,
        covered: None,
    };
    let path = p.plan(&m, (3.5, 1.5), blind, &t).expect("a frontier");
    assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
    // The east walled off: the pocket is all that is left.
    let closed: Vec<String> = rows.iter().map(|r| format!("{r}#")).collect();
    let closed: Vec<&str> = closed.iter().map(String::as_str).collect();
    let m = grid(&closed);
    let path = p.plan(&m, (3.5, 1.5), goal, &t).expect("the pocket");
    assert_eq!(cells(&m, &path).last(), Some(&(1, 3)));
}

#[test]
fn a_flood_that_meets_cells_already_found_open_leads_somewhere_too() {
    // 15 unknown cells touch no wall (columns 2-6, rows 2-4). From the centre a limit of 10
    // is reached before the corner (2, 2); a flood from that corner runs into them.
    let m = grid(&[
        "#########",
        "#       #",
        "#       #",
        "#       #",
        "#       #",
        "#       #",
        "#########",
    ]);
    let mut flood = Flood::default();
    flood.reset();
    assert!(flood.leads_somewhere(&m, (4, 3), 10));
    assert!(flood.leads_somewhere(&m, (2, 2), 10));
    // A fresh search agrees.
    flood.reset();
    assert!(flood.leads_somewhere(&m, (2, 2), 10));
    flood.reset();
    assert!(!flood.leads_somewhere(&m, (2, 2), 16));
}

#[test]
fn an_unknown_weight_keeps_the_path_to_seen_ground_unless_the_unknown_is_much_shorter() {
    // Known floor round the left, top and right; the short way, straight up from the start
    // to the goal, crosses unknown cells.
    let m = grid(&[
        "#########",
        "#.......#", // row 6: the goal at (4, 6)
        "#.#   #.#",
        "#.#   #.#",
        "#.#   #.#",
        "#.#   #.#",
        "#.......#", // row 1: the start at (4, 1)
        "#########",
    ]);
    let mut p = Planner::new();
    let goal = PlanGoal::Point { x: 4.5, y: 6.5 };
    let through = |t: &PlanTuning, p: &mut Planner| {
        let path = p.plan(&m, (4.5, 1.5), goal, t).expect("a path");
        cells(&m, &path).iter().filter(|&&c| !m.observed(c)).count()
    };
    assert!(through(&bare(), &mut p) > 0, "optimistic: straight up");
    let careful = PlanTuning {
        unknown_weight: 3.0,
        ..bare()
    };
    assert_eq!(through(&careful, &mut p), 0, "round by the seen floor");
    // Straight up costs 13 at weight 3 and 7 at weight 1.5; the way round costs 11.
    let mild = PlanTuning {
        unknown_weight: 1.5,
        ..bare()
    };
    assert!(through(&mild, &mut p) > 0, "still straight up");
}
