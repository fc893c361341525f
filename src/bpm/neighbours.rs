//! The contact list: candidate pairs from a cell grid with a skin (a Verlet list), each pair's
//! [`ContactHistory`] carried across rebuilds, and the per-particle adjacency that sums the
//! contact forces in a fixed order.
//!
//! A pair (i, j), i < j, is a candidate when |x_j − x_i| < r_i + r_j + skin. The list stays
//! valid while no particle has moved more than skin/2 since it was built (two particles then
//! approach by less than the skin); [`ContactList::needs_rebuild`] checks that. Bonded pairs
//! stay in the list at any distance until their bond breaks. Cells have the side
//! 2 r_max + skin, so every candidate of a particle lies in its own or the 8 adjacent cells.
//! Pairs are sorted by (i, j): the order, and so every sum, is the same on any thread count.

use super::contact::ContactHistory;
use super::particles::Particles;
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
    /// CSR adjacency: the contacts of particle p are `members[start[p]..start[p + 1]]`,
    /// ascending contact index, each with the side (0: p is i, 1: p is j).
    start: Vec<usize>,
    members: Vec<(u32, u8)>,
}

impl ContactList {
    /// The list of `particles` with the given skin (mm), no bonds.
    pub fn new(particles: &Particles, skin: f64) -> Self {
        let mut list = ContactList {
            pairs: Vec::new(),
            history: Vec::new(),
            skin,
            built_at: Vec::new(),
            builds: 0,
            start: Vec::new(),
            members: Vec::new(),
        };
        list.rebuild(particles);
        list
    }

    /// The list rebuilt with another skin (mm); histories and bonds are kept.
    pub fn set_skin(&mut self, particles: &Particles, skin: f64) {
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
            start: Vec::new(),
            members: Vec::new(),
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
            .any(|(x, b)| (x[0] - b[0]).powi(2) + (x[1] - b[1]).powi(2) > limit)
    }

    /// Find the candidates again; keep the history of the pairs that remain and every bonded
    /// pair.
    pub fn rebuild(&mut self, particles: &Particles) {
        let found = candidates(particles, self.skin);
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

    /// The CSR adjacency from the pairs (counting sort: ascending contact index per particle).
    fn index(&mut self, n: usize) {
        let mut start = vec![0usize; n + 1];
        for [i, j] in &self.pairs {
            start[*i as usize + 1] += 1;
            start[*j as usize + 1] += 1;
        }
        for p in 0..n {
            start[p + 1] += start[p];
        }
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
    d[0].hypot(d[1]) - particles.radius[i] - particles.radius[j]
}

/// Every pair closer than r_i + r_j + skin, sorted, by a cell grid of side 2 r_max + skin.
fn candidates(particles: &Particles, skin: f64) -> Vec<[u32; 2]> {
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
                        if (j as usize) > i && gap(particles, [i as u32, j]) < skin {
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
