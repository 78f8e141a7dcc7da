//! Camera: view direction from azimuth and elevation, projection, and
//! framing of a point set into a viewport.

use shape_features::vec3::{cross, dot, norm, sub};

/// How 3-D points are projected onto the image plane.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Projection {
    /// A pinhole camera at three bounding-sphere radii from the centre
    /// (a field of view of about 38 degrees): mild foreshortening.
    #[default]
    Perspective,
    /// Parallel projection along the view direction: sizes do not depend on
    /// depth.
    Orthographic,
}

/// A coordinate axis of the mesh's frame.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Axis {
    /// The first coordinate.
    X,
    /// The second coordinate.
    Y,
    /// The third coordinate.
    Z,
}

impl Axis {
    fn index(self) -> usize {
        match self {
            Self::X => 0,
            Self::Y => 1,
            Self::Z => 2,
        }
    }

    fn unit(self) -> [f64; 3] {
        let mut u = [0.0; 3];
        u[self.index()] = 1.0;
        u
    }

    fn from_index(index: usize) -> Self {
        match index {
            0 => Self::X,
            1 => Self::Y,
            _ => Self::Z,
        }
    }
}

/// Where the camera looks from, relative to the mesh's own axes.
///
/// The camera sits on the side of `front` (the positive half-axis), turned by
/// `azimuth_deg` about `up` (positive: towards the `up × front` axis) and
/// raised by `elevation_deg` above the horizontal plane; it looks at the
/// centre of the bounding box with `up` pointing up in the image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ViewAngles {
    /// The axis that points up in the image.
    pub up: Axis,
    /// The axis the unrotated camera looks along (from its positive side).
    /// `None`, or the same axis as `up`, picks the horizontal axis along
    /// which the bounding box is thinner, so that the broad side of the
    /// shape faces the camera.
    pub front: Option<Axis>,
    /// Rotation about `up`, in degrees.
    pub azimuth_deg: f64,
    /// Angle above the horizontal plane, in degrees (clamped to ±89).
    pub elevation_deg: f64,
}

impl Default for ViewAngles {
    /// A three-quarter view: `+Y` up, automatic front, 30 degrees azimuth,
    /// 20 degrees elevation.
    fn default() -> Self {
        Self {
            up: Axis::Y,
            front: None,
            azimuth_deg: 30.0,
            elevation_deg: 20.0,
        }
    }
}

impl ViewAngles {
    /// The same view with `front` fixed: an automatic front (see
    /// [`ViewAngles::front`]) is resolved from the bounding box
    /// `(min, max)`, so that a second shape can be seen from exactly the same
    /// direction.
    pub fn resolved(&self, bounding_box: ([f64; 3], [f64; 3])) -> Self {
        let up = self.up.index();
        let front = match self.front {
            Some(axis) if axis != self.up => axis,
            _ => {
                let (lo, hi) = bounding_box;
                let (a, b) = ((up + 1) % 3, (up + 2) % 3);
                // Thinner horizontal extent; ties go to the later axis (Z for Y up).
                let (first, second) = (a.min(b), a.max(b));
                if hi[second] - lo[second] <= hi[first] - lo[first] {
                    Axis::from_index(second)
                } else {
                    Axis::from_index(first)
                }
            }
        };
        Self {
            front: Some(front),
            ..*self
        }
    }

    /// Unit camera axes `(right, up, forward)` in world coordinates; forward
    /// points from the camera towards the scene.
    fn basis(&self, bounding_box: ([f64; 3], [f64; 3])) -> [[f64; 3]; 3] {
        let resolved = self.resolved(bounding_box);
        let up = self.up.unit();
        let front = resolved.front.unwrap_or(Axis::Z).unit();
        let side = cross(up, front);
        let (az, el) = (
            self.azimuth_deg.to_radians(),
            self.elevation_deg.clamp(-89.0, 89.0).to_radians(),
        );
        let towards_camera: [f64; 3] = std::array::from_fn(|k| {
            el.cos() * (az.cos() * front[k] + az.sin() * side[k]) + el.sin() * up[k]
        });
        let forward = towards_camera.map(|c| -c);
        let right = normalised(cross(forward, up));
        let camera_up = cross(right, forward);
        [right, camera_up, forward]
    }
}

/// A camera framed on a point set: maps world points to pixel coordinates
/// (`x` right, `y` down, pixel `(i, j)` covering `[i, i + 1) × [j, j + 1)`)
/// and a view depth (distance along the view direction, larger is farther).
#[derive(Debug, Clone, PartialEq)]
pub struct Camera {
    eye: [f64; 3],
    axes: [[f64; 3]; 3],
    projection: Projection,
    /// Pixels per unit of projected coordinate.
    scale: f64,
    /// Projected coordinates that land on the viewport centre.
    projected_centre: [f64; 2],
    viewport_centre: [f64; 2],
}

/// Distance of a perspective camera from the bounding-box centre, in
/// bounding-sphere radii.
const PERSPECTIVE_DISTANCE: f64 = 3.0;

impl Camera {
    /// A camera looking at `points` from `view`, scaled and centred so that
    /// the projections of all points fit a `width × height` viewport with a
    /// margin of `margin × min(width, height)` pixels on every side.
    ///
    /// The camera looks at the centre of the points' bounding box; a
    /// perspective camera stands [`Projection::Perspective`]'s distance away,
    /// so every point is in front of it.
    ///
    /// # Panics
    /// If `points` is empty or the viewport is empty.
    pub fn framing(
        points: &[[f64; 3]],
        view: &ViewAngles,
        projection: Projection,
        width: usize,
        height: usize,
        margin: f64,
    ) -> Self {
        assert!(!points.is_empty(), "cannot frame an empty point set");
        assert!(width > 0 && height > 0, "the viewport must not be empty");
        let bounding_box = bounding_box(points);
        let (lo, hi) = bounding_box;
        let centre: [f64; 3] = std::array::from_fn(|k| 0.5 * (lo[k] + hi[k]));
        let radius = (0.5 * norm(sub(hi, lo))).max(f64::MIN_POSITIVE);
        let axes = view.basis(bounding_box);
        let distance = match projection {
            Projection::Perspective => PERSPECTIVE_DISTANCE * radius,
            Projection::Orthographic => 2.0 * radius,
        };
        let eye: [f64; 3] = std::array::from_fn(|k| centre[k] - distance * axes[2][k]);
        let mut camera = Self {
            eye,
            axes,
            projection,
            scale: 1.0,
            projected_centre: [0.0; 2],
            viewport_centre: [0.5 * width as f64, 0.5 * height as f64],
        };
        let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        for &p in points {
            let q = camera.projected(camera.to_view(sub(p, eye)));
            for k in 0..2 {
                min[k] = min[k].min(q[k]);
                max[k] = max[k].max(q[k]);
            }
        }
        let pad = 2.0 * margin.clamp(0.0, 0.45) * width.min(height) as f64;
        let fit = |pixels: usize, range: f64| {
            (pixels as f64 - pad).max(1.0) / range.max(f64::MIN_POSITIVE)
        };
        camera.scale = fit(width, max[0] - min[0]).min(fit(height, max[1] - min[1]));
        camera.projected_centre = [0.5 * (min[0] + max[0]), 0.5 * (min[1] + max[1])];
        camera
    }

    /// The projection in use.
    pub fn projection(&self) -> Projection {
        self.projection
    }

    /// A world direction in camera coordinates `(right, up, forward)`.
    pub fn to_view(&self, direction: [f64; 3]) -> [f64; 3] {
        self.axes.map(|axis| dot(axis, direction))
    }

    /// The pixel position `(x, y)` and view depth of world point `p`.
    pub fn project(&self, p: [f64; 3]) -> [f64; 3] {
        let v = self.to_view(sub(p, self.eye));
        let q = self.projected(v);
        [
            self.viewport_centre[0] + self.scale * (q[0] - self.projected_centre[0]),
            self.viewport_centre[1] - self.scale * (q[1] - self.projected_centre[1]),
            v[2],
        ]
    }

    /// Pixels per world unit, for a length perpendicular to the view
    /// direction at view depth `depth`.
    pub fn pixels_per_unit(&self, depth: f64) -> f64 {
        match self.projection {
            Projection::Perspective => self.scale / depth.max(f64::MIN_POSITIVE),
            Projection::Orthographic => self.scale,
        }
    }

    fn projected(&self, v: [f64; 3]) -> [f64; 2] {
        match self.projection {
            Projection::Perspective => {
                let z = v[2].max(f64::MIN_POSITIVE);
                [v[0] / z, v[1] / z]
            }
            Projection::Orthographic => [v[0], v[1]],
        }
    }
}

/// Axis-aligned bounding box `(min, max)` of a non-empty point set.
pub(crate) fn bounding_box(points: &[[f64; 3]]) -> ([f64; 3], [f64; 3]) {
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}

fn normalised(a: [f64; 3]) -> [f64; 3] {
    let n = norm(a);
    if n > 0.0 { a.map(|c| c / n) } else { a }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOX: ([f64; 3], [f64; 3]) = ([-1.0, -2.0, -0.5], [1.0, 2.0, 0.5]);

    #[test]
    fn automatic_front_is_the_thinner_horizontal_axis() {
        let view = ViewAngles::default().resolved(BOX);
        assert_eq!(view.front, Some(Axis::Z));
        let wide_in_z = ([-0.5, -2.0, -1.0], [0.5, 2.0, 1.0]);
        assert_eq!(
            ViewAngles::default().resolved(wide_in_z).front,
            Some(Axis::X)
        );
        // A front equal to up is ignored.
        let same = ViewAngles {
            front: Some(Axis::Y),
            ..ViewAngles::default()
        };
        assert_eq!(same.resolved(BOX).front, Some(Axis::Z));
    }

    #[test]
    fn front_view_is_the_usual_right_handed_camera() {
        let view = ViewAngles {
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
            ..ViewAngles::default()
        };
        let [right, up, forward] = view.basis(BOX);
        let close = |a: [f64; 3], b: [f64; 3]| norm(sub(a, b)) < 1e-12;
        assert!(close(right, [1.0, 0.0, 0.0]), "{right:?}");
        assert!(close(up, [0.0, 1.0, 0.0]), "{up:?}");
        assert!(close(forward, [0.0, 0.0, -1.0]), "{forward:?}");
    }

    #[test]
    fn straight_down_view_stays_finite() {
        let view = ViewAngles {
            elevation_deg: 90.0,
            ..ViewAngles::default()
        };
        let axes = view.basis(BOX);
        for axis in axes {
            assert!((norm(axis) - 1.0).abs() < 1e-9, "{axes:?}");
        }
    }

    #[test]
    fn framing_fits_all_points_inside_the_margin() {
        let points: Vec<[f64; 3]> = (0..50)
            .map(|i| {
                let t = f64::from(i) * 0.37;
                [t.cos() * 3.0, t.sin(), (2.0 * t).cos() * 0.5]
            })
            .collect();
        for projection in [Projection::Perspective, Projection::Orthographic] {
            let camera =
                Camera::framing(&points, &ViewAngles::default(), projection, 200, 100, 0.1);
            let (mut min, mut max) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
            for &p in &points {
                let q = camera.project(p);
                assert!(q[2] > 0.0, "point behind the camera");
                for k in 0..2 {
                    min[k] = min[k].min(q[k]);
                    max[k] = max[k].max(q[k]);
                }
            }
            // 10 pixels of margin; one of the two directions fills exactly.
            let tol = 1e-9;
            assert!(
                min[0] >= 10.0 - tol && max[0] <= 190.0 + tol,
                "{min:?} {max:?}"
            );
            assert!(
                min[1] >= 10.0 - tol && max[1] <= 90.0 + tol,
                "{min:?} {max:?}"
            );
            let filled =
                (max[0] - min[0] - 180.0).abs() < 1e-6 || (max[1] - min[1] - 80.0).abs() < 1e-6;
            assert!(filled, "{min:?} {max:?}");
        }
    }
}
