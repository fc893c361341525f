//! Grey images: reading 8/16-bit grey PNG and TIFF (colour images are converted to luma) and
//! writing 8/16-bit grey PNG or TIFF, chosen by the file extension, atomically.
//!
//! Values are kept as `f64` grey levels of the file's bit depth (0..=255 or 0..=65535).

use std::io::Cursor;
use std::path::Path;

use image::{DynamicImage, ImageBuffer, ImageFormat, Luma};

use crate::atomic_file::write_atomic;
use crate::error::{Error, Result};

/// A grey image, row-major: `data[j * width + i]` is pixel column `i`, row `j`.
#[derive(Clone, Debug, PartialEq)]
pub struct GreyImage {
    pub width: usize,
    pub height: usize,
    pub data: Vec<f64>,
    /// The largest representable grey level (255 or 65535): the full range.
    pub max_value: f64,
}

impl GreyImage {
    /// An image filled with `value`.
    pub fn filled(width: usize, height: usize, value: f64, max_value: f64) -> Self {
        GreyImage {
            width,
            height,
            data: vec![value; width * height],
            max_value,
        }
    }
    #[inline]
    pub fn get(&self, i: usize, j: usize) -> f64 {
        self.data[j * self.width + i]
    }
}

/// Reads a grey PNG or TIFF (8 or 16 bit). Colour images are converted to luma (Rec. 709
/// weights, the `image` crate's conversion).
pub fn read_grey(path: &Path) -> Result<GreyImage> {
    let reader = image::ImageReader::open(path)
        .map_err(|e| Error::io(path, e))?
        .with_guessed_format()
        .map_err(|e| Error::io(path, e))?;
    let img = reader.decode().map_err(|e| {
        Error::input(format!(
            "{}: not a readable PNG/TIFF image: {e}",
            path.display()
        ))
    })?;
    let (w, h) = (img.width() as usize, img.height() as usize);
    if w < 3 || h < 3 {
        return Err(Error::input(format!(
            "{}: image is {w} × {h} px, too small for correlation",
            path.display()
        )));
    }
    let (data, max_value) = match img {
        DynamicImage::ImageLuma8(b) => (b.into_raw().into_iter().map(f64::from).collect(), 255.0),
        DynamicImage::ImageLuma16(b) => {
            (b.into_raw().into_iter().map(f64::from).collect(), 65535.0)
        }
        DynamicImage::ImageLumaA8(_) | DynamicImage::ImageRgb8(_) | DynamicImage::ImageRgba8(_) => {
            let b = img.to_luma8();
            (b.into_raw().into_iter().map(f64::from).collect(), 255.0)
        }
        other => {
            let b = other.to_luma16();
            (b.into_raw().into_iter().map(f64::from).collect(), 65535.0)
        }
    };
    Ok(GreyImage {
        width: w,
        height: h,
        data,
        max_value,
    })
}

/// Writes `img` as an 8- or 16-bit grey image (`bits` 8 or 16), PNG for `.png`, TIFF for
/// `.tif`/`.tiff`. Values are rounded and clamped to the bit depth's range.
pub fn write_grey(path: &Path, img: &GreyImage, bits: u8) -> Result<()> {
    let format = image_format(path)?;
    let (w, h) = (img.width as u32, img.height as u32);
    let mut bytes = Vec::new();
    let encoded = match bits {
        8 => {
            let raw: Vec<u8> = img
                .data
                .iter()
                .map(|&v| v.round().clamp(0.0, 255.0) as u8)
                .collect();
            ImageBuffer::<Luma<u8>, _>::from_raw(w, h, raw)
                .ok_or_else(|| Error::input(format!("{}: bad image size", path.display())))?
                .write_to(&mut Cursor::new(&mut bytes), format)
        }
        16 => {
            let raw: Vec<u16> = img
                .data
                .iter()
                .map(|&v| v.round().clamp(0.0, 65535.0) as u16)
                .collect();
            ImageBuffer::<Luma<u16>, _>::from_raw(w, h, raw)
                .ok_or_else(|| Error::input(format!("{}: bad image size", path.display())))?
                .write_to(&mut Cursor::new(&mut bytes), format)
        }
        b => {
            return Err(Error::input(format!(
                "{}: bit depth {b} not supported (8 or 16)",
                path.display()
            )))
        }
    };
    encoded.map_err(|e| Error::input(format!("{}: encoding failed: {e}", path.display())))?;
    write_atomic(path, &bytes)
}

/// Checks that `path` names a format [`write_grey`] writes (`.png`, `.tif`, `.tiff`).
pub fn check_extension(path: &Path) -> Result<()> {
    image_format(path).map(|_| ())
}

fn image_format(path: &Path) -> Result<ImageFormat> {
    let ext = path
        .extension()
        .map(|e| e.to_string_lossy().to_ascii_lowercase())
        .unwrap_or_default();
    match ext.as_str() {
        "png" => Ok(ImageFormat::Png),
        "tif" | "tiff" => Ok(ImageFormat::Tiff),
        _ => Err(Error::input(format!(
            "{}: unknown image extension (use .png, .tif or .tiff)",
            path.display()
        ))),
    }
}
