//! How `fpz compare`, `fpz calibrate` and `fpz systems` read measured files: pixel size, units, origin and
//! the direction of y.

use fpz::error::{Error, Result};
use fpz::results::measured::table::parse_unit;
use fpz::results::measured::ImportOptions;
use fpz::results::profiles::parse_values;

#[derive(clap::Args, Debug)]
pub struct ImportArgs {
    /// Millimetres per pixel for pixel data (the seed: 0.030).
    #[arg(long)]
    px_size: Option<f64>,
    /// Unit of columns whose header names none: mm, px, m, um.
    #[arg(long, default_value = "mm")]
    units: String,
    /// Where the model origin (mid-span, bottom face) lies in the file's coordinates: X0,Y0.
    #[arg(long, default_value = "0,0", allow_hyphen_values = true)]
    origin: String,
    /// The file's y axis points down (image rows).
    #[arg(long)]
    flip_y: bool,
}

impl ImportArgs {
    pub fn options(&self) -> Result<ImportOptions> {
        let origin = parse_values(&self.origin, ' ')?;
        let [x0, y0] = origin[..] else {
            return Err(Error::input(format!(
                "--origin `{}`: expected X0,Y0",
                self.origin
            )));
        };
        Ok(ImportOptions {
            px_size: self.px_size,
            origin: [x0, y0],
            flip_y: self.flip_y,
            unit: parse_unit(&self.units)?,
        })
    }
}
