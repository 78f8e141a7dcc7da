//! An RGB image and its PNG encoding.

use std::io::Write;
use std::path::Path;
use std::sync::atomic::{AtomicUsize, Ordering};

/// An 8-bit RGB image, row-major, `y` growing downwards.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Image {
    width: usize,
    height: usize,
    pixels: Vec<[u8; 3]>,
}

impl Image {
    /// A `width × height` image filled with `colour`.
    ///
    /// # Panics
    /// If either side is zero or larger than `u32::MAX` (PNG's limit).
    pub fn new(width: usize, height: usize, colour: [u8; 3]) -> Self {
        assert!(
            width > 0 && height > 0 && u32::try_from(width.max(height)).is_ok(),
            "image sides must be in 1..=u32::MAX"
        );
        Self {
            width,
            height,
            pixels: vec![colour; width * height],
        }
    }

    /// Width in pixels.
    #[allow(dead_code, reason = "API for callers of render_pair; tests use it")]
    pub fn width(&self) -> usize {
        self.width
    }

    /// Height in pixels.
    #[allow(dead_code, reason = "API for callers of render_pair; tests use it")]
    pub fn height(&self) -> usize {
        self.height
    }

    /// The colour of pixel `(x, y)`.
    ///
    /// # Panics
    /// If the pixel is outside the image.
    #[allow(dead_code, reason = "API for callers of render_pair; tests use it")]
    pub fn pixel(&self, x: usize, y: usize) -> [u8; 3] {
        assert!(x < self.width && y < self.height, "pixel outside the image");
        self.pixels[y * self.width + x]
    }

    /// Sets pixel `(x, y)`.
    ///
    /// # Panics
    /// If the pixel is outside the image.
    pub fn set(&mut self, x: usize, y: usize, colour: [u8; 3]) {
        assert!(x < self.width && y < self.height, "pixel outside the image");
        self.pixels[y * self.width + x] = colour;
    }

    /// Copies `other` into this image with its top-left corner at `(x, y)`;
    /// what falls outside is clipped.
    pub fn paste(&mut self, other: &Self, x: usize, y: usize) {
        let columns = other.width.min(self.width.saturating_sub(x));
        for row in 0..other.height.min(self.height.saturating_sub(y)) {
            let target = (y + row) * self.width + x;
            let source = row * other.width;
            self.pixels[target..target + columns]
                .copy_from_slice(&other.pixels[source..source + columns]);
        }
    }

    /// The image as a PNG file (8-bit RGB, adaptive filtering, balanced
    /// compression).
    ///
    /// # Errors
    /// The encoder's error; it does not fail for a valid image.
    pub fn png_bytes(&self) -> Result<Vec<u8>, png::EncodingError> {
        let mut bytes = Vec::new();
        let (width, height) = (self.width as u32, self.height as u32);
        let mut encoder = png::Encoder::new(&mut bytes, width, height);
        encoder.set_color(png::ColorType::Rgb);
        encoder.set_depth(png::BitDepth::Eight);
        encoder.set_compression(png::Compression::Balanced);
        let mut writer = encoder.write_header()?;
        writer.write_image_data(self.pixels.as_flattened())?;
        writer.finish()?;
        Ok(bytes)
    }

    /// Writes the image as a PNG file ([`Image::png_bytes`]), atomically:
    /// the data goes to a temporary file in the same directory, which is then
    /// renamed over `path`, so an interrupted run never leaves a truncated
    /// picture behind.
    ///
    /// # Errors
    /// The I/O error if the file cannot be written (the temporary file is
    /// removed).
    pub fn save_png(&self, path: impl AsRef<Path>) -> std::io::Result<()> {
        let bytes = self.png_bytes().map_err(std::io::Error::other)?;
        write_atomically(path.as_ref(), &bytes)
    }
}

/// Number of saves so far: with the process id, it makes temporary names
/// unique, so concurrent saves never share a file.
static SAVES: AtomicUsize = AtomicUsize::new(0);

/// Writes `bytes` to a temporary sibling of `path`, then renames it.
fn write_atomically(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    let name = path.file_name().ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "the path names no file")
    })?;
    let mut temporary_name = std::ffi::OsString::from(".");
    temporary_name.push(name);
    let save = SAVES.fetch_add(1, Ordering::Relaxed);
    temporary_name.push(format!(".tmp-{}-{save}", std::process::id()));
    let temporary = path.with_file_name(temporary_name);
    let result = std::fs::File::create(&temporary)
        .and_then(|mut file| {
            file.write_all(bytes)?;
            file.sync_all()
        })
        .and_then(|()| std::fs::rename(&temporary, path));
    if result.is_err() {
        let _ = std::fs::remove_file(&temporary);
    }
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn png_round_trip_and_atomic_save() {
        let mut image = Image::new(7, 3, [255, 255, 255]);
        image.set(6, 2, [1, 2, 3]);
        let path = std::env::temp_dir().join(format!("render-image-{}.png", std::process::id()));
        image.save_png(&path).unwrap();
        let decoder =
            png::Decoder::new(std::io::BufReader::new(std::fs::File::open(&path).unwrap()));
        let mut reader = decoder.read_info().unwrap();
        let mut data = vec![0; reader.output_buffer_size().unwrap()];
        let info = reader.next_frame(&mut data).unwrap();
        assert_eq!((info.width, info.height), (7, 3));
        assert_eq!(info.color_type, png::ColorType::Rgb);
        assert_eq!(&data[data.len() - 3..], &[1, 2, 3]);
        assert_eq!(&data[..3], &[255, 255, 255]);
        // No temporary file is left next to it.
        let leftovers = std::fs::read_dir(std::env::temp_dir())
            .unwrap()
            .filter_map(Result::ok)
            .filter(|e| {
                e.file_name()
                    .to_string_lossy()
                    .starts_with(&format!(".render-image-{}", std::process::id()))
            })
            .count();
        assert_eq!(leftovers, 0);
        std::fs::remove_file(&path).unwrap();
    }

    #[test]
    fn save_into_a_missing_directory_fails_cleanly() {
        let image = Image::new(2, 2, [0; 3]);
        let path = std::env::temp_dir()
            .join("render-no-such-dir-7f3a")
            .join("x.png");
        assert!(image.save_png(&path).is_err());
    }

    #[test]
    fn paste_clips_at_the_border() {
        let mut canvas = Image::new(4, 4, [0; 3]);
        let patch = Image::new(3, 3, [9; 3]);
        canvas.paste(&patch, 2, 2);
        assert_eq!(canvas.pixel(3, 3), [9; 3]);
        assert_eq!(canvas.pixel(1, 3), [0; 3]);
        assert_eq!(canvas.pixel(3, 1), [0; 3]);
    }
}
