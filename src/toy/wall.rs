use nalgebra::Vector2;

/// A wall segment; the constrained feature is the robot's signed distance to it (d⁻ = 0).
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub from: [f64; 2],
    pub to: [f64; 2],
}

impl Wall {
    /// Unsigned distance from `p` to the segment and its gradient: the unit vector from the
    /// closest point to `p`, zero on the wall itself.
    pub fn distance(&self, p: &Vector2<f64>) -> (f64, Vector2<f64>) {
        let (a, ab) = self.origin_and_direction();
        let t = if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
        let away = p - (a + ab * t);
        let d = away.norm();
        (d, if d > 0.0 { away / d } else { Vector2::zeros() })
    }

    /// Whether the straight step `from` → `to` passes through the segment: it changes side of
    /// the wall's line (a point on the line counts on the negative side, so a step that lands on
    /// the wall and leaves it on the other side counts once) at a point of the segment.
    pub fn crossed_by(&self, from: &Vector2<f64>, to: &Vector2<f64>) -> bool {
        let (a, ab) = self.origin_and_direction();
        let side = |p: &Vector2<f64>| ab.perp(&(p - a));
        let (o1, o2) = (side(from), side(to));
        if (o1 > 0.0) == (o2 > 0.0) {
            return false;
        }
        let meet = from + (to - from) * (o1 / (o1 - o2));
        let along = (meet - a).dot(&ab) / ab.norm_squared();
        (0.0..=1.0).contains(&along)
    }

    fn origin_and_direction(&self) -> (Vector2<f64>, Vector2<f64>) {
        let a = Vector2::from(self.from);
        (a, Vector2::from(self.to) - a)
    }
}

/// A wall and the side of it the robot is on. A segment does not cut the plane in two, so the
/// side is the robot's history, not its position: the inside is where the robot starts, and it
/// changes each time a step passes through the segment (going round an end changes nothing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WallSide {
    pub wall: Wall,
    pub beyond: bool,
}

impl WallSide {
    /// The robot starts inside.
    pub fn new(wall: Wall) -> Self {
        WallSide { wall, beyond: false }
    }

    /// Signed distance (negative beyond the wall) and its gradient, the row J_d of the wall (1 × 2).
    pub fn distance(&self, p: &Vector2<f64>) -> (f64, Vector2<f64>) {
        let (d, gradient) = self.wall.distance(p);
        if self.beyond {
            (-d, -gradient)
        } else {
            (d, gradient)
        }
    }

    /// Follows the robot's step `from` → `to`.
    pub fn step(&mut self, from: &Vector2<f64>, to: &Vector2<f64>) {
        if self.wall.crossed_by(from, to) {
            self.beyond = !self.beyond;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn distance_to_the_side_and_to_the_end() {
        let w = Wall { from: [-2.0, 2.0], to: [-2.0, 8.0] };
        let (d, j) = w.distance(&Vector2::new(0.0, 4.0));
        assert_eq!((d, j), (2.0, Vector2::new(1.0, 0.0)));
        let (d, j) = w.distance(&Vector2::new(-2.0, -1.0));
        assert_eq!((d, j), (3.0, Vector2::new(0.0, -1.0)));
    }

    #[test]
    fn through_the_wall_is_negative_round_its_end_is_not() {
        let floor = Wall { from: [0.0, 0.0], to: [4.0, 0.0] };
        let mut through = WallSide::new(floor);
        through.step(&Vector2::new(1.0, 1.0), &Vector2::new(1.5, -0.5));
        let (d, j) = through.distance(&Vector2::new(1.5, -0.5));
        assert_eq!((d, j), (-0.5, Vector2::new(0.0, 1.0)), "J_d points back inside");
        through.step(&Vector2::new(1.5, -0.5), &Vector2::new(1.5, 0.25));
        assert_eq!(through.distance(&Vector2::new(1.5, 0.25)).0, 0.25);

        let mut round = WallSide::new(floor);
        let path = [(3.0, 1.0), (5.0, 1.0), (5.0, -1.0), (3.0, -1.0)].map(|(x, y)| Vector2::new(x, y));
        for step in path.windows(2) {
            round.step(&step[0], &step[1]);
        }
        assert_eq!(round.distance(&path[3]).0, 1.0);
    }

    #[test]
    fn landing_on_the_wall_counts_once() {
        let floor = Wall { from: [0.0, 0.0], to: [4.0, 0.0] };
        let (above, on, below) = (Vector2::new(1.0, 1.0), Vector2::new(1.0, 0.0), Vector2::new(1.0, -1.0));
        let mut back = WallSide::new(floor);
        back.step(&above, &on);
        assert_eq!(back.distance(&on).0, 0.0);
        back.step(&on, &above);
        assert_eq!(back.distance(&above).0, 1.0);
        let mut across = WallSide::new(floor);
        across.step(&above, &on);
        across.step(&on, &below);
        assert_eq!(across.distance(&below).0, -1.0);
        let mut from_below = WallSide::new(floor);
        from_below.step(&below, &on);
        from_below.step(&on, &above);
        assert_eq!(from_below.distance(&above).0, -1.0);
    }
}
