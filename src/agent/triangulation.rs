//! The beacon position estimate: bearings taken from poses far enough apart, intersected by least
//! squares (nalgebra). Two rays give the exact intersection; more rays refine it.

use std::collections::VecDeque;

use nalgebra::{Matrix2, Vector2};

/// One bearing: where the robot was and the absolute direction it saw the beacon in.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BearingRay {
    pub x: f64,
    pub y: f64,
    /// Absolute direction (radians, world frame of the pose estimate).
    pub direction: f64,
}

/// Keeps the latest rays and the least-squares estimate they give.
#[derive(Debug, Clone, PartialEq)]
pub struct Triangulator {
    rays: VecDeque<BearingRay>,
    window: usize,
    baseline: f64,
    min_angle: f64,
    estimate: Option<(f64, f64)>,
}

impl Triangulator {
    /// `window` rays kept; a new ray must be `baseline` from the previous one; rays must span at
    /// least `min_angle` radians for an estimate.
    pub fn new(window: usize, baseline: f64, min_angle: f64) -> Triangulator {
        let window = window.max(2);
        Triangulator {
            rays: VecDeque::with_capacity(window),
            window,
            baseline,
            min_angle,
            estimate: None,
        }
    }

    pub fn estimate(&self) -> Option<(f64, f64)> {
        self.estimate
    }

    pub fn clear(&mut self) {
        self.rays.clear();
        self.estimate = None;
    }

    /// Offer a bearing; it is kept only if taken far enough from the previous one. Returns
    /// whether it was kept.
    pub fn add(&mut self, ray: BearingRay) -> bool {
        if !(ray.x.is_finite() && ray.y.is_finite() && ray.direction.is_finite()) {
            return false;
        }
        if let Some(last) = self.rays.back()
            && (ray.x - last.x).hypot(ray.y - last.y) < self.baseline
        {
            return false;
        }
        if self.rays.len() == self.window {
            self.rays.pop_front();
        }
        self.rays.push_back(ray);
        self.estimate = self.solve();
        true
    }

    /// Least squares: minimise the sum of squared perpendicular distances to every ray's line.
    fn solve(&self) -> Option<(f64, f64)> {
        if self.rays.len() < 2 {
            return None;
        }
        let mut a = Matrix2::zeros();
        let mut b = Vector2::zeros();
        for ray in &self.rays {
            let normal = Vector2::new(-ray.direction.sin(), ray.direction.cos());
            let projector = normal * normal.transpose();
            a += projector;
            b += projector * Vector2::new(ray.x, ray.y);
        }
        // The smallest eigenvalue of A measures how well the rays cross; two rays at angle α give
        // 1 − cos α. Many nearly parallel rays (a corridor towards the beacon) add up to a large
        // one without crossing any better, so the mean per pair of rays is what is gated.
        let trace = a.trace();
        let det = a.determinant();
        let smallest = (trace - (trace * trace - 4.0 * det).max(0.0).sqrt()) / 2.0;
        let pairs = self.rays.len() as f64 / 2.0;
        if smallest / pairs < 1.0 - self.min_angle.cos() {
            return None;
        }
        let p = a.try_inverse()? * b;
        // The beacon must lie ahead of every ray, not behind one.
        let ahead = self
            .rays
            .iter()
            .map(|r| (p.x - r.x) * r.direction.cos() + (p.y - r.y) * r.direction.sin())
            .fold(f64::INFINITY, f64::min);
        (ahead > 0.0 && p.x.is_finite() && p.y.is_finite()).then_some((p.x, p.y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_chacha::ChaCha8Rng;
    use rand_distr::{Distribution, Normal};

    fn ray_towards(x: f64, y: f64, beacon: (f64, f64), noise: f64) -> BearingRay {
        BearingRay {
            x,
            y,
            direction: (beacon.1 - y).atan2(beacon.0 - x) + noise,
        }
    }

    #[test]
    fn two_bearings_give_the_exact_intersection() {
        let mut t = Triangulator::new(8, 0.5, 0.05);
        let beacon = (10.0, 5.0);
        assert!(t.add(ray_towards(0.0, 0.0, beacon, 0.0)));
        assert_eq!(t.estimate(), None);
        assert!(
            !t.add(ray_towards(0.3, 0.0, beacon, 0.0)),
            "baseline too short"
        );
        assert!(t.add(ray_towards(4.0, 0.0, beacon, 0.0)));
        let (x, y) = t.estimate().expect("two crossing rays");
        assert!((x - 10.0).abs() < 1e-9 && (y - 5.0).abs() < 1e-9, "{x} {y}");
    }

    #[test]
    fn parallel_rays_give_no_estimate() {
        let mut t = Triangulator::new(8, 0.5, 0.05);
        t.add(BearingRay {
            x: 0.0,
            y: 0.0,
            direction: 0.0,
        });
        t.add(BearingRay {
            x: 0.0,
            y: 1.0,
            direction: 0.01,
        });
        assert_eq!(t.estimate(), None);
    }

    /// Errors (worst, mean) over 50 noisy runs with rays from `path`.
    fn noisy_errors(path: &[(f64, f64)], beacon: (f64, f64)) -> (f64, f64) {
        let noise = Normal::new(0.0, 2f64.to_radians()).expect("valid normal");
        let mut worst: f64 = 0.0;
        let mut sum = 0.0;
        for seed in 0..50 {
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let mut t = Triangulator::new(24, 0.5, 0.05);
            for &(x, y) in path {
                t.add(ray_towards(x, y, beacon, noise.sample(&mut rng)));
            }
            let (x, y) = t.estimate().expect("rays spanning a wide angle");
            let error = (x - beacon.0).hypot(y - beacon.1);
            worst = worst.max(error);
            sum += error;
        }
        (worst, sum / 50.0)
    }

    #[test]
    fn two_degree_noise_stays_within_bound() {
        // Driving 6 units along a line, beacon 8–11 away: 25° of spread.
        let line: Vec<_> = (0..13).map(|k| (0.5 * f64::from(k), 0.0)).collect();
        let (worst, mean) = noisy_errors(&line, (10.0, 5.0));
        assert!(worst < 1.5 && mean < 0.75, "worst {worst} mean {mean}");
        // Passing the beacon 3 units off: about 110° of spread, much tighter.
        let past: Vec<_> = (0..13).map(|k| (4.0 + 0.5 * f64::from(k), 2.0)).collect();
        let (worst, mean) = noisy_errors(&past, (7.0, 5.0));
        assert!(worst < 0.25 && mean < 0.1, "worst {worst} mean {mean}");
    }

    #[test]
    fn behind_the_robot_is_rejected() {
        let mut t = Triangulator::new(8, 0.5, 0.05);
        // Two rays pointing away from each other cross behind the newest one.
        t.add(BearingRay {
            x: 0.0,
            y: 0.0,
            direction: std::f64::consts::FRAC_PI_4,
        });
        t.add(BearingRay {
            x: 2.0,
            y: 0.0,
            direction: -std::f64::consts::FRAC_PI_4,
        });
        assert_eq!(t.estimate(), None);
    }
}
