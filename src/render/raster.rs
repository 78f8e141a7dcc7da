//! Z-buffer rasterisation of triangles and sphere impostors.

use super::Image;
use super::Projection;

/// A colour buffer with a depth buffer, in which triangles and spheres are
/// drawn with a depth test (smaller view depth wins).
///
/// Pixel `(x, y)` covers `[x, x + 1) × [y, y + 1)` and is sampled at its
/// centre; `y` grows downwards. Colours are linear RGB in `[0, 1]`.
#[derive(Debug, Clone)]
pub struct Framebuffer {
    width: usize,
    height: usize,
    colour: Vec<[f32; 3]>,
    depth: Vec<f32>,
}

impl Framebuffer {
    /// A `width × height` buffer filled with `background` at infinite depth.
    pub fn new(width: usize, height: usize, background: [f32; 3]) -> Self {
        Self {
            width,
            height,
            colour: vec![background; width * height],
            depth: vec![f32::INFINITY; width * height],
        }
    }

    /// Rasterises a triangle given its corners as `(x, y, view depth)` from
    /// `Camera::project`.
    ///
    /// Pixels whose centre lies inside the triangle (shared edges follow the
    /// top-left rule, so two triangles sharing an edge cover each pixel once)
    /// and whose interpolated depth is smaller than the stored one get the
    /// colour `shade(weights)`, where `weights` are the barycentric weights of
    /// the corners at that point of the 3-D triangle: perspective-correct for
    /// [`Projection::Perspective`] (screen-space weights divided by depth and
    /// renormalised), screen-space for [`Projection::Orthographic`]. Both
    /// windings are drawn; degenerate triangles draw nothing.
    pub fn fill_triangle(
        &mut self,
        corners: [[f64; 3]; 3],
        projection: Projection,
        mut shade: impl FnMut([f64; 3]) -> [f32; 3],
    ) {
        // Orient counter-clockwise in the edge-function sense (positive area),
        // remembering which corner is which.
        let mut order = [0, 1, 2];
        let mut area = edge(corners[0], corners[1], corners[2]);
        if area < 0.0 {
            order = [0, 2, 1];
            area = -area;
        }
        if area.is_nan() || area <= 0.0 || area.is_infinite() {
            return;
        }
        let v = order.map(|i| corners[i]);
        let xmin = v[0][0].min(v[1][0]).min(v[2][0]);
        let xmax = v[0][0].max(v[1][0]).max(v[2][0]);
        let ymin = v[0][1].min(v[1][1]).min(v[2][1]);
        let ymax = v[0][1].max(v[1][1]).max(v[2][1]);
        let (Some((x0, x1)), Some((y0, y1))) = (
            pixel_span(xmin, xmax, self.width),
            pixel_span(ymin, ymax, self.height),
        ) else {
            return;
        };
        // Edge k is opposite corner k: its function is corner k's weight.
        let edges = [(v[1], v[2]), (v[2], v[0]), (v[0], v[1])];
        let top_left = edges.map(|(a, b)| {
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            dy < 0.0 || (dy == 0.0 && dx > 0.0)
        });
        // edge(a, b, p) = ea px + eb py + ec, evaluated directly per pixel
        // (no incremental drift, so ties on shared edges stay exact).
        let coefficients = edges.map(|(a, b)| {
            let (ea, eb) = (a[1] - b[1], b[0] - a[0]);
            (ea, eb, -(ea * a[0] + eb * a[1]))
        });
        let inverse_area = 1.0 / area;
        let inverse_depth = v.map(|c| 1.0 / c[2].max(f64::MIN_POSITIVE));
        for y in y0..=y1 {
            let py = y as f64 + 0.5;
            let row_terms = coefficients.map(|(_, eb, ec)| eb * py + ec);
            let row = y * self.width;
            let mut entered = false;
            for x in x0..=x1 {
                let px = x as f64 + 0.5;
                let e = [0, 1, 2].map(|k| coefficients[k].0 * px + row_terms[k]);
                let inside = (0..3).all(|k| e[k] > 0.0 || (e[k] == 0.0 && top_left[k]));
                if !inside {
                    if entered {
                        break; // a triangle meets a row in one interval
                    }
                    continue;
                }
                entered = true;
                let b = e.map(|w| w * inverse_area);
                let (depth, weights) = match projection {
                    Projection::Orthographic => {
                        (b[0] * v[0][2] + b[1] * v[1][2] + b[2] * v[2][2], b)
                    }
                    Projection::Perspective => {
                        let w = [0, 1, 2].map(|k| b[k] * inverse_depth[k]);
                        let sum = w[0] + w[1] + w[2];
                        (1.0 / sum, w.map(|c| c / sum))
                    }
                };
                let index = row + x;
                let depth = depth as f32;
                if depth < self.depth[index] {
                    self.depth[index] = depth;
                    // Back to the caller's corner order.
                    let mut original = [0.0; 3];
                    for k in 0..3 {
                        original[order[k]] = weights[k];
                    }
                    self.colour[index] = shade(original);
                }
            }
        }
    }

    /// Draws a sphere impostor: the disk of radius `radius_px` pixels around
    /// `centre = (x, y, view depth)`, each pixel at the depth of the sphere's
    /// front surface (`depth - radius_depth × n_z`).
    ///
    /// A pixel is drawn if that depth minus `depth_bias` is smaller than the
    /// stored depth, so a sphere sitting on a surface shows its whole disk
    /// wherever its centre is visible. `shade` receives the sphere's unit
    /// normal in camera coordinates `(right, up, towards the camera)` and the
    /// distance from the centre as a fraction of the radius.
    pub fn fill_sphere(
        &mut self,
        centre: [f64; 3],
        radius_px: f64,
        radius_depth: f64,
        depth_bias: f64,
        mut shade: impl FnMut([f64; 3], f64) -> [f32; 3],
    ) {
        if radius_px.is_nan() || radius_px <= 0.0 || !centre.iter().all(|c| c.is_finite()) {
            return;
        }
        let (Some((x0, x1)), Some((y0, y1))) = (
            pixel_span(centre[0] - radius_px, centre[0] + radius_px, self.width),
            pixel_span(centre[1] - radius_px, centre[1] + radius_px, self.height),
        ) else {
            return;
        };
        for y in y0..=y1 {
            let dy = (y as f64 + 0.5 - centre[1]) / radius_px;
            for x in x0..=x1 {
                let dx = (x as f64 + 0.5 - centre[0]) / radius_px;
                let r2 = dx * dx + dy * dy;
                if r2 > 1.0 {
                    continue;
                }
                let nz = (1.0 - r2).sqrt();
                let depth = centre[2] - radius_depth * nz;
                let index = y * self.width + x;
                if ((depth - depth_bias) as f32) < self.depth[index] {
                    self.depth[index] = self.depth[index].min(depth as f32);
                    self.colour[index] = shade([dx, -dy, nz], r2.sqrt());
                }
            }
        }
    }

    /// The image this buffer shows, shrunk by `factor` in each direction by
    /// averaging `factor × factor` blocks (the supersampling resolve).
    ///
    /// # Panics
    /// If `factor` is zero or does not divide both sides.
    pub fn downsample(&self, factor: usize) -> Image {
        assert!(
            factor > 0 && self.width.is_multiple_of(factor) && self.height.is_multiple_of(factor),
            "the supersampling factor must divide the buffer size"
        );
        let (width, height) = (self.width / factor, self.height / factor);
        let mut image = Image::new(width, height, [255; 3]);
        let norm = 1.0 / (factor * factor) as f32;
        for y in 0..height {
            for x in 0..width {
                let mut sum = [0.0f32; 3];
                for sy in 0..factor {
                    let row = (y * factor + sy) * self.width + x * factor;
                    for c in &self.colour[row..row + factor] {
                        for k in 0..3 {
                            sum[k] += c[k];
                        }
                    }
                }
                image.set(x, y, sum.map(|s| to_byte(s * norm)));
            }
        }
        image
    }
}

/// Twice the signed area of `(a, b, p)` in the plane: positive when `p` is on
/// the left of `a -> b` (in a y-up frame).
fn edge(a: [f64; 3], b: [f64; 3], p: [f64; 3]) -> f64 {
    (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
}

/// The pixels whose centres may lie in `[lo, hi]`, clipped to `0..n`.
fn pixel_span(lo: f64, hi: f64, n: usize) -> Option<(usize, usize)> {
    if !(lo.is_finite() && hi.is_finite()) || n == 0 {
        return None;
    }
    let first = (lo - 0.5).ceil().max(0.0);
    let last = (hi - 0.5).floor().min(n as f64 - 1.0);
    (first <= last).then_some((first as usize, last as usize))
}

/// A `[0, 1]` channel as a byte, rounded.
pub(crate) fn to_byte(c: f32) -> u8 {
    (c.clamp(0.0, 1.0) * 255.0).round() as u8
}

#[cfg(test)]
mod tests {
    use super::*;

    const WHITE: [f32; 3] = [1.0; 3];
    const RED: [f32; 3] = [1.0, 0.0, 0.0];
    const GREEN: [f32; 3] = [0.0, 1.0, 0.0];

    impl Framebuffer {
        fn colour(&self, x: usize, y: usize) -> [f32; 3] {
            self.colour[y * self.width + x]
        }
    }

    fn count(buffer: &Framebuffer, colour: [f32; 3]) -> usize {
        buffer.colour.iter().filter(|&&c| c == colour).count()
    }

    #[test]
    fn right_triangle_covers_its_area() {
        // Legs of 100 pixels: area 5000, hypotenuse through pixel centres.
        let mut buffer = Framebuffer::new(128, 128, WHITE);
        let corners = [[10.0, 10.0, 1.0], [110.0, 10.0, 1.0], [10.0, 110.0, 1.0]];
        buffer.fill_triangle(corners, Projection::Orthographic, |_| RED);
        let covered = count(&buffer, RED) as f64;
        // Pixels along the edges are in or out: at most the perimeter.
        let perimeter = 200.0 + 100.0 * 2f64.sqrt();
        assert!((covered - 5000.0).abs() <= perimeter, "{covered}");
        // The exact count under the top-left rule: the 100 pixels whose
        // centres lie on the hypotenuse (a right edge) are excluded.
        assert_eq!(covered, 4950.0);
    }

    #[test]
    fn shared_edge_pixels_are_drawn_exactly_once() {
        // A 48 x 48 square split along its diagonal, which passes through
        // pixel centres. The second triangle is nearer, so a doubly covered
        // pixel would be shaded twice.
        let mut buffer = Framebuffer::new(64, 64, WHITE);
        let (a, b, c, d) = ([8.0, 8.0], [56.0, 8.0], [56.0, 56.0], [8.0, 56.0]);
        let mut shaded = 0;
        for (triangle, z) in [([a, b, c], 2.0), ([a, c, d], 1.0)] {
            let corners = triangle.map(|p: [f64; 2]| [p[0], p[1], z]);
            buffer.fill_triangle(corners, Projection::Orthographic, |_| {
                shaded += 1;
                RED
            });
        }
        assert_eq!(shaded, 48 * 48);
        assert_eq!(count(&buffer, RED), 48 * 48);
    }

    #[test]
    fn nearer_triangle_hides_farther_one_in_either_order() {
        let far = [[0.0, 0.0, 5.0], [40.0, 0.0, 5.0], [0.0, 40.0, 5.0]];
        let near = [[0.0, 0.0, 2.0], [40.0, 0.0, 2.0], [0.0, 40.0, 2.0]];
        for (first, second) in [((far, RED), (near, GREEN)), ((near, GREEN), (far, RED))] {
            let mut buffer = Framebuffer::new(40, 40, WHITE);
            for (corners, colour) in [first, second] {
                buffer.fill_triangle(corners, Projection::Perspective, |_| colour);
            }
            assert_eq!(count(&buffer, RED), 0);
            assert_eq!(buffer.colour(5, 5), GREEN);
        }
    }

    #[test]
    fn depth_test_between_crossing_triangles() {
        // Triangle A tilts from depth 1 (left) to 3 (right); B is flat at 2.
        let a = [[0.0, 0.0, 1.0], [100.0, 0.0, 3.0], [0.0, 100.0, 1.0]];
        let b = [[0.0, 0.0, 2.0], [100.0, 0.0, 2.0], [0.0, 100.0, 2.0]];
        let mut buffer = Framebuffer::new(100, 100, WHITE);
        buffer.fill_triangle(a, Projection::Orthographic, |_| RED);
        buffer.fill_triangle(b, Projection::Orthographic, |_| GREEN);
        assert_eq!(buffer.colour(20, 10), RED);
        assert_eq!(buffer.colour(80, 10), GREEN);
    }

    #[test]
    fn weights_at_the_centroid_are_a_third_each() {
        let corners = [[10.0, 10.0, 1.0], [100.0, 20.0, 1.0], [40.0, 90.0, 1.0]];
        let centroid = [50.0, 40.0];
        let colours = [[1.0f32, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];
        for projection in [Projection::Orthographic, Projection::Perspective] {
            let mut buffer = Framebuffer::new(120, 120, WHITE);
            buffer.fill_triangle(corners, projection, |w| {
                std::array::from_fn(|k| (0..3).map(|i| w[i] as f32 * colours[i][k]).sum())
            });
            // The sampled centre is half a pixel from the centroid: each
            // weight moves by at most |grad w| * 0.71 pixels.
            let c = buffer.colour(centroid[0] as usize, centroid[1] as usize);
            for k in 0..3 {
                assert!((c[k] - 1.0 / 3.0).abs() < 0.02, "{projection:?}: {c:?}");
            }
        }
    }

    #[test]
    fn perspective_weights_are_corrected_by_depth() {
        // Corner 0 at depth 1, corners 1 and 2 at depth 3: at the screen
        // centroid the 3-D weights are proportional to 1/z: (3/5, 1/5, 1/5).
        let corners = [[10.0, 10.0, 1.0], [100.0, 20.0, 3.0], [40.0, 90.0, 3.0]];
        let mut buffer = Framebuffer::new(120, 120, WHITE);
        buffer.fill_triangle(corners, Projection::Perspective, |w| w.map(|c| c as f32));
        let c = buffer.colour(50, 40);
        for (k, expected) in [0.6, 0.2, 0.2].into_iter().enumerate() {
            assert!((f64::from(c[k]) - expected).abs() < 0.02, "{c:?}");
        }
    }

    #[test]
    fn sphere_is_a_disk_of_its_radius_and_respects_depth() {
        let mut buffer = Framebuffer::new(100, 100, WHITE);
        buffer.fill_sphere([50.0, 50.0, 10.0], 20.0, 1.0, 0.0, |_, _| RED);
        let area = count(&buffer, RED) as f64;
        let expected = std::f64::consts::PI * 400.0;
        assert!(
            (area - expected).abs() <= 2.0 * std::f64::consts::PI * 20.0,
            "{area}"
        );
        // A sphere behind it by more than its radius is hidden where they overlap.
        buffer.fill_sphere([60.0, 50.0, 13.0], 20.0, 1.0, 0.0, |_, _| GREEN);
        assert_eq!(buffer.colour(50, 50), RED);
        assert_eq!(buffer.colour(79, 50), GREEN);
    }

    #[test]
    fn sphere_on_a_surface_shows_within_the_bias() {
        let mut buffer = Framebuffer::new(64, 64, WHITE);
        let plane = [[0.0, 0.0, 5.0], [64.0, 0.0, 5.0], [0.0, 64.0, 5.0]];
        buffer.fill_triangle(plane, Projection::Orthographic, |_| RED);
        // Centre on the plane: the rim is at the plane's depth.
        buffer.fill_sphere([10.0, 10.0, 5.0], 5.0, 0.5, 0.0, |_, _| GREEN);
        let without_bias = count(&buffer, GREEN);
        buffer.fill_sphere([10.0, 10.0, 5.0], 5.0, 0.5, 0.25, |_, _| GREEN);
        let with_bias = count(&buffer, GREEN);
        assert!(without_bias > 0 && with_bias >= without_bias);
        // A sphere under the surface by more than radius + bias is hidden.
        buffer.fill_sphere([30.0, 30.0, 6.0], 5.0, 0.5, 0.25, |_, _| GREEN);
        assert_eq!(buffer.colour(30, 30), RED);
    }

    #[test]
    fn downsample_averages_blocks() {
        let mut buffer = Framebuffer::new(4, 2, [0.0; 3]);
        buffer.colour[0] = [1.0; 3];
        buffer.colour[1] = [1.0; 3];
        let image = buffer.downsample(2);
        assert_eq!((image.width(), image.height()), (2, 1));
        assert_eq!(image.pixel(0, 0), [128; 3]);
        assert_eq!(image.pixel(1, 0), [0; 3]);
    }
}
