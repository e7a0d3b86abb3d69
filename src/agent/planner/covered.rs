//! The ground the robot's centre has covered, as a box, and which points a lab of a known size
//! could hold together with it (frontier and sweep search rule out the rest).

/// The robot's radius (units): its centre stays this far inside the lab's border wall.
const ROBOT_RADIUS: f64 = 0.5;

/// The box round every position the robot's centre has had (agent frame, whose axes are the
/// lab's: the compass fixes them).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Covered {
    pub min_x: f64,
    pub max_x: f64,
    pub min_y: f64,
    pub max_y: f64,
}

impl Covered {
    pub fn at(x: f64, y: f64) -> Covered {
        Covered {
            min_x: x,
            max_x: x,
            min_y: y,
            max_y: y,
        }
    }

    pub fn include(&mut self, x: f64, y: f64) {
        self.min_x = self.min_x.min(x);
        self.max_x = self.max_x.max(x);
        self.min_y = self.min_y.min(y);
        self.max_y = self.max_y.max(y);
    }

    /// Whether a lab of one of `sizes` (width along x, height along y; `slack` more each way)
    /// can hold the covered ground, the robot's radius round it, and the point (x, y). Always
    /// when the list is empty, and when no size holds even the covered ground (the lab is
    /// larger than any size given, or dead reckoning has drifted that far).
    pub fn admits(&self, x: f64, y: f64, sizes: &[(f64, f64)], slack: f64) -> bool {
        let r = ROBOT_RADIUS;
        let (own_x, own_y) = (
            self.max_x - self.min_x + 2.0 * r,
            self.max_y - self.min_y + 2.0 * r,
        );
        let (span_x, span_y) = (
            x.max(self.max_x + r) - x.min(self.min_x - r),
            y.max(self.max_y + r) - y.min(self.min_y - r),
        );
        let fits = |w: f64, h: f64, sx: f64, sy: f64| sx <= w + slack && sy <= h + slack;
        sizes.iter().all(|&(w, h)| !fits(w, h, own_x, own_y))
            || sizes.iter().any(|&(w, h)| fits(w, h, span_x, span_y))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_lab_size_admits_a_point_when_it_can_hold_it_with_the_ground_covered() {
        let sizes = [(28.0, 14.0), (17.5, 17.5)];
        let mut covered = Covered::at(1.0, 1.0);
        covered.include(15.0, 10.0);
        // 15 units high with the robot's radius: too high for 28 × 14, not for 17.5 × 17.5.
        assert!(covered.admits(8.0, 15.5, &sizes, 0.0));
        assert!(!covered.admits(8.0, 15.5, &sizes[..1], 0.0));
        assert!(covered.admits(8.0, 15.5, &sizes[..1], 1.0));
        // Covered 20 wide: only 28 × 14 is left.
        covered.include(20.0, 10.0);
        assert!(!covered.admits(8.0, 15.5, &sizes, 0.0));
        assert!(covered.admits(8.0, 13.0, &sizes, 0.0));
        assert!(!covered.admits(-8.0, 5.0, &sizes, 0.0));
        // No size list, or ground already wider than any size: everything is admitted.
        assert!(covered.admits(-8.0, 5.0, &[], 0.0));
        assert!(covered.admits(-8.0, 5.0, &[(10.0, 10.0)], 0.0));
    }
}
