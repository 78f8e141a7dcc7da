//! Shaded pictures of coloured meshes and of source/target pairs.

use shape_features::TriMesh;

use super::Image;
use super::camera::{Camera, Projection, ViewAngles, bounding_box};
use super::colour::{Colour, marker_colours, position_colours, transfer_colours};
use super::raster::Framebuffer;

/// How a picture is made. Plain fields, [`Default`] for the usual choices.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderOptions {
    /// Width of the whole picture in pixels (for [`render_pair`]: both shapes).
    pub width: usize,
    /// Height of the picture in pixels.
    pub height: usize,
    /// Perspective or orthographic projection.
    pub projection: Projection,
    /// The view direction.
    pub view: ViewAngles,
    /// Supersampling factor per side for anti-aliasing (1: none; 2: four
    /// samples per pixel).
    pub supersample: usize,
    /// Share of the light that does not depend on the surface orientation,
    /// in `[0, 1]`; the rest is Lambertian from a headlight.
    pub ambient: f64,
    /// Radius of marker spheres as a fraction of the mesh's bounding-box
    /// diagonal.
    pub marker_radius: f64,
    /// Empty border around each shape as a fraction of the smaller side of
    /// its viewport.
    pub margin: f64,
}

impl Default for RenderOptions {
    /// 1200 x 600 pixels, perspective, the [`ViewAngles`] default three-quarter
    /// view, 2x supersampling, 30% ambient light, markers of 1.2% of the
    /// diagonal, 4% margin.
    fn default() -> Self {
        Self {
            width: 1200,
            height: 600,
            projection: Projection::Perspective,
            view: ViewAngles::default(),
            supersample: 2,
            ambient: 0.3,
            marker_radius: 0.012,
            margin: 0.04,
        }
    }
}

/// A dot drawn as a shaded sphere (with a dark rim) at a point of the mesh.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Marker {
    /// Centre in the mesh's coordinates.
    pub position: [f64; 3],
    /// Fill colour.
    pub colour: Colour,
}

/// Colours of a source/target pair: the source coloured by position
/// ([`position_colours`]), the target by the source's colours carried over by
/// `p2p_12` ([`transfer_colours`]).
///
/// # Panics
/// As [`transfer_colours`]: if `p2p_12.len() != source.n_vertices()` or an
/// entry is not a vertex of `target`.
pub fn pair_colours(
    source: &TriMesh,
    target: &TriMesh,
    p2p_12: &[usize],
) -> (Vec<Colour>, Vec<Colour>) {
    assert_eq!(
        p2p_12.len(),
        source.n_vertices(),
        "p2p_12 needs one entry per source vertex"
    );
    let source_colours = position_colours(source);
    let target_colours = transfer_colours(target, p2p_12, &source_colours);
    (source_colours, target_colours)
}

/// Source and target side by side in one `options.width × options.height`
/// picture on white, each framed to its own extent in its half and seen from
/// the same direction (the source's [`ViewAngles::resolved`] view).
///
/// The two halves are rendered in parallel (rayon). Colours are
/// [`pair_colours`]; each sparse correspondence
/// `(source_vertex, target_vertex)` is a pair of dots of one colour
/// ([`marker_colours`]), on the source and on the target.
///
/// # Panics
/// If `p2p_12.len() != source.n_vertices()`, an id in `p2p_12` or `sparse`
/// is out of range, or the picture is narrower than 2 pixels (see also
/// [`render_mesh`]).
pub fn render_pair(
    source: &TriMesh,
    target: &TriMesh,
    p2p_12: &[usize],
    sparse: &[(usize, usize)],
    options: &RenderOptions,
) -> Image {
    assert!(
        options.width >= 2,
        "a pair needs a picture at least 2 pixels wide"
    );
    assert_eq!(
        p2p_12.len(),
        source.n_vertices(),
        "p2p_12 needs one entry per source vertex"
    );
    let palette = marker_colours(sparse.len());
    let markers = |mesh: &TriMesh, pick: fn(&(usize, usize)) -> usize| -> Vec<Marker> {
        sparse
            .iter()
            .zip(&palette)
            .map(|(pair, &colour)| {
                let v = pick(pair);
                assert!(
                    v < mesh.n_vertices(),
                    "sparse correspondence vertex {v} out of range"
                );
                Marker {
                    position: mesh.vertices()[v],
                    colour,
                }
            })
            .collect()
    };
    let left_width = options.width / 2;
    let view = options.view.resolved(source.bounding_box());
    let half = |width| RenderOptions {
        width,
        view,
        ..options.clone()
    };
    let (source_markers, target_markers) = (markers(source, |p| p.0), markers(target, |p| p.1));
    let (left_options, right_options) = (half(left_width), half(options.width - left_width));
    let source_colours = position_colours(source);
    // The halves are independent once the source colours are known: the
    // target's colour transfer and rendering run beside the source's.
    let (left, right) = rayon::join(
        || render_mesh(source, &source_colours, &source_markers, &left_options),
        || {
            let target_colours = transfer_colours(target, p2p_12, &source_colours);
            render_mesh(target, &target_colours, &target_markers, &right_options)
        },
    );
    let mut image = Image::new(options.width, options.height, [255; 3]);
    image.paste(&left, 0, 0);
    image.paste(&right, left_width, 0);
    image
}

/// A shaded picture of `mesh` with per-vertex `colours`, on white.
///
/// The camera ([`Camera::framing`]) looks from `options.view` and frames the
/// mesh. Triangles are z-buffered; colour and vertex normal are interpolated
/// barycentrically (perspective-correct) and lit by a headlight: `colour ×
/// (ambient + (1 − ambient) |n · l|)`. The absolute value is two-sided
/// lighting, so the inside of an open mesh is lit like its outside. Markers
/// are spheres of radius `options.marker_radius ×` the bounding-box diagonal,
/// depth-tested against the surface with a bias of half their radius, so a
/// dot on the visible side shows in full and one on the far side stays
/// hidden.
///
/// Complexity: O(F + pixels covered), single-threaded.
///
/// # Panics
/// If `colours.len() != mesh.n_vertices()`, the picture is empty or
/// `options.supersample` is zero.
pub fn render_mesh(
    mesh: &TriMesh,
    colours: &[Colour],
    markers: &[Marker],
    options: &RenderOptions,
) -> Image {
    assert_eq!(
        colours.len(),
        mesh.n_vertices(),
        "one colour per vertex is needed"
    );
    assert!(
        options.supersample > 0,
        "the supersampling factor must be positive"
    );
    let factor = options.supersample;
    let (width, height) = (options.width * factor, options.height * factor);
    let vertices = mesh.vertices();
    let view = options.view.resolved(bounding_box(vertices));
    let camera = Camera::framing(
        vertices,
        &view,
        options.projection,
        width,
        height,
        options.margin,
    );
    let projection = camera.projection();
    let screen: Vec<[f64; 3]> = vertices.iter().map(|&p| camera.project(p)).collect();
    let normals: Vec<[f64; 3]> = mesh
        .vertex_normals()
        .into_iter()
        .map(|n| camera.to_view(n))
        .collect();
    let albedo: Vec<[f32; 3]> = colours.iter().map(|c| c.map(|x| x as f32)).collect();
    let ambient = options.ambient.clamp(0.0, 1.0);
    let lit = |colour: [f32; 3], lambert: f64| {
        let light = (ambient + (1.0 - ambient) * lambert.clamp(0.0, 1.0)) as f32;
        colour.map(|c| c * light)
    };
    let mut buffer = Framebuffer::new(width, height, [1.0; 3]);
    for face in mesh.faces() {
        let corners = face.map(|v| screen[v]);
        let n = face.map(|v| normals[v]);
        let c = face.map(|v| albedo[v]);
        buffer.fill_triangle(corners, projection, |w| {
            // The headlight shines along the view direction (0, 0, 1).
            let normal: [f64; 3] =
                std::array::from_fn(|k| w[0] * n[0][k] + w[1] * n[1][k] + w[2] * n[2][k]);
            let length = shape_features::vec3::norm(normal);
            let lambert = if length > 0.0 {
                (normal[2] / length).abs()
            } else {
                1.0
            };
            let colour = std::array::from_fn(|k| {
                w[0] as f32 * c[0][k] + w[1] as f32 * c[1][k] + w[2] as f32 * c[2][k]
            });
            lit(colour, lambert)
        });
    }
    let radius = options.marker_radius.max(0.0) * mesh.bounding_box_diagonal();
    for marker in markers {
        let centre = camera.project(marker.position);
        if centre[2].is_nan() || centre[2] <= radius {
            continue; // behind or around the camera
        }
        let colour = marker.colour.map(|x| x as f32);
        buffer.fill_sphere(
            centre,
            radius * camera.pixels_per_unit(centre[2]),
            radius,
            0.5 * radius,
            |normal, r| {
                if r > RIM {
                    [0.08; 3]
                } else {
                    lit(colour, normal[2])
                }
            },
        );
    }
    buffer.downsample(factor)
}

/// Markers have a dark rim beyond this fraction of their radius.
const RIM: f64 = 0.78;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::Axis;
    use shape_features::{grid, icosphere};

    fn white(image: &Image) -> usize {
        (0..image.height())
            .flat_map(|y| (0..image.width()).map(move |x| (x, y)))
            .filter(|&(x, y)| image.pixel(x, y) == [255; 3])
            .count()
    }

    fn front_view() -> ViewAngles {
        ViewAngles {
            up: Axis::Y,
            front: Some(Axis::Z),
            azimuth_deg: 0.0,
            elevation_deg: 0.0,
        }
    }

    #[test]
    fn orthographic_sphere_is_a_disk_of_the_framed_radius() {
        let sphere = icosphere(4);
        let colours = vec![[0.8, 0.2, 0.2]; sphere.n_vertices()];
        let options = RenderOptions {
            width: 240,
            height: 200,
            projection: Projection::Orthographic,
            view: front_view(),
            supersample: 1,
            margin: 0.1,
            ..RenderOptions::default()
        };
        let image = render_mesh(&sphere, &colours, &[], &options);
        // The silhouette spans 200 - 2 * 20 = 160 pixels: radius 80.
        let r = 80.0;
        let covered = (image.width() * image.height() - white(&image)) as f64;
        let expected = std::f64::consts::PI * r * r;
        assert!(
            (covered - expected).abs() <= 2.0 * std::f64::consts::PI * r,
            "{covered} vs {expected}"
        );
        // Centred in the viewport, white in the corners.
        assert_ne!(image.pixel(120, 100), [255; 3]);
        assert_ne!(image.pixel(120 - 75, 100), [255; 3]);
        assert_eq!(image.pixel(120 - 85, 100), [255; 3]);
        assert_eq!(image.pixel(2, 2), [255; 3]);
    }

    #[test]
    fn headlight_shading_is_brightest_at_the_centre() {
        let sphere = icosphere(4);
        let colours = vec![[1.0; 3]; sphere.n_vertices()];
        let options = RenderOptions {
            width: 200,
            height: 200,
            view: front_view(),
            ..RenderOptions::default()
        };
        let image = render_mesh(&sphere, &colours, &[], &options);
        // The silhouette has a radius of about 92 pixels.
        let centre = image.pixel(100, 100)[0];
        let edge = image.pixel(100 + 88, 100)[0];
        assert!(centre >= 250, "{centre}");
        // Near the silhouette only the ambient share (0.3 x 255) and a little more remain.
        assert!((76..170).contains(&edge), "{edge}");
    }

    #[test]
    fn open_mesh_is_lit_from_both_sides() {
        let plane = grid(4, 4, 1.0, 1.0);
        let colours = vec![[0.5, 0.5, 1.0]; plane.n_vertices()];
        for azimuth_deg in [0.0, 180.0] {
            let options = RenderOptions {
                width: 100,
                height: 100,
                projection: Projection::Orthographic,
                view: ViewAngles {
                    azimuth_deg,
                    ..front_view()
                },
                supersample: 1,
                ..RenderOptions::default()
            };
            let image = render_mesh(&plane, &colours, &[], &options);
            // Facing the headlight from either side: fully lit.
            let p = image.pixel(50, 50);
            assert!(p[2] == 255 && (127..=128).contains(&p[0]), "{p:?}");
            assert!(white(&image) < 100 * 100 / 2);
        }
    }

    #[test]
    fn visible_markers_show_and_hidden_ones_do_not() {
        let sphere = icosphere(3);
        let grey = vec![[0.5; 3]; sphere.n_vertices()];
        let front = Marker {
            position: [0.0, 0.0, 1.0],
            colour: [0.0, 0.0, 1.0],
        };
        let back = Marker {
            position: [0.0, 0.0, -1.0],
            colour: [1.0, 0.0, 0.0],
        };
        let options = RenderOptions {
            width: 200,
            height: 200,
            projection: Projection::Orthographic,
            view: front_view(),
            supersample: 1,
            marker_radius: 0.05,
            ..RenderOptions::default()
        };
        let image = render_mesh(&sphere, &grey, &[front, back], &options);
        let blue = |p: [u8; 3]| p[2] > 150 && p[0] < 60;
        let red = |p: [u8; 3]| p[0] > 150 && p[2] < 60;
        assert!(blue(image.pixel(100, 100)), "{:?}", image.pixel(100, 100));
        let pixels: Vec<[u8; 3]> = (0..200)
            .flat_map(|y| (0..200).map(move |x| (x, y)))
            .map(|(x, y)| image.pixel(x, y))
            .collect();
        assert!(!pixels.iter().any(|&p| red(p)));
        // Radius: 5% of the diagonal 2 sqrt(3) at 92 pixels per unit, the
        // fill inside the rim.
        let blue_count = pixels.iter().filter(|&&p| blue(p)).count() as f64;
        let r = 0.05 * 2.0 * 3f64.sqrt() * (200.0 - 16.0) / 2.0 * RIM;
        let expected = std::f64::consts::PI * r * r;
        assert!(
            (blue_count - expected).abs() < 2.0 * std::f64::consts::PI * r + 4.0,
            "{blue_count} vs {expected}"
        );
    }

    #[test]
    fn pair_has_both_shapes_side_by_side() {
        let sphere = icosphere(3);
        let identity: Vec<usize> = (0..sphere.n_vertices()).collect();
        let options = RenderOptions {
            width: 300,
            height: 120,
            ..RenderOptions::default()
        };
        let image = render_pair(&sphere, &sphere, &identity, &[(0, 0), (5, 5)], &options);
        assert_eq!((image.width(), image.height()), (300, 120));
        // Each half shows a shape at its centre; the same pixels in both.
        assert_ne!(image.pixel(75, 60), [255; 3]);
        assert_ne!(image.pixel(150 + 75, 60), [255; 3]);
        for y in 0..120 {
            for x in 0..150 {
                assert_eq!(image.pixel(x, y), image.pixel(x + 150, y), "({x}, {y})");
            }
        }
    }
}
