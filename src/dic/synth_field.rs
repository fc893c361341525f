//! Analytic displacement fields for synthetic images, Lagrangian, in px (image convention:
//! x right, y down): a material point `X` moves to `x = X + u(X)`.

/// A Lagrangian displacement field u(X) in px.
pub trait DisplacementField: Sync {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2];
}

/// The analytic fields `fpz dic synth` renders.
#[derive(Clone, Debug, PartialEq)]
pub enum AnalyticField {
    /// u = (u, v) everywhere.
    Translation { u: f64, v: f64 },
    /// u = ε (X − c): `exx`, `eyy`, `exy` (tensorial shear), about the centre `c`.
    UniformStrain {
        exx: f64,
        eyy: f64,
        exy: f64,
        centre: [f64; 2],
    },
    /// A straight mode-I crack along the vertical line x = `x_line`, from its tip at
    /// y = `y_tip` down to the bottom edge (y > y_tip), with a constant opening `opening`:
    ///
    /// ```text
    /// u_x = opening · θ / (2π),   θ = atan2(X − x_line, y_tip − Y) ∈ (−π, π],   u_y = 0
    /// ```
    ///
    /// (the opening part of a Volterra dislocation): θ = 0 straight ahead of the tip, θ → ±π on
    /// the two faces, so the jump u_x(right face) − u_x(left face) is exactly `opening` on the
    /// whole crack and the field is smooth everywhere else.
    Crack {
        x_line: f64,
        y_tip: f64,
        opening: f64,
    },
    /// The DIC Challenge 2.0 star (Reu et al., Exp. Mech. 2022): a vertical sinusoid whose
    /// period grows linearly along x,
    ///
    /// ```text
    /// u_x = 0,   u_y = A cos(2π (Y − y_crest) / P(X)),   P(X) = P₀ + (P₁ − P₀) X / (W − 1)
    /// ```
    ///
    /// so on the crest line Y = `y_crest` the displacement is A at every X while the period
    /// across it runs from `period_start` (x = 0) to `period_end` (x = `width` − 1).
    Star {
        amplitude: f64,
        period_start: f64,
        period_end: f64,
        width: f64,
        y_crest: f64,
    },
    /// A quadratic field about `centre`: with `d = X − centre`,
    /// `u_x = ½ u[0] d_x² + u[1] d_x d_y + ½ u[2] d_y²` and likewise `u_y` with `v`, so that
    /// `u` and `v` hold the second derivatives (∂²/∂x², ∂²/∂x∂y, ∂²/∂y²).
    Quadratic {
        centre: [f64; 2],
        u: [f64; 3],
        v: [f64; 3],
    },
}

impl AnalyticField {
    /// The star's period P(x) (px) at column x; `None` for other fields.
    pub fn star_period(&self, x: f64) -> Option<f64> {
        match *self {
            AnalyticField::Star {
                period_start,
                period_end,
                width,
                ..
            } => Some(period_start + (period_end - period_start) * x / (width - 1.0)),
            _ => None,
        }
    }
}

impl DisplacementField for AnalyticField {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        match *self {
            AnalyticField::Translation { u, v } => [u, v],
            AnalyticField::UniformStrain {
                exx,
                eyy,
                exy,
                centre,
            } => {
                let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
                [exx * dx + exy * dy, exy * dx + eyy * dy]
            }
            AnalyticField::Crack {
                x_line,
                y_tip,
                opening,
            } => {
                let theta = (p[0] - x_line).atan2(y_tip - p[1]);
                [opening * theta / (2.0 * std::f64::consts::PI), 0.0]
            }
            AnalyticField::Star {
                amplitude, y_crest, ..
            } => {
                let period = self.star_period(p[0]).expect("a star");
                let phase = 2.0 * std::f64::consts::PI * (p[1] - y_crest) / period;
                [0.0, amplitude * phase.cos()]
            }
            AnalyticField::Quadratic { centre, u, v } => {
                let (dx, dy) = (p[0] - centre[0], p[1] - centre[1]);
                let q = |c: [f64; 3]| 0.5 * c[0] * dx * dx + c[1] * dx * dy + 0.5 * c[2] * dy * dy;
                [q(u), q(v)]
            }
        }
    }
}

/// The sum of two fields (e.g. a crack on top of a translation).
pub struct Sum<A, B>(pub A, pub B);

impl<A: DisplacementField, B: DisplacementField> DisplacementField for Sum<A, B> {
    fn displacement(&self, p: [f64; 2]) -> [f64; 2] {
        let (a, b) = (self.0.displacement(p), self.1.displacement(p));
        [a[0] + b[0], a[1] + b[1]]
    }
}
