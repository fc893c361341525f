//! The contact list: candidate pairs from a cell grid with a skin (a Verlet list), each pair's
//! [`ContactHistory`] carried across rebuilds, and the per-particle adjacency that sums the
//! contact forces in a fixed order: the contacts of p are those where p is second (a list of
//! indices, [`ContactList::as_second`]), then its row, where p is first (a range of the sorted
//! pairs, [`ContactList::first_of_row`]) — ascending index, since every (i, p) has i < p.
//!
//! A pair (i, j), i < j, is a candidate when |x_j − x_i| < r_i + r_j + skin. The list stays
//! valid while no particle has moved more than skin/2 since it was built (two particles then
//! approach by less than the skin); [`ContactList::needs_rebuild`] checks that. Bonded pairs
//! stay in the list at any distance until their bond breaks. Cells have the side
//! 2 r_max + skin, so every candidate of a particle lies in its own or the 8 adjacent cells.
//! Pairs are sorted by (i, j): the order, and so every sum, is the same on any thread count.
//!
//! A list may leave out the pairs between two *passive* particles (index ≥ `passive_from`,
//! [`ContactList::set_passive_from`]): a condensed beam's layer, whose mutual contacts are in
//! the far field's condensed stiffness (`bpm::foundation`).

use super::contact::ContactHistory;
use super::particles::Particles;
use crate::error::{Error, Result};
use rayon::prelude::*;

/// The contacts of a packing.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactList {
    /// Candidate pairs (i < j), sorted.
    pub pairs: Vec<[u32; 2]>,
    /// The committed history of each pair.
    pub history: Vec<ContactHistory>,
    /// Verlet skin (mm).
    skin: f64,
    /// Centres when the list was built (mm).
    built_at: Vec<[f64; 2]>,
    /// How many times the list was built (a change tells a caller that particles moved by up
    /// to skin/2 since its own last look).
    builds: u64,
    /// Pairs of two particles with index ≥ this are never candidates (`usize::MAX`: none).
    passive_from: usize,
    /// CSR adjacency: the contacts of particle p are `members[start[p]..start[p + 1]]`,
    /// ascending contact index, each with the side (0: p is i, 1: p is j).
    start: Vec<usize>,
    members: Vec<(u32, u8)>,
    /// Row starts of the sorted pairs: the contacts (p, j) are `rows[p]..rows[p + 1]`.
    rows: Vec<usize>,
    /// The contacts (i, p) of particle p as the second one: `seconds[second_start[p]..
    /// second_start[p + 1]]`, ascending index (4 bytes a contact: what the force sum reads).
    second_start: Vec<usize>,
    seconds: Vec<u32>,
}

impl ContactList {
    /// The list of `particles` with the given skin (mm), no bonds.
    ///
    /// # Panics
    /// If the skin is negative or not finite (a programming error: the skin of a given input
    /// goes through [`ContactList::try_new`], which reports it).
    pub fn new(particles: &Particles, skin: f64) -> Self {
        match Self::try_new(particles, skin) {
            Ok(list) => list,
            Err(e) => panic!("{e}"),
        }
    }

    /// The list of `particles` with the given skin (mm), no bonds; an input error if the skin
    /// is negative or not finite (a negative skin would miss touching pairs).
    pub fn try_new(particles: &Particles, skin: f64) -> Result<Self> {
        let mut list = ContactList {
            pairs: Vec::new(),
            history: Vec::new(),
            skin: valid_skin(skin)?,
            built_at: Vec::new(),
            builds: 0,
            passive_from: usize::MAX,
            start: Vec::new(),
            members: Vec::new(),
            rows: Vec::new(),
            second_start: Vec::new(),
            seconds: Vec::new(),
        };
        list.rebuild(particles);
        Ok(list)
    }

    /// The list rebuilt with another skin (mm); histories and bonds are kept.
    ///
    /// # Panics
    /// If the skin is negative or not finite, as [`ContactList::new`].
    pub fn set_skin(&mut self, particles: &Particles, skin: f64) {
        if let Err(e) = valid_skin(skin) {
            panic!("{e}");
        }
        self.skin = skin;
        self.rebuild(particles);
    }

    /// The Verlet skin (mm).
    pub fn skin(&self) -> f64 {
        self.skin
    }

    /// How many times the list has been built.
    pub fn builds(&self) -> u64 {
        self.builds
    }

    /// Leave out the pairs of two particles with index ≥ `first` from every rebuild (the
    /// list's present pairs stay as they are).
    pub fn set_passive_from(&mut self, first: usize) {
        self.passive_from = first;
    }

    /// The first passive particle (`usize::MAX` when none is).
    pub fn passive_from(&self) -> usize {
        self.passive_from
    }

    /// The centres at the last build (mm).
    pub fn built_at(&self) -> &[[f64; 2]] {
        &self.built_at
    }

    /// A list from its saved parts (a checkpoint): pairs, histories, skin, the centres at its
    /// last build and the build count, for `n` particles. The adjacency is derived.
    pub fn from_parts(
        pairs: Vec<[u32; 2]>,
        history: Vec<ContactHistory>,
        skin: f64,
        built_at: Vec<[f64; 2]>,
        builds: u64,
        n: usize,
    ) -> Self {
        let mut list = ContactList {
            pairs,
            history,
            skin,
            built_at,
            builds,
            passive_from: usize::MAX,
            start: Vec::new(),
            members: Vec::new(),
            rows: Vec::new(),
            second_start: Vec::new(),
            seconds: Vec::new(),
        };
        list.index(n);
        list
    }

    /// Whether some particle moved more than skin/2 since the last build.
    pub fn needs_rebuild(&self, particles: &Particles) -> bool {
        let limit = 0.25 * self.skin * self.skin;
        particles
            .x
            .par_iter()
            .zip(&self.built_at)
            .with_min_len(4096)
            .any(|(x, b)| (x[0] - b[0]).powi(2) + (x[1] - b[1]).powi(2) > limit)
    }

    /// Find the candidates again; keep the history of the pairs that remain and every bonded
    /// pair.
    pub fn rebuild(&mut self, particles: &Particles) {
        let found = candidates(particles, self.skin, self.passive_from);
        let bonded = self
            .pairs
            .iter()
            .zip(&self.history)
            .filter(|(_, h)| h.bonded)
            .map(|(p, _)| *p);
        let mut pairs: Vec<[u32; 2]> = found.into_iter().chain(bonded).collect();
        pairs.sort_unstable();
        pairs.dedup();
        // Merge-join the old (sorted) pairs into the new ones.
        let mut history = Vec::with_capacity(pairs.len());
        let mut old = self.pairs.iter().zip(&self.history).peekable();
        for pair in &pairs {
            while old.next_if(|(p, _)| *p < pair).is_some() {}
            match old.next_if(|(p, _)| *p == pair) {
                Some((_, h)) => history.push(*h),
                None => history.push(ContactHistory::default()),
            }
        }
        self.pairs = pairs;
        self.history = history;
        self.built_at = particles.x.clone();
        self.builds += 1;
        self.index(particles.len());
    }

    /// Bond every pair whose gap |x_j − x_i| − r_i − r_j is at most `tolerance` (mm).
    /// Returns the number of bonds.
    pub fn bond_within(&mut self, particles: &Particles, tolerance: f64) -> usize {
        let mut count = 0;
        for (pair, h) in self.pairs.iter().zip(self.history.iter_mut()) {
            if gap(particles, *pair) <= tolerance {
                *h = ContactHistory {
                    bonded: true,
                    ..ContactHistory::default()
                };
                count += 1;
            }
        }
        count
    }

    /// The contacts of particle p: (contact index, side).
    pub fn of_particle(&self, p: usize) -> &[(u32, u8)] {
        &self.members[self.start[p]..self.start[p + 1]]
    }

    /// The index of the first contact (i, j) with i ≥ p (p ≤ the number of particles): the
    /// contacts whose first particle is p are `first_of_row(p)..first_of_row(p + 1)`.
    pub fn first_of_row(&self, p: usize) -> usize {
        self.rows[p]
    }

    /// The contacts (i, p), i < p, of particle p, ascending index. With the row of p they are
    /// its contacts in ascending index: every (i, p) comes before the row of p (i < p).
    pub fn as_second(&self, p: usize) -> &[u32] {
        &self.seconds[self.second_start[p]..self.second_start[p + 1]]
    }

    /// The CSR adjacency, the row starts and the second-particle lists from the pairs
    /// (counting sorts: ascending contact index per particle).
    fn index(&mut self, n: usize) {
        let mut start = vec![0usize; n + 1];
        let mut rows = vec![0usize; n + 1];
        let mut second_start = vec![0usize; n + 1];
        for [i, j] in &self.pairs {
            start[*i as usize + 1] += 1;
            start[*j as usize + 1] += 1;
            rows[*i as usize + 1] += 1;
            second_start[*j as usize + 1] += 1;
        }
        for p in 0..n {
            start[p + 1] += start[p];
            rows[p + 1] += rows[p];
            second_start[p + 1] += second_start[p];
        }
        let mut next = second_start.clone();
        let mut seconds = vec![0u32; self.pairs.len()];
        for (c, [_, j]) in self.pairs.iter().enumerate() {
            seconds[next[*j as usize]] = c as u32;
            next[*j as usize] += 1;
        }
        self.rows = rows;
        self.second_start = second_start;
        self.seconds = seconds;
        let mut next = start.clone();
        let mut members = vec![(0u32, 0u8); start[n]];
        for (c, [i, j]) in self.pairs.iter().enumerate() {
            for (p, side) in [(*i as usize, 0u8), (*j as usize, 1u8)] {
                members[next[p]] = (c as u32, side);
                next[p] += 1;
            }
        }
        self.start = start;
        self.members = members;
    }
}

/// u_n = |x_j − x_i| − r_i − r_j (mm).
pub fn gap(particles: &Particles, [i, j]: [u32; 2]) -> f64 {
    let (i, j) = (i as usize, j as usize);
    let d = [
        particles.x[j][0] - particles.x[i][0],
        particles.x[j][1] - particles.x[i][1],
    ];
    // √(d_x² + d_y²): coordinates are far from overflow.
    (d[0] * d[0] + d[1] * d[1]).sqrt() - particles.radius[i] - particles.radius[j]
}

/// The skin if it is finite and ≥ 0, else an input error naming it.
fn valid_skin(skin: f64) -> Result<f64> {
    if skin.is_finite() && skin >= 0.0 {
        Ok(skin)
    } else {
        Err(Error::input(format!(
            "bpm contact list: the Verlet skin must be a finite number ≥ 0 (mm), got {skin}"
        )))
    }
}

/// Every pair closer than r_i + r_j + skin but of two particles ≥ `passive_from`, sorted, by a
/// cell grid of side 2 r_max + skin.
fn candidates(particles: &Particles, skin: f64, passive_from: usize) -> Vec<[u32; 2]> {
    let n = particles.len();
    if n == 0 {
        return Vec::new();
    }
    let h = 2.0 * particles.max_radius() + skin;
    let (lo, hi) = particles.x.iter().fold(
        ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]),
        |(lo, hi), x| {
            (
                [lo[0].min(x[0]), lo[1].min(x[1])],
                [hi[0].max(x[0]), hi[1].max(x[1])],
            )
        },
    );
    let nx = (((hi[0] - lo[0]) / h).floor() as usize) + 1;
    let ny = (((hi[1] - lo[1]) / h).floor() as usize) + 1;
    let cell_of = |x: &[f64; 2]| {
        let cx = (((x[0] - lo[0]) / h) as usize).min(nx - 1);
        let cy = (((x[1] - lo[1]) / h) as usize).min(ny - 1);
        (cx, cy)
    };
    // Counting sort of the particles into cells (ascending index within a cell).
    let mut start = vec![0usize; nx * ny + 1];
    let cells: Vec<(usize, usize)> = particles.x.iter().map(cell_of).collect();
    for (cx, cy) in &cells {
        start[cy * nx + cx + 1] += 1;
    }
    for c in 0..nx * ny {
        start[c + 1] += start[c];
    }
    let mut next = start.clone();
    let mut members = vec![0u32; n];
    for (p, (cx, cy)) in cells.iter().enumerate() {
        members[next[cy * nx + cx]] = p as u32;
        next[cy * nx + cx] += 1;
    }
    let per_particle: Vec<Vec<[u32; 2]>> = (0..n)
        .into_par_iter()
        .map(|i| {
            let (cx, cy) = cells[i];
            let mut found = Vec::new();
            for y in cy.saturating_sub(1)..(cy + 2).min(ny) {
                for x in cx.saturating_sub(1)..(cx + 2).min(nx) {
                    let c = y * nx + x;
                    for &j in &members[start[c]..start[c + 1]] {
                        let passive = i >= passive_from && j as usize >= passive_from;
                        if (j as usize) > i && !passive && gap(particles, [i as u32, j]) < skin {
                            found.push([i as u32, j]);
                        }
                    }
                }
            }
            found.sort_unstable();
            found
        })
        .collect();
    per_particle.concat()
}
