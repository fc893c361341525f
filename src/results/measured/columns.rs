//! Column headers of measured-data tables: which column is x, y, u, v (and the optional strains
//! exx, eyy, exy), and the length unit a header names.
//!
//! Names are compared case-insensitively after the unit is split off. A unit is written in
//! brackets (`x [mm]`, `u (px)`) or as a suffix (`x_mm`, `u_px`). Known units: `mm`, `px`
//! (also `pix`, `pixel`, `pixels`), `m`, `um`/`µm`/`micron`. Any other bracketed unit is an
//! error ("wrong units").
//!
//! | role | accepted names |
//! |---|---|
//! | x | `x`, `coordinate_x`, `pos_x`, `x_ref`, `x0` |
//! | y | `y`, `coordinate_y`, `pos_y`, `y_ref`, `y0` |
//! | u | `u`, `ux`, `u_x`, `dx`, `disp_x`, `displacement_x` |
//! | v | `v`, `uy`, `u_y`, `dy`, `disp_y`, `displacement_y` |
//! | exx | `exx`, `e_xx`, `strain_xx`, `vsg_strain_xx`, `e11` |
//! | eyy | `eyy`, `e_yy`, `strain_yy`, `vsg_strain_yy`, `e22` |
//! | exy | `exy`, `e_xy`, `strain_xy`, `vsg_strain_xy`, `e12` |
//!
//! | status | `status` (rows whose status is not `ok` or `0` are skipped) |
//! | std | `std` (the predicted standard deviation of a displacement component, fpz dic's) |
//!
//! Other columns (correlation coefficient, sigma …) are ignored. A role named twice is an error,
//! except a pair of which exactly one column declares mm (a calibrated export such as fpz dic's
//! `x, y, u, v` in px beside `x_mm, y_mm, u_mm, v_mm`): the mm column is read.

/// A length unit of measured data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Unit {
    Mm,
    Px,
    M,
    Um,
}

impl Unit {
    /// Parses a unit name (case-insensitive); `None` if unknown.
    pub fn parse(s: &str) -> Option<Unit> {
        match s.trim().to_lowercase().as_str() {
            "mm" => Some(Unit::Mm),
            "px" | "pix" | "pixel" | "pixels" => Some(Unit::Px),
            "m" => Some(Unit::M),
            "um" | "µm" | "μm" | "micron" | "microns" => Some(Unit::Um),
            _ => None,
        }
    }
    /// Millimetres per unit (`px_size` for pixels).
    pub fn to_mm(self, px_size: Option<f64>) -> Option<f64> {
        match self {
            Unit::Mm => Some(1.0),
            Unit::M => Some(1000.0),
            Unit::Um => Some(1e-3),
            Unit::Px => px_size,
        }
    }
}

/// The meaning of a column.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Role {
    X,
    Y,
    U,
    V,
    Exx,
    Eyy,
    Exy,
    /// A per-point quality flag: `ok` / `0` keeps the row.
    Status,
    /// The predicted standard deviation of a displacement component.
    Std,
    Other,
}

impl Role {
    pub fn name(self) -> &'static str {
        match self {
            Role::X => "x",
            Role::Y => "y",
            Role::U => "u",
            Role::V => "v",
            Role::Exx => "exx",
            Role::Eyy => "eyy",
            Role::Exy => "exy",
            Role::Status => "status",
            Role::Std => "std",
            Role::Other => "other",
        }
    }
}

/// A header cell split into role and unit. `Err(unit)` for a bracketed unit fpz does not know.
pub fn classify(header: &str) -> Result<(Role, Option<Unit>), String> {
    let h = header.trim().trim_matches('"').trim();
    let (name, unit) = if let Some(i) = h.find(['[', '(']) {
        let close = if h.as_bytes()[i] == b'[' { ']' } else { ')' };
        let inner = h[i + 1..].trim_end().trim_end_matches(close);
        let u = Unit::parse(inner).ok_or_else(|| inner.trim().to_string())?;
        (h[..i].trim().to_lowercase(), Some(u))
    } else {
        let l = h.to_lowercase();
        let suffix = ["_mm", "_px", "_pixel", "_pixels", "_um", "_m"]
            .iter()
            .find(|s| l.ends_with(*s) && l.len() > s.len());
        match suffix {
            Some(s) => (l[..l.len() - s.len()].to_string(), Unit::parse(&s[1..])),
            None => (l, None),
        }
    };
    let role = match name.as_str() {
        "x" | "coordinate_x" | "pos_x" | "x_ref" | "x0" => Role::X,
        "y" | "coordinate_y" | "pos_y" | "y_ref" | "y0" => Role::Y,
        "u" | "ux" | "u_x" | "dx" | "disp_x" | "displacement_x" => Role::U,
        "v" | "uy" | "u_y" | "dy" | "disp_y" | "displacement_y" => Role::V,
        "exx" | "e_xx" | "strain_xx" | "vsg_strain_xx" | "e11" => Role::Exx,
        "eyy" | "e_yy" | "strain_yy" | "vsg_strain_yy" | "e22" => Role::Eyy,
        "exy" | "e_xy" | "strain_xy" | "vsg_strain_xy" | "e12" => Role::Exy,
        "status" => Role::Status,
        "std" => Role::Std,
        _ => Role::Other,
    };
    Ok((role, unit))
}
