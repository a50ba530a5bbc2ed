use nalgebra::Vector2;

/// A wall segment; the constrained feature is the robot's distance to it.
#[derive(Debug, Clone, Copy, PartialEq, serde::Deserialize, serde::Serialize)]
#[serde(deny_unknown_fields)]
pub struct Wall {
    pub from: [f64; 2],
    pub to: [f64; 2],
}

impl Wall {
    /// Distance from `p` to the segment and its gradient (the row J_d of the wall, 1 × 2):
    /// the unit vector from the closest point to `p`, zero on the wall itself.
    pub fn distance(&self, p: &Vector2<f64>) -> (f64, Vector2<f64>) {
        let a = Vector2::from(self.from);
        let b = Vector2::from(self.to);
        let ab = b - a;
        let t = if ab.norm_squared() > 0.0 { ((p - a).dot(&ab) / ab.norm_squared()).clamp(0.0, 1.0) } else { 0.0 };
        let away = p - (a + ab * t);
        let d = away.norm();
        (d, if d > 0.0 { away / d } else { Vector2::zeros() })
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
}
