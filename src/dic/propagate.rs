//! The correlation driver: a grid of points, reliability-guided propagation (Pan 2009) from one
//! seed per block of grid points, blocks in parallel (Shao et al. 2015's multi-seed variant).
//!
//! In each block the seed is found by the FFT ZNCC search ([`fft_search`]) around the global
//! initial guess and refined; then the finished point with the best ZNCC passes its result to its
//! four grid neighbours as their initial guess, extrapolated with its shape function
//! (`u(X + d) ≈ u + ∇u · d (+ ½ dᵀ ∇∇u d)`, [`recentre`]). Points failing the [`quality`] gate do not propagate; a point that
//! failed may be retried from another neighbour (3 attempts). Finally one pass over the whole
//! grid reaches points of blocks whose seed failed.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rayon::prelude::*;

use crate::dic::bspline::{BSpline, NodeGradients};
use crate::dic::fft_search::fft_zncc_search;
use crate::dic::icgn::RefSubset;
use crate::dic::image_io::GreyImage;
use crate::dic::peak_fit::fast_match;
use crate::dic::quality::{normalised_median_residual, QualityGate, Status};
use crate::dic::shape_function::{recentre, Params, ShapeFunction};
use crate::error::{Error, Result};

/// Sub-pixel method.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// IC-GN with the settings' shape function and cubic B-spline interpolation.
    Icgn,
    /// Integer ZNCC and a 3-point Gaussian peak fit (no interpolation).
    Fast,
}

/// Settings of a correlation.
#[derive(Clone, Debug)]
pub struct DicSettings {
    /// Subset side m (odd, px).
    pub subset: usize,
    /// Grid step (px).
    pub step: usize,
    /// Search radius of the seeds' FFT search (px).
    pub search: usize,
    pub method: Method,
    /// The IC-GN subset shape function.
    pub shape: ShapeFunction,
    pub gate: QualityGate,
    /// IC-GN convergence tolerance (px).
    pub tol: f64,
    /// Region of interest `[x0, y0, x1, y1]` (px, inclusive) for the grid points.
    pub roi: Option<[usize; 4]>,
    /// Mask image: grid points on zero pixels are not measured.
    pub mask: Option<GreyImage>,
    /// Block side in grid points (one seed per block).
    pub block: usize,
    /// Initial guess of the displacement for the seeds (px).
    pub guess: [f64; 2],
}

impl Default for DicSettings {
    fn default() -> Self {
        DicSettings {
            subset: 31,
            step: 10,
            search: 20,
            method: Method::Icgn,
            shape: ShapeFunction::Affine,
            gate: QualityGate::default(),
            tol: 1e-4,
            roi: None,
            mask: None,
            block: 16,
            guess: [0.0, 0.0],
        }
    }
}

/// One grid point's result. `p = (u, u_x, u_y, v, v_x, v_y, u_xx, u_xy, u_yy, v_xx, v_xy,
/// v_yy)` ([`crate::dic::shape_function`]; the last six zero for the affine shape); NaN unless
/// `status` is `Ok`.
#[derive(Clone, Copy, Debug)]
pub struct DicPoint {
    pub x: f64,
    pub y: f64,
    pub p: Params,
    pub zncc: f64,
    /// The predicted std (px) of the displacement, the image noise estimated from the match
    /// ([`RefSubset::noise_std_of_match`]); NaN where not measured.
    pub std: f64,
    pub iterations: u32,
    pub status: Status,
}

/// A measured field on a regular grid, row-major (`points[j * nx + i]`).
#[derive(Clone, Debug)]
pub struct DicField {
    pub nx: usize,
    pub ny: usize,
    pub step: usize,
    pub subset: usize,
    /// The shape function the points were measured with.
    pub shape: ShapeFunction,
    pub points: Vec<DicPoint>,
}

impl DicField {
    pub fn accepted(&self) -> impl Iterator<Item = &DicPoint> {
        self.points.iter().filter(|p| p.status == Status::Ok)
    }
}

/// Correlates `cur` against `reference` on a grid.
pub fn correlate(reference: &GreyImage, cur: &GreyImage, s: &DicSettings) -> Result<DicField> {
    let fs = BSpline::new(reference);
    let gs = BSpline::new(cur);
    correlate_splines(reference, cur, &fs, &gs, s)
}

/// As [`correlate`], with the images' B-splines already computed.
pub fn correlate_splines(
    f: &GreyImage,
    g: &GreyImage,
    fs: &BSpline,
    gs: &BSpline,
    s: &DicSettings,
) -> Result<DicField> {
    check(f, g, s)?;
    let half = s.subset / 2;
    let [rx0, ry0, rx1, ry1] = s.roi.unwrap_or([0, 0, usize::MAX, usize::MAX]);
    let x0 = half.max(rx0);
    let y0 = half.max(ry0);
    let x1 = (f.width - 1 - half).min(rx1);
    let y1 = (f.height - 1 - half).min(ry1);
    if x1 < x0 || y1 < y0 {
        return Err(Error::input(format!(
            "no grid point: the region of interest leaves no room for {} px subsets",
            s.subset
        )));
    }
    let nx = (x1 - x0) / s.step + 1;
    let ny = (y1 - y0) / s.step + 1;
    let mut points: Vec<DicPoint> = (0..nx * ny)
        .map(|k| {
            let (x, y) = (x0 + (k % nx) * s.step, y0 + (k / nx) * s.step);
            let masked = s.mask.as_ref().is_some_and(|m| m.get(x, y) == 0.0);
            DicPoint {
                x: x as f64,
                y: y as f64,
                p: [f64::NAN; 12],
                zncc: f64::NAN,
                std: f64::NAN,
                iterations: 0,
                status: if masked {
                    Status::Masked
                } else {
                    Status::Unreached
                },
            }
        })
        .collect();
    let nodes = NodeGradients::new(fs);
    let ctx = Ctx {
        nodes: &nodes,
        f,
        g,
        gs,
        s,
        nx,
        ny,
    };
    // Blocks in parallel.
    let b = s.block.max(1);
    let (bx, by) = (nx.div_ceil(b), ny.div_ceil(b));
    let results: Vec<Vec<(usize, DicPoint)>> = (0..bx * by)
        .into_par_iter()
        .map(|k| {
            let (i0, j0) = ((k % bx) * b, (k / bx) * b);
            let rect = [i0, j0, (i0 + b).min(nx), (j0 + b).min(ny)];
            ctx.block(&points, rect)
        })
        .collect();
    for r in results {
        for (k, pt) in r {
            points[k] = pt;
        }
    }
    // One pass over the whole grid from every accepted point.
    ctx.grow(&mut points, [0, 0, nx, ny], None);
    median_test(&mut points, nx, ny, &s.gate);
    // Points never reached: say why if it is their texture.
    points.par_iter_mut().for_each(|p| {
        if p.status == Status::Unreached {
            let c = [p.x as usize, p.y as usize];
            let texture_ok = RefSubset::square_nodes(&nodes, c, half, s.shape)
                .is_some_and(|sub| sub.noise_std(0.01 * f.max_value) <= s.gate.max_noise_std);
            if !texture_ok {
                p.status = Status::LowTexture;
            }
        }
    });
    Ok(DicField {
        nx,
        ny,
        step: s.step,
        subset: s.subset,
        shape: s.shape,
        points,
    })
}

fn check(f: &GreyImage, g: &GreyImage, s: &DicSettings) -> Result<()> {
    if f.width != g.width || f.height != g.height {
        return Err(Error::input(format!(
            "reference image is {} × {} px but current image is {} × {} px",
            f.width, f.height, g.width, g.height
        )));
    }
    if s.subset < 5 || s.subset.is_multiple_of(2) {
        return Err(Error::input(format!(
            "subset size must be odd and ≥ 5 px, got {}",
            s.subset
        )));
    }
    if s.step == 0 {
        return Err(Error::input("grid step must be ≥ 1 px"));
    }
    if s.subset >= f.width || s.subset >= f.height {
        return Err(Error::input(format!(
            "subset {} px does not fit the {} × {} px image",
            s.subset, f.width, f.height
        )));
    }
    if let Some(m) = &s.mask {
        if m.width != f.width || m.height != f.height {
            return Err(Error::input(
                "mask image size differs from the reference image",
            ));
        }
    }
    Ok(())
}

struct Ctx<'a> {
    nodes: &'a NodeGradients,
    f: &'a GreyImage,
    g: &'a GreyImage,
    gs: &'a BSpline,
    s: &'a DicSettings,
    nx: usize,
    ny: usize,
}

/// Max-heap entry ordered by ZNCC.
struct Entry(f64, usize);
impl PartialEq for Entry {
    fn eq(&self, o: &Self) -> bool {
        self.0.total_cmp(&o.0) == Ordering::Equal
    }
}
impl Eq for Entry {}
impl PartialOrd for Entry {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Entry {
    fn cmp(&self, o: &Self) -> Ordering {
        self.0.total_cmp(&o.0).then(o.1.cmp(&self.1))
    }
}

const MAX_ATTEMPTS: u32 = 3;

impl Ctx<'_> {
    /// Measures the point at `(x, y)` from the initial guess `p0`.
    fn measure(&self, x: f64, y: f64, p0: Params, seed: bool) -> DicPoint {
        let s = self.s;
        let mut out = DicPoint {
            x,
            y,
            p: [f64::NAN; 12],
            zncc: f64::NAN,
            std: f64::NAN,
            iterations: 0,
            status: Status::OutOfImage,
        };
        let c = [x as usize, y as usize];
        let Some(sub) = RefSubset::square_nodes(self.nodes, c, s.subset / 2, s.shape) else {
            return out;
        };
        let noise_std = sub.noise_std(0.01 * self.f.max_value);
        if noise_std.is_nan() || noise_std > s.gate.max_noise_std {
            out.status = Status::LowTexture;
            return out;
        }
        let mut p0 = p0;
        if seed {
            let guess = [p0[0].round() as i64, p0[3].round() as i64];
            match fft_zncc_search(self.f, self.g, c, s.subset / 2, guess, s.search) {
                Some(m) => p0 = ShapeFunction::translation(m.du as f64, m.dv as f64),
                None => {
                    out.status = Status::LowCorrelation;
                    return out;
                }
            }
        }
        match s.method {
            Method::Icgn => {
                let r = sub.refine(self.gs, p0, s.gate.max_iterations, s.tol);
                out.iterations = r.iterations as u32;
                out.zncc = r.zncc;
                out.status = if !r.inside {
                    Status::OutOfImage
                } else if !r.converged {
                    Status::NotConverged
                } else if r.zncc.is_nan() || r.zncc < s.gate.min_zncc {
                    Status::LowCorrelation
                } else {
                    Status::Ok
                };
                if out.status == Status::Ok {
                    out.p = r.p;
                    out.std = sub.noise_std_of_match(r.zncc);
                }
            }
            Method::Fast => match fast_match(&sub, self.g, [p0[0], p0[3]], 3) {
                Some((u, v, z)) => {
                    out.zncc = z;
                    out.iterations = 1;
                    if z >= s.gate.min_zncc {
                        out.status = Status::Ok;
                        out.p = ShapeFunction::translation(u, v);
                        out.std = sub.noise_std_of_match(z);
                    } else {
                        out.status = Status::LowCorrelation;
                    }
                }
                None => out.status = Status::NotConverged,
            },
        }
        out
    }

    /// Seeds and grows one block; returns the points it changed.
    fn block(&self, all: &[DicPoint], rect: [usize; 4]) -> Vec<(usize, DicPoint)> {
        let [i0, j0, i1, j1] = rect;
        let w = i1 - i0;
        let mut pts: Vec<DicPoint> = (j0..j1)
            .flat_map(|j| (i0..i1).map(move |i| (i, j)))
            .map(|(i, j)| all[j * self.nx + i])
            .collect();
        // Seed candidates: nearest to the block centre first.
        let (ci, cj) = ((i0 + i1) as f64 / 2.0, (j0 + j1) as f64 / 2.0);
        let mut cand: Vec<usize> = (0..pts.len()).collect();
        cand.sort_by(|&a, &b| {
            let da = ((i0 + a % w) as f64 - ci).powi(2) + ((j0 + a / w) as f64 - cj).powi(2);
            let db = ((i0 + b % w) as f64 - ci).powi(2) + ((j0 + b / w) as f64 - cj).powi(2);
            da.total_cmp(&db).then(a.cmp(&b))
        });
        let guess = ShapeFunction::translation(self.s.guess[0], self.s.guess[1]);
        let mut seeded = None;
        for &k in cand.iter().take(8) {
            if pts[k].status == Status::Masked {
                continue;
            }
            let r = self.measure(pts[k].x, pts[k].y, guess, true);
            pts[k] = r;
            if r.status == Status::Ok {
                seeded = Some(k);
                break;
            }
        }
        if seeded.is_some() {
            // Local grid of the block: grow within it.
            let mut local = LocalGrid {
                pts: &mut pts,
                w,
                h: j1 - j0,
            };
            self.grow_local(&mut local);
        }
        pts.into_iter()
            .enumerate()
            .map(|(k, p)| ((j0 + k / w) * self.nx + i0 + k % w, p))
            .collect()
    }

    fn grow_local(&self, grid: &mut LocalGrid) {
        let (w, h) = (grid.w, grid.h);
        let mut attempts = vec![0u32; grid.pts.len()];
        let mut heap: BinaryHeap<Entry> = grid
            .pts
            .iter()
            .enumerate()
            .filter(|(_, p)| p.status == Status::Ok)
            .map(|(k, p)| Entry(p.zncc, k))
            .collect();
        while let Some(Entry(_, k)) = heap.pop() {
            let src = grid.pts[k];
            let (i, j) = ((k % w) as i64, (k / w) as i64);
            for (di, dj) in [(1i64, 0i64), (-1, 0), (0, 1), (0, -1)] {
                let (ni, nj) = (i + di, j + dj);
                if ni < 0 || nj < 0 || ni >= w as i64 || nj >= h as i64 {
                    continue;
                }
                let nk = nj as usize * w + ni as usize;
                let st = grid.pts[nk].status;
                if matches!(st, Status::Ok | Status::Masked | Status::LowTexture)
                    || attempts[nk] >= MAX_ATTEMPTS
                {
                    continue;
                }
                attempts[nk] += 1;
                let p0 = recentre(&src.p, [grid.pts[nk].x - src.x, grid.pts[nk].y - src.y]);
                let r = self.measure(grid.pts[nk].x, grid.pts[nk].y, p0, false);
                grid.pts[nk] = r;
                if r.status == Status::Ok {
                    heap.push(Entry(r.zncc, nk));
                }
            }
        }
    }

    /// Grows over `rect` of the full grid from every accepted point (sequential).
    fn grow(&self, points: &mut [DicPoint], rect: [usize; 4], _unused: Option<()>) {
        let [i0, j0, i1, j1] = rect;
        debug_assert!(i0 == 0 && j0 == 0 && i1 == self.nx && j1 == self.ny);
        if !points
            .iter()
            .any(|p| !matches!(p.status, Status::Ok | Status::Masked | Status::LowTexture))
        {
            return;
        }
        let mut local = LocalGrid {
            pts: points,
            w: self.nx,
            h: self.ny,
        };
        self.grow_local(&mut local);
    }
}

struct LocalGrid<'a> {
    pts: &'a mut [DicPoint],
    w: usize,
    h: usize,
}

/// Flags accepted points that fail the normalised median test (all tests on the field as it
/// was before this pass).
fn median_test(points: &mut [DicPoint], nx: usize, ny: usize, gate: &QualityGate) {
    if gate.median_threshold <= 0.0 {
        return;
    }
    let flags: Vec<bool> = (0..points.len())
        .into_par_iter()
        .map(|k| {
            if points[k].status != Status::Ok {
                return false;
            }
            let (i, j) = ((k % nx) as i64, (k / nx) as i64);
            let mut nu = Vec::with_capacity(8);
            let mut nv = Vec::with_capacity(8);
            for dj in -1..=1i64 {
                for di in -1..=1i64 {
                    let (a, b) = (i + di, j + dj);
                    if (di, dj) == (0, 0) || a < 0 || b < 0 || a >= nx as i64 || b >= ny as i64 {
                        continue;
                    }
                    let q = &points[b as usize * nx + a as usize];
                    if q.status == Status::Ok {
                        nu.push(q.p[0]);
                        nv.push(q.p[3]);
                    }
                }
            }
            let p = &points[k];
            let ru = normalised_median_residual(p.p[0], &nu, gate.median_eps);
            let rv = normalised_median_residual(p.p[3], &nv, gate.median_eps);
            ru.is_some_and(|r| r > gate.median_threshold)
                || rv.is_some_and(|r| r > gate.median_threshold)
        })
        .collect();
    for (p, bad) in points.iter_mut().zip(flags) {
        if bad {
            p.status = Status::Outlier;
            p.p = [f64::NAN; 12];
        }
    }
}
