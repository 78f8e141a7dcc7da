//! Cumulative error curves as PNG images, in the style of the benchmark's
//! published figures (Kim et al. 2011, Fig. 9; Remil et al. 2018, Figs. 5-6).

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use plotters::prelude::*;
use plotters::style::FontStyle;

use super::error::BenchmarkError;
use super::evaluate::CURVE_MAX_ERROR;

/// Width and height in pixels of the images written by [`plot_cumulative_curves`].
pub const CURVE_PLOT_SIZE: (u32, u32) = (800, 600);

/// Font family under which the embedded DejaVu Sans is registered with plotters.
const FONT_FAMILY: &str = "sans-serif";

/// Registers DejaVu Sans (embedded by the `dejavu` crate) once per process,
/// so that text renders without system fonts.
fn register_embedded_font() -> bool {
    static REGISTERED: OnceLock<bool> = OnceLock::new();
    *REGISTERED.get_or_init(|| {
        plotters::style::register_font(FONT_FAMILY, FontStyle::Normal, dejavu::sans::regular())
            .is_ok()
    })
}

/// Draws cumulative error curves and writes them as a PNG.
///
/// x is the normalised geodesic error from 0 to 0.25, y the percentage of
/// correspondences with at most that error; one line per curve, with a
/// legend. The image is [`CURVE_PLOT_SIZE`] pixels, RGB, and written
/// atomically: to a temporary file in the same folder, then renamed over
/// `path`, so readers never see a partial image.
///
/// # Arguments
/// * `path` - the PNG to write (its folder must exist).
/// * `title` - the caption above the plot.
/// * `curves` - (legend name, points); each point is (threshold, fraction in
///   `[0, 1]`), for example [`SetSummary::cumulative_curve`](super::SetSummary).
///
/// # Errors
/// [`BenchmarkError::Plot`] if drawing or PNG encoding fails;
/// [`BenchmarkError::Io`] if the file cannot be written or renamed.
///
/// # Example
/// ```
/// use shape_corr::benchmark::plot_cumulative_curves;
/// let path = std::env::temp_dir().join(format!("doc-curves-{}.png", std::process::id()));
/// let curve: Vec<(f64, f64)> = (0..=10).map(|k| (0.025 * k as f64, k as f64 / 10.0)).collect();
/// plot_cumulative_curves(&path, "SCAPE", &[("ours".to_string(), curve)])?;
/// assert!(std::fs::read(&path)?.starts_with(b"\x89PNG"));
/// # std::fs::remove_file(&path)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub fn plot_cumulative_curves(
    path: &Path,
    title: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), BenchmarkError> {
    let plot_error = |message: String| BenchmarkError::Plot {
        path: path.to_path_buf(),
        message,
    };
    if !register_embedded_font() {
        return Err(plot_error(
            "the embedded font could not be registered".into(),
        ));
    }
    let (width, height) = CURVE_PLOT_SIZE;
    let mut pixels = vec![0_u8; width as usize * height as usize * 3];
    draw(&mut pixels, title, curves).map_err(plot_error)?;

    let temp = temp_path(path);
    let io_error = |p: &Path| {
        let p = p.to_path_buf();
        move |source| BenchmarkError::Io { path: p, source }
    };
    let written = (|| {
        let file = File::create(&temp).map_err(io_error(&temp))?;
        let mut encoder = png::Encoder::new(BufWriter::new(file), width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        let mut writer = encoder
            .write_header()
            .map_err(|e| plot_error(format!("png encoding: {e}")))?;
        writer
            .write_image_data(&pixels)
            .map_err(|e| plot_error(format!("png encoding: {e}")))?;
        writer.finish().map_err(|e| match e {
            png::EncodingError::IoError(source) => BenchmarkError::Io {
                path: temp.clone(),
                source,
            },
            other => plot_error(format!("png encoding: {other}")),
        })?;
        std::fs::rename(&temp, path).map_err(io_error(path))
    })();
    if written.is_err() {
        let _ = std::fs::remove_file(&temp);
    }
    written
}

/// A sibling of `path` for the atomic write: `.<name>.<pid>.tmp`.
fn temp_path(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map_or_else(|| "plot".into(), |n| n.to_string_lossy().into_owned());
    path.with_file_name(format!(".{name}.{}.tmp", std::process::id()))
}

/// Renders the chart into an RGB buffer of [`CURVE_PLOT_SIZE`].
fn draw(
    pixels: &mut [u8],
    title: &str,
    curves: &[(String, Vec<(f64, f64)>)],
) -> Result<(), String> {
    let root = BitMapBackend::with_buffer(pixels, CURVE_PLOT_SIZE).into_drawing_area();
    let e = |e: &dyn std::fmt::Display| e.to_string();
    root.fill(&WHITE).map_err(|x| e(&x))?;
    let mut chart = ChartBuilder::on(&root)
        .caption(title, (FONT_FAMILY, 26))
        .margin(20)
        .x_label_area_size(50)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..CURVE_MAX_ERROR, 0.0..100.0)
        .map_err(|x| e(&x))?;
    chart
        .configure_mesh()
        .x_desc("geodesic error")
        .y_desc("% correspondences")
        .label_style((FONT_FAMILY, 16))
        .axis_desc_style((FONT_FAMILY, 18))
        .x_label_formatter(&|x| format!("{x:.2}"))
        .y_label_formatter(&|y| format!("{y:.0}"))
        .draw()
        .map_err(|x| e(&x))?;
    for (i, (name, points)) in curves.iter().enumerate() {
        let color = Palette99::pick(i).to_rgba();
        chart
            .draw_series(LineSeries::new(
                points.iter().map(|&(t, f)| (t, 100.0 * f)),
                color.stroke_width(2),
            ))
            .map_err(|x| e(&x))?
            .label(name.as_str())
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
            });
    }
    if !curves.is_empty() {
        chart
            .configure_series_labels()
            .label_font((FONT_FAMILY, 16))
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|x| e(&x))?;
    }
    root.present().map_err(|x| e(&x))?;
    Ok(())
}
