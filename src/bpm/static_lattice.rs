//! The beam test as a static system, for the implicit quasi-static step (`static_step`): the
//! unknowns (each disk's u_x, u_y, θ; each body's c_x, c_y), the sparsity pattern of the
//! tangent, and the internal force f_int(Δ) with its tangent K(Δ) for an increment Δ from the
//! committed state.
//!
//! # Kinematics: linear in the increment
//!
//! The frame of an increment is the committed configuration: for contact (i, j) its normal n
//! (from i to j), tangent t = (−n_y, n_x) and opening u_n⁰ = |x_j − x_i| − r_i − r_j there,
//! and its committed accumulated shear u_s⁰. With d = (Δu_i, Δθ_i, Δu_j, Δθ_j),
//!
//!   u_n = u_n⁰ + (Δu_j − Δu_i)·n,   u_s = u_s⁰ + (Δu_j − Δu_i)·t − (r_i Δθ_i + r_j Δθ_j),
//!
//! i.e. δ = δ⁰ + B d with B = [−n_x −n_y 0 n_x n_y 0; −t_x −t_y −r_i t_x t_y −r_j]: the
//! explicit step's Δu_s = Δt [(v_j − v_i)·t − (ω_i r_i + ω_j r_j)] summed over the increment
//! with n held. Rotations within an increment are of order CMOD/H ≈ 1e-3, so the terms
//! dropped (n turning by them) are ≈ 1e-6 of a disk's size, far below δ_0. Then
//!
//!   f_int = Σ_c Bᵀ F(δ),   K = Σ_c Bᵀ D B,   D = ∂F/∂δ ([`ContactLaw::tangent`]).
//!
//! A body–disk contact is exact in the positions (a body slides along the face by a fraction of
//! a disk, where the curvature of the contact counts): the overlap δ_b = R + r_p − |x_p − c|,
//! n_b = (x_p − c)/|x_p − c|, the energy ½ k δ_b² while δ_b > 0, so f_int = k δ_b (−n_b, n_b)
//! over (Δx_p, Δc) and K = [A −A; −A A], A = k n_b n_bᵀ − (k δ_b/|x_p − c|)(I − n_b n_bᵀ). A pair within [`NEAR_GAP`] of touching enters K (not
//! f_int) already: a body that rests on the beam with zero overlap has stiffness in the first
//! iteration. The converged state is exact: f_int has only the real forces. A body's vertical
//! contact (`supports`, "Vertical contact") is the same with n_b = (0, ±1) fixed and no
//! curvature term, δ_b = h_p − |y_p − c_y|; its near pairs enter K only while the body touches
//! nothing.
//!
//! # Held motion
//!
//! A disk dof marked `fixed` (the anchor's u_x) and the supports' c_y are not unknowns. Every
//! unknown has a spring of [`REGULARIZATION`] K_n (θ: times r̄²) to its committed value, so a
//! disk that has lost all its contacts stays where it is (its force is ≈ 1e-12 of a contact's).
//!
//! # A condensed far field
//!
//! A condensed beam (`condensed_beam`) has its far field as a foundation under the layer's
//! dofs (`foundation`): f_int += g + A u_I and K += A, each side's A a dense block of the
//! pattern; U += U_far.

use super::contact::{ContactLaw, ContactResponse};
use super::foundation::Foundation;
use super::neighbours::ContactList;
use super::particles::Particles;
use super::supports::{contact_geometry, Cylinder};
use crate::sparse::aggregation::Nodes;
use crate::sparse::csr::CsrRef;
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use rayon::prelude::*;

/// The equation number of a held dof.
pub const FIXED: usize = usize::MAX;
/// A body–disk pair with a gap below this fraction of the mean radius is in the tangent.
pub const NEAR_GAP: f64 = 1e-3;
/// The spring on every unknown, in units of K_n (θ: K_n r̄²).
pub const REGULARIZATION: f64 = 1e-12;
const NO_SLOT: u32 = u32::MAX;

/// The parts of a beam test an evaluation reads.
#[derive(Clone, Copy)]
pub struct TestParts<'a> {
    pub particles: &'a Particles,
    pub contacts: &'a ContactList,
    pub law: &'a ContactLaw,
    pub bodies: &'a [Cylinder; 3],
    /// The condensed far field, in a condensed beam.
    pub foundation: Option<&'a Foundation>,
}

/// Each body pair's force k max(δ_b, 0), overlap δ_b and normal n_b.
struct BodyContacts {
    forces: Vec<f64>,
    overlaps: Vec<f64>,
    normals: Vec<[f64; 2]>,
}

/// A contact's response, B's two rows, D (the assembled matrix's) and whether it slides
/// (the consistent tangent's D unsymmetric).
type ContactTerm = (ContactResponse, [[f64; 6]; 2], [[f64; 2]; 2], bool);

/// Which matrix [`StaticLattice::evaluate`] assembles with f_int.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Matrix {
    /// K = ∂f_int/∂Δ (Newton).
    Tangent,
    /// K without the coupling ∂F_s/∂u_n = −μ K_n sign F* of the sliding contacts: symmetric,
    /// so factored by LLᵀ or LDLᵀ instead of LU (0.05–0.06 s against 0.35–0.47 s on the
    /// scaled CN5-1's 60 000 unknowns); a quasi-Newton matrix where contacts slide.
    SymmetricTangent,
}

/// How a body's coordinate moves in a static increment.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BodyDof {
    /// Held (a support's c_y).
    Held,
    /// An unknown of K (the pin's c_y).
    Free,
    /// An unknown of K, and after every Newton update set so that the body carries no force
    /// along it ([`StaticLattice::seat`]): c_x.
    Seated,
}

/// The unknowns and the sparsity pattern of one contact list and set of body candidates.
pub struct StaticLattice {
    /// eq[3p + k]: the equation of disk p's dof k (u_x, u_y, θ), or [`FIXED`].
    pub eq: Vec<usize>,
    /// body_eq[b][k]: the equation of body b's c_x, c_y, or [`FIXED`].
    pub body_eq: [[usize; 2]; 3],
    /// The bodies' unknowns (a seated c_x is set after every Newton update,
    /// [`StaticLattice::seat`]).
    body_dofs: [[BodyDof; 2]; 3],
    /// The number of unknowns.
    pub n: usize,
    symbolic: SymbolicSparseColMat<usize>,
    /// 36 value slots per contact (row-major 6 × 6 over d).
    contact_slots: Vec<u32>,
    /// (body, disk) pairs: every body's candidates.
    pub body_pairs: Vec<(usize, usize)>,
    /// 16 value slots per body pair (row-major 4 × 4 over (Δx_p, Δc)).
    body_slots: Vec<u32>,
    /// n_b² value slots per block of the foundation (row-major over its dofs).
    foundation_slots: Vec<Vec<u32>>,
    /// Whether each unknown is a rotation θ.
    rotation: Vec<bool>,
    /// The mean radius r̄ (mm).
    mean_radius: f64,
    /// The contact list's build count and pair count, and the rotation-held disks, this
    /// pattern was made for.
    made_for: (u64, usize),
    held: Vec<usize>,
}

/// The frame of one increment (the committed configuration).
pub struct Frame {
    /// n and u_n⁰ of every contact.
    pub normals: Vec<[f64; 2]>,
    pub openings: Vec<f64>,
    /// x_p − c and R + r_p of every body pair (committed), and its h_p where the body's
    /// contact is vertical (`supports`, "Vertical contact").
    pub body_offsets: Vec<[f64; 2]>,
    pub body_reach: Vec<f64>,
    pub body_heights: Vec<Option<f64>>,
}

/// f_int and K at one increment.
pub struct Evaluation {
    /// f_int over the unknowns (N/mm; θ: N·mm/mm).
    pub f_int: Vec<f64>,
    /// K in the pattern's value order.
    pub values: Vec<f64>,
    /// The law's response of every contact.
    pub responses: Vec<ContactResponse>,
    /// k max(δ_b, 0) of every body pair (N/mm), its overlap δ_b (mm) and normal n_b.
    pub body_forces: Vec<f64>,
    pub body_overlaps: Vec<f64>,
    pub body_normals: Vec<[f64; 2]>,
    /// U_far of the foundation (0 without one; N·mm/mm).
    pub foundation_stored: f64,
    /// Whether K is unsymmetric (a sliding contact) or may be indefinite (a bond on its
    /// softening branch; the bodies' curvature terms, ≈ δ_b/R of k, are not counted).
    pub unsymmetric: bool,
    /// Whether a contact slides (K unsymmetric with `Matrix::Tangent`; the symmetric tangent
    /// drops the sliding coupling).
    pub sliding: bool,
    pub indefinite: bool,
}

/// The bodies' unknowns in a beam test: the supports' c_y held, the pin's c_y an unknown,
/// every c_x seated.
pub const BEAM_BODY_DOFS: [[BodyDof; 2]; 3] = [
    [BodyDof::Seated, BodyDof::Held],
    [BodyDof::Seated, BodyDof::Held],
    [BodyDof::Seated, BodyDof::Free],
];

/// The equation numbers: each disk's free u_x, u_y, θ in disk order, then each body's
/// unknown c_x, c_y ([`FIXED`] where held); and their count.
fn number_unknowns(
    particles: &Particles,
    body_dofs: [[BodyDof; 2]; 3],
) -> (Vec<usize>, [[usize; 2]; 3], usize) {
    let mut eq = vec![FIXED; 3 * particles.len()];
    let mut n = 0;
    for (p, fixed) in particles.fixed.iter().enumerate() {
        for k in 0..3 {
            if !fixed[k] {
                eq[3 * p + k] = n;
                n += 1;
            }
        }
    }
    let mut body_eq = [[FIXED; 2]; 3];
    for (b, dofs) in body_dofs.iter().enumerate() {
        for k in 0..2 {
            if dofs[k] != BodyDof::Held {
                body_eq[b][k] = n;
                n += 1;
            }
        }
    }
    (eq, body_eq, n)
}

/// Each node's neighbours in K (disks 0..np, bodies np..np + 3), sorted and with itself:
/// through a contact, a body's candidate, or a block of the foundation (every disk of a block
/// with every other).
fn node_adjacency(
    np: usize,
    contacts: &ContactList,
    body_pairs: &[(usize, usize)],
    foundation: Option<&Foundation>,
) -> Vec<Vec<u32>> {
    let mut adjacency: Vec<Vec<u32>> = (0..np + 3).map(|a| vec![a as u32]).collect();
    for &[i, j] in &contacts.pairs {
        adjacency[i as usize].push(j);
        adjacency[j as usize].push(i);
    }
    for &(b, p) in body_pairs {
        adjacency[p].push((np + b) as u32);
        adjacency[np + b].push(p as u32);
    }
    for block in foundation.iter().flat_map(|f| &f.blocks) {
        let mut disks: Vec<u32> = block.dofs.iter().map(|&d| (d / 3) as u32).collect();
        disks.dedup();
        for &p in &disks {
            adjacency[p as usize].extend(&disks);
        }
    }
    adjacency.par_iter_mut().for_each(|list| {
        list.sort_unstable();
        list.dedup();
    });
    adjacency
}

impl StaticLattice {
    /// The unknowns of `particles` (their `fixed` flags) and of the bodies (`body_fixed`), and
    /// the pattern of `contacts`, the bodies' candidates and the foundation's blocks; `held`
    /// lists the rotation-held disks (their flags are in `fixed`; the list tells
    /// [`StaticLattice::fits`] a change).
    pub fn new(
        particles: &Particles,
        contacts: &ContactList,
        bodies: &[Cylinder; 3],
        body_dofs: [[BodyDof; 2]; 3],
        held: &[usize],
        foundation: Option<&Foundation>,
    ) -> Self {
        let np = particles.len();
        let (eq, body_eq, n) = number_unknowns(particles, body_dofs);
        let body_pairs: Vec<(usize, usize)> = (0..3)
            .flat_map(|b| bodies[b].candidates().iter().map(move |&p| (b, p)))
            .collect();
        let adjacency = node_adjacency(np, contacts, &body_pairs, foundation);
        // The node's unknowns of K (held and seated dofs are not in it).
        let node_eqs = |a: usize| -> Vec<usize> {
            let all = if a < np {
                eq[3 * a..3 * a + 3].to_vec()
            } else {
                body_eq[a - np].to_vec()
            };
            all.into_iter()
                .map(|e| if e < n { e } else { FIXED })
                .collect()
        };
        // Columns in equation order (node by node), so each column's rows come out sorted.
        let mut col_ptr = Vec::with_capacity(n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (a, list) in adjacency.iter().enumerate() {
            for &e in &node_eqs(a) {
                if e == FIXED {
                    continue;
                }
                for &m in list {
                    row_idx.extend(node_eqs(m as usize).into_iter().filter(|&r| r != FIXED));
                }
                col_ptr.push(row_idx.len());
            }
        }
        drop(adjacency);
        let symbolic = SymbolicSparseColMat::new_checked(n, n, col_ptr, None, row_idx);
        let slot_of = |local: &[usize]| -> Vec<u32> {
            let (cp, ri) = (symbolic.col_ptr(), symbolic.row_idx());
            let mut slots = Vec::with_capacity(local.len() * local.len());
            for &ei in local {
                for &ej in local {
                    if ei >= n || ej >= n {
                        slots.push(NO_SLOT);
                        continue;
                    }
                    let col = &ri[cp[ej]..cp[ej + 1]];
                    let k = col
                        .binary_search(&ei)
                        .expect("the pattern holds every pair");
                    slots.push((cp[ej] + k) as u32);
                }
            }
            slots
        };
        let contact_slots: Vec<u32> = contacts
            .pairs
            .par_iter()
            .flat_map_iter(|&[i, j]| {
                let (i, j) = (i as usize, j as usize);
                let local: Vec<usize> = (0..3)
                    .map(|k| eq[3 * i + k])
                    .chain((0..3).map(|k| eq[3 * j + k]))
                    .collect();
                slot_of(&local)
            })
            .collect();
        let body_slots: Vec<u32> = body_pairs
            .iter()
            .flat_map(|&(b, p)| {
                let local = [eq[3 * p], eq[3 * p + 1], body_eq[b][0], body_eq[b][1]];
                slot_of(&local)
            })
            .collect();
        let foundation_slots = (foundation.iter().flat_map(|f| &f.blocks))
            .map(|block| slot_of(&block.dofs.iter().map(|&d| eq[d]).collect::<Vec<_>>()))
            .collect();
        let mean_radius = particles.radius.iter().sum::<f64>() / np.max(1) as f64;
        let mut rotation = vec![false; n];
        (0..np)
            .filter(|&p| eq[3 * p + 2] != FIXED)
            .for_each(|p| rotation[eq[3 * p + 2]] = true);
        StaticLattice {
            rotation,
            eq,
            body_eq,
            n,
            body_dofs,
            symbolic,
            contact_slots,
            body_pairs,
            body_slots,
            foundation_slots,
            mean_radius,
            made_for: (contacts.builds(), contacts.pairs.len()),
            held: held.to_vec(),
        }
    }

    /// Each equation's disk centre x − `x0` (mm; NaN for the bodies' equations).
    pub fn equation_x(&self, particles: &Particles, x0: f64) -> Vec<f64> {
        let mut x = vec![f64::NAN; self.n];
        for (i, &e) in self.eq.iter().enumerate() {
            if e != FIXED {
                x[e] = particles.x[i / 3][0] - x0;
            }
        }
        x
    }

    /// Whether this pattern is still the one of `contacts`, `bodies` with `body_dofs` and the
    /// rotation-held disks `held` (the contact list not rebuilt, the candidates, the bodies'
    /// unknowns and `held` unchanged).
    pub fn fits(
        &self,
        contacts: &ContactList,
        bodies: &[Cylinder; 3],
        body_dofs: [[BodyDof; 2]; 3],
        held: &[usize],
    ) -> bool {
        let pairs = (0..3).flat_map(|b| bodies[b].candidates().iter().map(move |&p| (b, p)));
        self.made_for == (contacts.builds(), contacts.pairs.len())
            && self.body_dofs == body_dofs
            && self.held == held
            && pairs.eq(self.body_pairs.iter().copied())
    }

    /// The pattern's number of stored entries.
    pub fn nnz(&self) -> usize {
        self.symbolic.row_idx().len()
    }

    /// The symbolic pattern (for the symbolic factorization).
    pub fn pattern(&self) -> faer::sparse::SymbolicSparseColMatRef<'_, usize> {
        self.symbolic.as_ref()
    }

    /// A symmetric K read by rows (its columns), for the multigrid backend.
    pub fn rows<'a>(&'a self, values: &'a [f64]) -> CsrRef<'a, usize> {
        CsrRef {
            rows: self.n,
            cols: self.n,
            ptr: self.symbolic.col_ptr(),
            idx: self.symbolic.row_idx(),
            val: values,
        }
    }

    /// The unknowns grouped by node (a disk's u_x, u_y, θ; a body's c_x, c_y: consecutive
    /// equations) and the rigid motions over them (n × 3, row-major): the translations e_x,
    /// e_y and the rotation about the disks' centroid x̄, which moves a point x by
    /// (−(y − ȳ), x − x̄) and turns a disk by 1 (so a contact's u_n and u_s stay 0).
    pub fn rigid_motions(
        &self,
        particles: &Particles,
        bodies: &[Cylinder; 3],
    ) -> (Nodes, Vec<f64>) {
        let np = particles.len();
        let centroid = particles
            .x
            .iter()
            .fold([0.0; 2], |s, x| [s[0] + x[0], s[1] + x[1]]);
        let centroid = centroid.map(|c| c / np.max(1) as f64);
        let mut modes = vec![0.0; 3 * self.n];
        let mut ptr = vec![0];
        let mut add_node = |eqs: &[usize], x: [f64; 2]| {
            let (dx, dy) = (x[0] - centroid[0], x[1] - centroid[1]);
            let mut any = false;
            for (k, &e) in eqs.iter().enumerate() {
                if e >= self.n {
                    continue;
                }
                let row = match k {
                    0 => [1.0, 0.0, -dy],
                    1 => [0.0, 1.0, dx],
                    _ => [0.0, 0.0, 1.0],
                };
                modes[3 * e..3 * e + 3].copy_from_slice(&row);
                any = true;
            }
            if any {
                let last = eqs
                    .iter()
                    .filter(|&&e| e < self.n)
                    .max()
                    .expect("a free dof");
                ptr.push(last + 1);
            }
        };
        for p in 0..np {
            add_node(&self.eq[3 * p..3 * p + 3], particles.x[p]);
        }
        for (b, body) in bodies.iter().enumerate() {
            add_node(&self.body_eq[b], body.centre);
        }
        (Nodes { ptr }, modes)
    }

    /// K as a matrix.
    pub fn matrix<'a>(&'a self, values: &'a [f64]) -> SparseColMatRef<'a, usize, f64> {
        SparseColMatRef::new(self.symbolic.as_ref(), values)
    }

    /// The frame of the committed configuration.
    pub fn frame(
        &self,
        particles: &Particles,
        contacts: &ContactList,
        bodies: &[Cylinder; 3],
    ) -> Frame {
        let (normals, openings): (Vec<[f64; 2]>, Vec<f64>) = contacts
            .pairs
            .par_iter()
            .map(|&[i, j]| {
                let (i, j) = (i as usize, j as usize);
                let (xi, xj) = (particles.x[i], particles.x[j]);
                let d = [xj[0] - xi[0], xj[1] - xi[1]];
                let dist = d[0].hypot(d[1]);
                let opening = dist - particles.radius[i] - particles.radius[j];
                ([d[0] / dist, d[1] / dist], opening)
            })
            .unzip();
        let m = self.body_pairs.len();
        let mut body_offsets = Vec::with_capacity(m);
        let mut body_reach = Vec::with_capacity(m);
        let mut body_heights = Vec::with_capacity(m);
        // In the order of `body_pairs`: each body's candidates.
        for body in bodies {
            let c = body.centre;
            for (k, &p) in body.candidates().iter().enumerate() {
                let x = particles.x[p];
                body_offsets.push([x[0] - c[0], x[1] - c[1]]);
                body_reach.push(body.radius + particles.radius[p]);
                body_heights.push(body.contact_heights().map(|h| h[k]));
            }
        }
        Frame {
            normals,
            openings,
            body_offsets,
            body_reach,
            body_heights,
        }
    }

    /// Body pair k at the increment: the normal n_b (body → disk), the distance and the
    /// overlap δ_b = R + r_p − |x_p − c|, exact in the positions; for a vertical contact
    /// n_b = (0, ±1), δ_b = h_p − |y_p − c_y| and the distance ∞ (no curvature).
    fn body_contact(&self, frame: &Frame, k: usize, delta: &[f64]) -> ([f64; 2], f64, f64) {
        let (b, p) = self.body_pairs[k];
        let (dp, dc) = (self.disk_increment(delta, p), self.body_increment(delta, b));
        let o = frame.body_offsets[k];
        let d = [o[0] + dp[0] - dc[0], o[1] + dp[1] - dc[1]];
        contact_geometry(d, frame.body_reach[k], frame.body_heights[k])
    }

    /// The increment of disk p's (u_x, u_y, θ) in `delta` (0 for a held dof, and for a dof
    /// beyond `delta`'s length: a correction of K's unknowns only has no seated entries).
    pub fn disk_increment(&self, delta: &[f64], p: usize) -> [f64; 3] {
        [0, 1, 2].map(|k| self.value(delta, self.eq[3 * p + k]))
    }

    /// Whether body b's c_x is seated ([`StaticLattice::seat`]) rather than solved for.
    pub fn is_seated(&self, b: usize) -> bool {
        self.body_dofs[b][0] == BodyDof::Seated
    }

    /// The increment of body b's (c_x, c_y) in `delta`.
    pub fn body_increment(&self, delta: &[f64], b: usize) -> [f64; 2] {
        [0, 1].map(|k| self.value(delta, self.body_eq[b][k]))
    }

    fn value(&self, delta: &[f64], e: usize) -> f64 {
        delta.get(e).copied().unwrap_or(0.0)
    }

    /// Seat the seated bodies: set each one's c_x in `delta` so that its contacts' horizontal
    /// forces cancel, h(c_x) = Σ_p max(δ_b, 0) n_x = 0 with the disks and c_y at `delta`: the
    /// nearest sign change of h (a body on a disk's top is in an unstable equilibrium, still a
    /// static one), bracketed within
    /// ±2 r̄ of `around[b]` (its value before the Newton update: a body on a single disk has
    /// no stiffness along the contact's tangent, and K's correction of its c_x can be
    /// anything). An error when no root is there (the body slides off its seat).
    ///
    /// A body whose c_x moved by at most `keep` (mm) from `around` keeps Newton's value (K
    /// has its c_x: seating it then would spoil Newton's convergence).
    pub fn seat(
        &self,
        frame: &Frame,
        delta: &mut [f64],
        around: [f64; 3],
        keep: f64,
    ) -> Result<(), String> {
        for (b, centre) in around.iter().enumerate() {
            let e = self.body_eq[b][0];
            if !self.is_seated(b) || (delta[e] - centre).abs() <= keep {
                continue;
            }
            let pairs: Vec<usize> = (0..self.body_pairs.len())
                .filter(|&k| self.body_pairs[k].0 == b)
                .collect();
            let mut trial = delta.to_vec();
            // h(c_x), and whether the body touches a disk there (where it touches none, h = 0
            // is no seat: the body would carry nothing).
            let mut h = |cx: f64| -> (f64, bool) {
                trial[e] = cx;
                pairs.iter().fold((0.0, false), |(h, touching), &k| {
                    let (n, _, overlap) = self.body_contact(frame, k, &trial);
                    (h + overlap.max(0.0) * n[0], touching || overlap > 0.0)
                })
            };
            let reach = 2.0 * self.mean_radius;
            let (h0, _) = h(*centre);
            if h0 == 0.0 {
                // No force along x (no contact, or balanced): seated where it is.
                delta[e] = *centre;
                continue;
            }
            // The nearest sign change of h where the body touches, scanning outwards in steps
            // of r̄/50 on both sides.
            let step = 0.02 * self.mean_radius;
            let opposite =
                |(v, touching): (f64, bool)| touching && (v == 0.0 || v.signum() != h0.signum());
            let mut bracket = None;
            let mut k = 1.0;
            while bracket.is_none() && k * step <= reach {
                for side in [-1.0, 1.0] {
                    let x = centre + side * k * step;
                    if opposite(h(x)) {
                        bracket = Some((x - side * step, x));
                        break;
                    }
                }
                k += 1.0;
            }
            let Some((mut lo, mut hi)) = bracket else {
                return Err(format!(
                    "body {b} finds no seat within {reach:.3} mm (its contacts push it one way \
                     only: it slides off the beam's face)"
                ));
            };
            // Bisection: h(lo) has h0's sign (or the body touches nothing there), h(hi) the
            // other (or 0) with a contact.
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if opposite(h(mid)) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            delta[e] = hi;
        }
        Ok(())
    }

    /// f_int and K at the increment `delta` from the committed
    /// `contacts` histories in `frame` (see the module documentation).
    pub fn evaluate(
        &self,
        frame: &Frame,
        test: &TestParts<'_>,
        delta: &[f64],
        matrix: Matrix,
    ) -> Evaluation {
        let terms = self.contact_terms(frame, test, delta, matrix);
        let mut f_int = vec![0.0; self.n];
        let mut values = vec![0.0; self.nnz()];
        let indefinite = self.add_contacts(test.contacts, &terms, &mut f_int, &mut values);
        let bodies = self.add_bodies(frame, test.bodies, delta, &mut f_int, &mut values);
        let foundation_stored = (test.foundation).map_or(0.0, |f| {
            self.add_foundation(f, test.particles, delta, &mut f_int, &mut values)
        });
        self.add_regularization(test.law, delta, &mut f_int, &mut values);
        let sliding = terms.iter().any(|t| t.3);
        Evaluation {
            unsymmetric: sliding && matrix == Matrix::Tangent,
            f_int,
            values,
            responses: terms.into_iter().map(|(r, _, _, _)| r).collect(),
            body_forces: bodies.forces,
            body_overlaps: bodies.overlaps,
            body_normals: bodies.normals,
            foundation_stored,
            sliding,
            indefinite,
        }
    }

    /// Each contact's law response at δ = δ⁰ + B d, B's two rows and D (`matrix`'s).
    fn contact_terms(
        &self,
        frame: &Frame,
        test: &TestParts<'_>,
        delta: &[f64],
        matrix: Matrix,
    ) -> Vec<ContactTerm> {
        let (radius, contacts, law) = (&test.particles.radius, test.contacts, test.law);
        contacts
            .pairs
            .par_iter()
            .zip(&contacts.history)
            .zip(&frame.normals)
            .zip(&frame.openings)
            .map(|((([i, j], h), n), u0)| {
                let (i, j) = (*i as usize, *j as usize);
                let t = [-n[1], n[0]];
                let (ri, rj) = (radius[i], radius[j]);
                let b = [
                    [-n[0], -n[1], 0.0, n[0], n[1], 0.0],
                    [-t[0], -t[1], -ri, t[0], t[1], -rj],
                ];
                let (di, dj) = (self.disk_increment(delta, i), self.disk_increment(delta, j));
                let d = [di[0], di[1], di[2], dj[0], dj[1], dj[2]];
                let dot = |row: &[f64; 6]| row.iter().zip(&d).map(|(a, b)| a * b).sum::<f64>();
                let (un, us) = (u0 + dot(&b[0]), h.shear + dot(&b[1]));
                let full = law.tangent(un, us, h);
                let slides = full[0][1] != full[1][0];
                let d = match matrix {
                    Matrix::Tangent => full,
                    Matrix::SymmetricTangent => [[full[0][0], 0.0], [0.0, full[1][1]]],
                };
                (law.eval(un, us, h), b, d, slides)
            })
            .collect()
    }

    /// f_int += Bᵀ F and K += Bᵀ D B of every contact; whether K may be indefinite.
    fn add_contacts(
        &self,
        contacts: &ContactList,
        terms: &[ContactTerm],
        f_int: &mut [f64],
        values: &mut [f64],
    ) -> bool {
        let mut indefinite = false;
        for (c, ([i, j], (r, b, dm, _))) in contacts.pairs.iter().zip(terms).enumerate() {
            if r.normal == 0.0 && r.shear == 0.0 && *dm == [[0.0; 2]; 2] {
                continue;
            }
            let (i, j) = (*i as usize, *j as usize);
            let local: [usize; 6] = [0, 1, 2, 3, 4, 5].map(|a| {
                let p = if a < 3 { i } else { j };
                self.eq[3 * p + a % 3]
            });
            for (a, &e) in local.iter().enumerate() {
                if e != FIXED {
                    f_int[e] += b[0][a] * r.normal + b[1][a] * r.shear;
                }
            }
            indefinite |= dm[0][0] < 0.0;
            let slots = &self.contact_slots[36 * c..36 * c + 36];
            for a in 0..6 {
                let db = [
                    dm[0][0] * b[0][a] + dm[0][1] * b[1][a],
                    dm[1][0] * b[0][a] + dm[1][1] * b[1][a],
                ];
                for row in 0..6 {
                    let s = slots[6 * row + a];
                    if s != NO_SLOT {
                        values[s as usize] += b[0][row] * db[0] + b[1][row] * db[1];
                    }
                }
            }
        }
        indefinite
    }

    /// f_int and K of the body contacts (exact in the positions, see the module
    /// documentation); each pair's force k max(δ_b, 0), overlap δ_b and normal n_b.
    fn add_bodies(
        &self,
        frame: &Frame,
        bodies: &[Cylinder; 3],
        delta: &[f64],
        f_int: &mut [f64],
        values: &mut [f64],
    ) -> BodyContacts {
        let m = self.body_pairs.len();
        let contacts: Vec<_> = (0..m).map(|k| self.body_contact(frame, k, delta)).collect();
        // A body of vertical contact that touches the beam has no near pairs in K: its
        // candidates stay, and one that hovers within NEAR_GAP of touching for many
        // increments would hold Newton to a linear rate (measured on the small beam: 0.92 per
        // iteration, with a spurious spring k to the ground under a face disk).
        let touches = [0, 1, 2].map(|b| {
            (self.body_pairs.iter().zip(&contacts)).any(|(&(c, _), t)| c == b && t.2 > 0.0)
        });
        let (mut forces, mut overlaps, mut normals) = (
            Vec::with_capacity(m),
            Vec::with_capacity(m),
            Vec::with_capacity(m),
        );
        for (k, &(bi, p)) in self.body_pairs.iter().enumerate() {
            let (n, dist, overlap) = contacts[k];
            let bvec = [-n[0], -n[1], n[0], n[1]];
            let kb = bodies[bi].stiffness;
            let force = kb * overlap.max(0.0);
            forces.push(force);
            overlaps.push(overlap);
            normals.push(n);
            let vertical = frame.body_heights[k].is_some();
            let near = if vertical && touches[bi] {
                0.0
            } else {
                NEAR_GAP * self.mean_radius
            };
            if overlap <= -near {
                continue;
            }
            // A = k n nᵀ − (k δ/d)(I − n nᵀ) (the second term only while touching), and the
            // pair's 4 × 4 block [A −A; −A A] over (Δx_p, Δc).
            let g = if overlap > 0.0 {
                kb * overlap / dist
            } else {
                0.0
            };
            let a = [
                [
                    kb * n[0] * n[0] - g * (1.0 - n[0] * n[0]),
                    kb * n[0] * n[1] + g * n[0] * n[1],
                ],
                [
                    kb * n[1] * n[0] + g * n[1] * n[0],
                    kb * n[1] * n[1] - g * (1.0 - n[1] * n[1]),
                ],
            ];
            let local = [
                self.eq[3 * p],
                self.eq[3 * p + 1],
                self.body_eq[bi][0],
                self.body_eq[bi][1],
            ];
            for (a, &e) in local.iter().enumerate() {
                if e != FIXED {
                    f_int[e] += force * bvec[a];
                }
            }
            let slots = &self.body_slots[16 * k..16 * k + 16];
            for row in 0..4 {
                for col in 0..4 {
                    let s = slots[4 * row + col];
                    if s != NO_SLOT {
                        let sign = if (row < 2) == (col < 2) { 1.0 } else { -1.0 };
                        values[s as usize] += sign * a[row % 2][col % 2];
                    }
                }
            }
        }
        BodyContacts {
            forces,
            overlaps,
            normals,
        }
    }

    /// f_int += g + A u_I and K += A of each block of the foundation; U_far.
    fn add_foundation(
        &self,
        foundation: &Foundation,
        particles: &Particles,
        delta: &[f64],
        f_int: &mut [f64],
        values: &mut [f64],
    ) -> f64 {
        let increment = |d: usize| self.value(delta, self.eq[d]);
        let mut stored = foundation.rest_energy;
        for (block, slots) in foundation.blocks.iter().zip(&self.foundation_slots) {
            let (_, au, energy) = block.response(particles, increment);
            stored += energy;
            let m = block.dofs.len();
            for (i, &d) in block.dofs.iter().enumerate() {
                let e = self.eq[d];
                if e == FIXED {
                    continue;
                }
                f_int[e] += block.g[i] + au[i];
                for (j, a) in block.a.col_as_slice(i).iter().enumerate() {
                    // Row j of column i: slot (j, i) of the row-major n_b × n_b slots.
                    let s = slots[m * j + i];
                    if s != NO_SLOT {
                        values[s as usize] += a;
                    }
                }
            }
        }
        stored
    }

    /// The regularization ε Δ on every unknown (ε = REGULARIZATION K_n, θ: × r̄²) in f_int
    /// and K.
    fn add_regularization(
        &self,
        law: &ContactLaw,
        delta: &[f64],
        f_int: &mut [f64],
        values: &mut [f64],
    ) {
        let eps = REGULARIZATION * law.kn();
        let (cp, ri) = (self.symbolic.col_ptr(), self.symbolic.row_idx());
        let r2 = self.mean_radius * self.mean_radius;
        for e in 0..self.n {
            let scale = if self.rotation[e] { r2 } else { 1.0 };
            f_int[e] += eps * scale * delta[e];
            let col = &ri[cp[e]..cp[e + 1]];
            let d = col
                .binary_search(&e)
                .expect("the diagonal is in the pattern");
            values[cp[e] + d] += eps * scale;
        }
    }
}
