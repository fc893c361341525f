//! A spatial order of the disks: the Morton (Z-order) curve through a square grid laid over
//! the centres, so that disks close in the plane get close ids, and so do their contacts (the
//! contact list is sorted by (i, j)).
//!
//! Cell of the grid: side h (mm), the cell of x is c = ⌊(x − x_min)/h⌋ per axis (clamped to
//! 0..2³²). The key of a disk interleaves the bits of (c_x, c_y): bit b of c_x goes to bit
//! 2b of the key, bit b of c_y to bit 2b + 1. Disks are ordered by (key, previous index): a
//! fixed order computed with exact operations (one subtraction, one division and a floor per
//! coordinate), so the same centres give the same order on any machine and thread count.

/// The indices of `centres` in Morton order over a grid of side `cell` (mm), ties (disks in
/// one cell) in ascending index. `cell` must be finite and > 0 (the caller's radius).
pub fn morton_order(centres: &[[f64; 2]], cell: f64) -> Vec<usize> {
    debug_assert!(cell.is_finite() && cell > 0.0);
    let lo = centres.iter().fold([f64::INFINITY; 2], |lo, x| {
        [lo[0].min(x[0]), lo[1].min(x[1])]
    });
    let coordinate = |x: f64, lo: f64| ((x - lo) / cell).floor().clamp(0.0, u32::MAX as f64) as u32;
    let mut keyed: Vec<(u64, usize)> = centres
        .iter()
        .enumerate()
        .map(|(k, x)| {
            let key = spread(coordinate(x[0], lo[0])) | (spread(coordinate(x[1], lo[1])) << 1);
            (key, k)
        })
        .collect();
    keyed.sort_unstable();
    keyed.into_iter().map(|(_, k)| k).collect()
}

/// The bits of `v` moved to the even positions of a u64 (bit b → bit 2b).
fn spread(v: u32) -> u64 {
    let mut x = u64::from(v);
    x = (x | (x << 16)) & 0x0000_FFFF_0000_FFFF;
    x = (x | (x << 8)) & 0x00FF_00FF_00FF_00FF;
    x = (x | (x << 4)) & 0x0F0F_0F0F_0F0F_0F0F;
    x = (x | (x << 2)) & 0x3333_3333_3333_3333;
    x = (x | (x << 1)) & 0x5555_5555_5555_5555;
    x
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn spread_puts_bit_b_at_bit_2b() {
        for b in 0..32 {
            assert_eq!(spread(1 << b), 1u64 << (2 * b), "bit {b}");
        }
        assert_eq!(spread(u32::MAX), 0x5555_5555_5555_5555);
    }

    #[test]
    fn a_grid_is_ordered_along_the_z_curve() {
        // The 4 × 4 grid of unit cells, given row by row: the Z-curve visits the 2 × 2
        // quadrants in the order (0,0), (1,0), (0,1), (1,1), each of them likewise.
        let centres: Vec<[f64; 2]> = (0..4)
            .flat_map(|y| (0..4).map(move |x| [x as f64 + 0.5, y as f64 + 0.5]))
            .collect();
        let order = morton_order(&centres, 1.0);
        let cells: Vec<(usize, usize)> = order.iter().map(|&k| (k % 4, k / 4)).collect();
        let z = [
            (0, 0),
            (1, 0),
            (0, 1),
            (1, 1),
            (2, 0),
            (3, 0),
            (2, 1),
            (3, 1),
            (0, 2),
            (1, 2),
            (0, 3),
            (1, 3),
            (2, 2),
            (3, 2),
            (2, 3),
            (3, 3),
        ];
        assert_eq!(cells, z);
    }

    #[test]
    fn disks_in_one_cell_keep_their_order_and_every_index_appears_once() {
        let centres = [[0.1, 0.1], [5.0, 5.0], [0.2, 0.3], [0.05, 0.9], [5.5, 5.2]];
        assert_eq!(morton_order(&centres, 1.0), vec![0, 2, 3, 1, 4]);
        assert!(morton_order(&[], 1.0).is_empty());
    }
}
