//! Totals of an incremental sequence: the displacement of each reference material point
//! accumulated over the increments.
//!
//! Increment k is measured on the grid of image k−1 (its points are positions in image k−1, not
//! material points), so the total of the material point X (a reference grid point) is
//!
//! ```text
//! x_{k−1}(X) = X + total_{k−1}(X),   total_k(X) = total_{k−1}(X) + inc_k(x_{k−1}(X))
//! ```
//!
//! with the increment interpolated at the point's previous position: in the grid cell holding
//! x, each of the four corners predicts `inc(x) ≈ inc_c + ∇inc_c (x − x_c)` from its own affine
//! subset fit, and the predictions are blended with the bilinear weights (renormalised over the
//! accepted corners). Exact for affine increments; a corner that is not `ok` drops out. The
//! gradient composes as the deformation gradient, `F_k = (I + ∇inc_k) F_{k−1}` with
//! `F = I + ∇total`; the second derivatives of the quadratic shape function by the chain rule,
//!
//! ```text
//! ∂²total_k,i/∂X_a∂X_b = Σ_c (δ_ic + ∂inc_i/∂x_c) ∂²total_{k−1},c/∂X_a∂X_b
//!                      + Σ_{c,d} ∂²inc_i/∂x_c∂x_d F_{ca} F_{db}
//! ```
//!
//! (zero for affine increments and totals). A total is `ok` while every link is: a point whose
//! previous total failed keeps that status, one with no accepted corner takes the status of the
//! nearest corner.

use crate::dic::propagate::{DicField, DicPoint};
use crate::dic::quality::Status;
use crate::dic::shape_function::{recentre, Params};

/// The increment field `inc` at the position `x` (px): its parameters ([`Params`]), the
/// smallest ZNCC and the largest iteration count of the corners used; or the status of the
/// nearest corner if none is accepted. Positions up to one grid step outside the grid
/// extrapolate from the edge cell.
pub fn increment_at(inc: &DicField, x: [f64; 2]) -> Result<(Params, f64, u32), Status> {
    let (nx, ny) = (inc.nx, inc.ny);
    if nx == 0 || ny == 0 {
        return Err(Status::Unreached);
    }
    let h = inc.step as f64;
    let o = [inc.points[0].x, inc.points[0].y];
    let fx = (x[0] - o[0]) / h;
    let fy = (x[1] - o[1]) / h;
    if !(fx >= -1.0 && fy >= -1.0 && fx <= nx as f64 && fy <= ny as f64) {
        return Err(Status::OutOfImage);
    }
    let cell = |f: f64, n: usize| (f.floor().max(0.0) as usize).min(n.saturating_sub(2));
    let (i, j) = (cell(fx, nx), cell(fy, ny));
    let (tx, ty) = (fx - i as f64, fy - j as f64);
    let mut sum = [0.0; 12];
    let (mut wsum, mut zncc, mut iters) = (0.0, f64::INFINITY, 0u32);
    for (di, dj) in [(0, 0), (1, 0), (0, 1), (1, 1)] {
        let (ci, cj) = (i + di, j + dj);
        if ci >= nx || cj >= ny {
            continue;
        }
        let c: &DicPoint = &inc.points[cj * nx + ci];
        if c.status != Status::Ok {
            continue;
        }
        let wx = if di == 0 { 1.0 - tx } else { tx };
        let wy = if dj == 0 { 1.0 - ty } else { ty };
        // Bilinear weights are ≥ 0 inside the cell; outside (extrapolation) clamp them to a
        // tiny positive floor so a corner still contributes its prediction.
        let w = (wx.clamp(0.0, 1.0) * wy.clamp(0.0, 1.0)).max(1e-12);
        let pred = recentre(&c.p, [x[0] - c.x, x[1] - c.y]);
        for (s, v) in sum.iter_mut().zip(pred) {
            *s += w * v;
        }
        wsum += w;
        zncc = zncc.min(c.zncc);
        iters = iters.max(c.iterations);
    }
    if wsum == 0.0 {
        let ni = (fx.round().max(0.0) as usize).min(nx - 1);
        let nj = (fy.round().max(0.0) as usize).min(ny - 1);
        let s = inc.points[nj * nx + ni].status;
        return Err(if s == Status::Ok {
            Status::Unreached
        } else {
            s
        });
    }
    Ok((sum.map(|v| v / wsum), zncc, iters))
}

/// `total_k` from `total_{k−1}` (on the reference grid) and increment k (on image k−1's grid):
/// see the module docs.
pub fn accumulate(total: &DicField, inc: &DicField) -> DicField {
    let points = total
        .points
        .iter()
        .map(|t| {
            let failed = |status| DicPoint {
                p: [f64::NAN; 12],
                zncc: f64::NAN,
                std: f64::NAN,
                status,
                ..*t
            };
            if t.status != Status::Ok {
                return failed(t.status);
            }
            let prev = [t.x + t.p[0], t.y + t.p[3]];
            match increment_at(inc, prev) {
                Err(s) => failed(s),
                Ok((d, zncc, iterations)) => {
                    // F = I + ∇u: F_k = (I + ∇inc) F_{k−1}.
                    let a = [[1.0 + d[1], d[2]], [d[4], 1.0 + d[5]]];
                    let f = [[1.0 + t.p[1], t.p[2]], [t.p[4], 1.0 + t.p[5]]];
                    let m = |r: usize, c: usize| a[r][0] * f[0][c] + a[r][1] * f[1][c];
                    // Second derivatives [i][a][b] of component i.
                    let hess = |p: &Params, i: usize| {
                        let s = 6 + 3 * i;
                        [[p[s], p[s + 1]], [p[s + 1], p[s + 2]]]
                    };
                    let (hi, ht) = ([hess(&d, 0), hess(&d, 1)], [hess(&t.p, 0), hess(&t.p, 1)]);
                    let second = |i: usize, ia: usize, ib: usize| {
                        let mut s = 0.0;
                        for c in 0..2 {
                            s += a[i][c] * ht[c][ia][ib];
                            for e in 0..2 {
                                s += hi[i][c][e] * f[c][ia] * f[e][ib];
                            }
                        }
                        s
                    };
                    DicPoint {
                        p: [
                            t.p[0] + d[0],
                            m(0, 0) - 1.0,
                            m(0, 1),
                            t.p[3] + d[3],
                            m(1, 0),
                            m(1, 1) - 1.0,
                            second(0, 0, 0),
                            second(0, 0, 1),
                            second(0, 1, 1),
                            second(1, 0, 0),
                            second(1, 0, 1),
                            second(1, 1, 1),
                        ],
                        zncc: zncc.min(t.zncc),
                        // Not predicted for an accumulated total (its increments' errors
                        // add up along the sequence).
                        std: f64::NAN,
                        iterations,
                        status: Status::Ok,
                        ..*t
                    }
                }
            }
        })
        .collect();
    DicField {
        nx: total.nx,
        ny: total.ny,
        step: total.step,
        subset: total.subset,
        shape: total.shape,
        points,
    }
}
