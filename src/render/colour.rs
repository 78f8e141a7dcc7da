//! Per-vertex colours: position colouring of the source and its transfer to
//! the target through a point-to-point map.

use shape_features::{EdgeGeodesics, TriMesh};

/// An RGB colour with channels in `[0, 1]`.
pub type Colour = [f64; 3];

/// The colour given to target vertices that no coloured vertex can reach
/// (a component of the target that no source vertex maps into): mid grey.
pub const UNREACHED_COLOUR: Colour = [0.6, 0.6, 0.6];

/// Colours each vertex by its position: `x, y, z` normalised to the
/// bounding box become red, green, blue (the colouring of Remil et al.
/// 2018, Figure 12). A flat direction of the box gives 0.5 on that channel.
pub fn position_colours(mesh: &TriMesh) -> Vec<Colour> {
    let (lo, hi) = mesh.bounding_box();
    mesh.vertices()
        .iter()
        .map(|p| {
            std::array::from_fn(|k| {
                let extent = hi[k] - lo[k];
                if extent > 0.0 {
                    (p[k] - lo[k]) / extent
                } else {
                    0.5
                }
            })
        })
        .collect()
}

/// The target's colours carried over from the source by the map `p2p_12`
/// (`p2p_12[v1]` is the target vertex of source vertex `v1`, see
/// `docs/conventions.md`).
///
/// A target vertex hit by the map gets the mean colour of the source vertices
/// mapped to it. A vertex nobody maps to takes the colour of the nearest hit
/// vertex along the target's surface: a multi-source Dijkstra flood over the
/// edge graph (edge lengths in space) from all hit vertices, so holes in the
/// map's image are filled with the colours around them. Vertices that no hit
/// vertex reaches get [`UNREACHED_COLOUR`].
///
/// Complexity: O(n1 + F2 log n2).
///
/// # Panics
/// If `p2p_12.len() != source_colours.len()` or an entry of `p2p_12` is not a
/// vertex of `target`.
pub fn transfer_colours(
    target: &TriMesh,
    p2p_12: &[usize],
    source_colours: &[Colour],
) -> Vec<Colour> {
    assert_eq!(
        p2p_12.len(),
        source_colours.len(),
        "one target vertex per source colour is needed"
    );
    let n = target.n_vertices();
    let mut sum = vec![[0.0; 3]; n];
    let mut hits = vec![0usize; n];
    for (&v2, colour) in p2p_12.iter().zip(source_colours) {
        assert!(
            v2 < n,
            "target vertex {v2} out of range (the target has {n} vertices)"
        );
        for k in 0..3 {
            sum[v2][k] += colour[k];
        }
        hits[v2] += 1;
    }
    let mean = |v: usize| sum[v].map(|c| c / hits[v] as f64);
    if hits.iter().all(|&h| h > 0) {
        return (0..n).map(mean).collect();
    }
    // Flood: every vertex takes the colour of its nearest hit vertex.
    let hit: Vec<usize> = (0..n).filter(|&v| hits[v] > 0).collect();
    let (_, nearest) = EdgeGeodesics::new(target)
        .nearest_sources(&hit)
        .expect("the hit vertices are vertices of the target");
    nearest
        .iter()
        .map(|o| o.map_or(UNREACHED_COLOUR, |i| mean(hit[i])))
        .collect()
}

/// `n` distinct, saturated marker colours: hues spaced by the golden angle,
/// so that neighbours in the list differ strongly.
pub fn marker_colours(n: usize) -> Vec<Colour> {
    (0..n)
        .map(|i| {
            let hue = (i as f64 * 0.618_033_988_749_895 + 0.1).fract();
            hsv(hue, 0.85, 0.95)
        })
        .collect()
}

/// Colours as bytes (rounded, clamped to `[0, 1]`), e.g. for a PLY file.
pub fn colours_to_rgb8(colours: &[Colour]) -> Vec<[u8; 3]> {
    colours
        .iter()
        .map(|c| c.map(|channel| (channel.clamp(0.0, 1.0) * 255.0).round() as u8))
        .collect()
}

fn hsv(hue: f64, saturation: f64, value: f64) -> Colour {
    let h = hue * 6.0;
    let f = h.fract();
    let (p, q, t) = (
        value * (1.0 - saturation),
        value * (1.0 - saturation * f),
        value * (1.0 - saturation * (1.0 - f)),
    );
    match h as usize % 6 {
        0 => [value, t, p],
        1 => [q, value, p],
        2 => [p, value, t],
        3 => [p, q, value],
        4 => [t, p, value],
        _ => [value, p, q],
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use shape_features::{grid, icosphere};

    #[test]
    fn position_colours_span_the_unit_cube() {
        let sphere = icosphere(2);
        let colours = position_colours(&sphere);
        for k in 0..3 {
            let min = colours.iter().map(|c| c[k]).fold(f64::INFINITY, f64::min);
            let max = colours
                .iter()
                .map(|c| c[k])
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!((min, max), (0.0, 1.0));
        }
        // A flat grid (z = 0 everywhere) is 0.5 in blue.
        assert!(
            position_colours(&grid(3, 3, 1.0, 1.0))
                .iter()
                .all(|c| c[2] == 0.5)
        );
    }

    #[test]
    fn identity_map_carries_colours_unchanged() {
        let sphere = icosphere(2);
        let colours = position_colours(&sphere);
        let identity: Vec<usize> = (0..sphere.n_vertices()).collect();
        assert_eq!(transfer_colours(&sphere, &identity, &colours), colours);
    }

    #[test]
    fn hit_vertices_average_and_the_rest_take_the_nearest() {
        // A 1 x 10 strip of the grid: vertices along x at spacing 1.
        let strip = grid(10, 1, 10.0, 1.0);
        let n = strip.n_vertices();
        let xs: Vec<f64> = strip.vertices().iter().map(|p| p[0]).collect();
        let left = (0..n).find(|&v| xs[v] == 0.0).unwrap();
        let right = (0..n).find(|&v| xs[v] == 10.0).unwrap();
        let red = [1.0, 0.0, 0.0];
        let blue = [0.0, 0.0, 1.0];
        // Two source vertices land on `left` (red and blue), one on `right` (blue).
        let colours = transfer_colours(&strip, &[left, left, right], &[red, blue, blue]);
        assert_eq!(colours[left], [0.5, 0.0, 0.5]);
        assert_eq!(colours[right], blue);
        for v in 0..n {
            if xs[v] < 4.5 {
                assert_eq!(colours[v], [0.5, 0.0, 0.5], "vertex {v} at x = {}", xs[v]);
            } else if xs[v] > 5.5 {
                assert_eq!(colours[v], blue, "vertex {v} at x = {}", xs[v]);
            }
        }
    }

    #[test]
    fn flood_matches_brute_force_nearest_hit_vertex() {
        // Eight hit target vertices with distinct colours on an irregular
        // shape; every other vertex must take the colour of the hit vertex
        // nearest along the edge graph (compared with shape_features' own
        // Dijkstra, up to float ties).
        let figure = shape_features::articulated_figure(3, [0.3, -0.2, 0.5, 0.1, -0.4]);
        let hit: Vec<usize> = (0..8).map(|i| i * 77 + 5).collect();
        let colours: Vec<Colour> = (0..8).map(|i| [f64::from(i) / 8.0, 0.0, 1.0]).collect();
        let transferred = transfer_colours(&figure, &hit, &colours);
        let distances = shape_features::EdgeGeodesics::new(&figure)
            .distances_from_each(&hit)
            .unwrap();
        for v in 0..figure.n_vertices() {
            let nearest = distances.iter().map(|d| d[v]).fold(f64::INFINITY, f64::min);
            let owner = (0..8).find(|&i| colours[i] == transferred[v]).unwrap();
            assert!(distances[owner][v] <= nearest * (1.0 + 1e-12), "vertex {v}");
        }
    }

    #[test]
    fn unreachable_components_are_grey() {
        // Two disjoint triangles; the map only hits the first.
        let mesh = TriMesh::new(
            vec![
                [0.0, 0.0, 0.0],
                [1.0, 0.0, 0.0],
                [0.0, 1.0, 0.0],
                [5.0, 0.0, 0.0],
                [6.0, 0.0, 0.0],
                [5.0, 1.0, 0.0],
            ],
            vec![[0, 1, 2], [3, 4, 5]],
        )
        .unwrap();
        let colours = transfer_colours(&mesh, &[0], &[[1.0, 0.0, 0.0]]);
        assert_eq!(colours[2], [1.0, 0.0, 0.0]);
        assert_eq!(colours[4], UNREACHED_COLOUR);
    }

    #[test]
    fn marker_colours_are_distinct_and_saturated() {
        let bytes = colours_to_rgb8(&marker_colours(40));
        for (i, a) in bytes.iter().enumerate() {
            assert!(
                a.iter().max().unwrap() - a.iter().min().unwrap() > 150,
                "{a:?}"
            );
            for b in &bytes[..i] {
                assert_ne!(a, b);
            }
        }
    }
}
