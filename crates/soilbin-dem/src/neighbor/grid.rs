//! The cell grid of a rebuild: cells of one edge over the particles' box, and the order of its axes
//! in the linear cell index (by which the particles are sorted).

use glam::DVec3;
use serde::{Deserialize, Serialize};

/// How the grid orders its axes in the linear cell index, and so the order of the particles, which
/// are sorted by cell. The order changes which particles are neighbours in memory, so the order of
/// every force sum and every run's bits; a run keeps the order it started with (checkpoint layout 7
/// records it, and restarts of older layouts continue in theirs).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum GridOrder {
    /// x fastest, then y, then z: every run before checkpoint layout 7, and their restarts.
    WorldAxes,
    /// The axis with the fewest cells fastest and the one with the most slowest (ties in world
    /// order), so that a cell's forward neighbours, and so a row's partners, lie as few particles
    /// away as the box allows: in a long bin the neighbour along its length is one cross-section
    /// of cells away rather than one plan layer. Every new run.
    #[default]
    ByCellCount,
}

/// The cell grid.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid {
    origin: DVec3,
    inv_h: f64,
    /// Cells along each grid axis, fastest first.
    pub(crate) dims: [usize; 3],
    /// The world axis (0 x, 1 y, 2 z) of each grid axis, fastest first.
    axes: [usize; 3],
}

impl Grid {
    /// The grid of cells of edge `h` from `origin` over `extent`, its axes in `order`.
    pub(crate) fn new(origin: DVec3, h: f64, extent: DVec3, order: GridOrder) -> Self {
        let n = (extent / h).floor() + DVec3::ONE;
        let world = [n.x as usize, n.y as usize, n.z as usize];
        let mut axes = [0, 1, 2];
        if order == GridOrder::ByCellCount {
            // a stable sort: equal counts keep the world order
            axes.sort_by_key(|&a| world[a]);
        }
        Grid {
            origin,
            inv_h: 1.0 / h,
            dims: axes.map(|a| world[a]),
            axes,
        }
    }

    /// The cell of world point `x`, in grid axes.
    #[inline(always)]
    pub(crate) fn coords(&self, x: DVec3) -> [usize; 3] {
        let r = ((x - self.origin) * self.inv_h).to_array();
        [0, 1, 2].map(|k| (r[self.axes[k]] as usize).min(self.dims[k] - 1))
    }

    /// The linear index of a cell given in grid axes.
    #[inline(always)]
    pub(crate) fn linear(&self, c: [usize; 3]) -> usize {
        (c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]
    }

    /// Along each grid axis, the first and last cell that world points within `d` of `x` can lie
    /// in: `x`'s own cell, and each neighbour whose shared face lies nearer than `d` (a point
    /// outside the grid, held in its edge cells, keeps both neighbours).
    pub(crate) fn reach_cells(&self, x: DVec3, d: f64) -> [(usize, usize); 3] {
        let r = ((x - self.origin) * self.inv_h).to_array();
        // in cells, with a margin for the rounding of r
        let dn = d * self.inv_h * (1.0 + 1e-9) + 1e-9;
        std::array::from_fn(|k| {
            let (rk, last) = (r[self.axes[k]], self.dims[k] - 1);
            let c = (rk as usize).min(last);
            let inside = rk >= c as f64 && rk < (c + 1) as f64;
            let o = rk - c as f64;
            let lo = if inside && o >= dn {
                c
            } else {
                c.saturating_sub(1)
            };
            let hi = if inside && 1.0 - o >= dn {
                c
            } else {
                (c + 1).min(last)
            };
            (lo, hi)
        })
    }

    /// Number of cells.
    pub(crate) fn cells(&self) -> usize {
        self.dims[0] * self.dims[1] * self.dims[2]
    }
}

/// The 13 forward neighbour offsets of the half stencil, in grid axes (the cells after the own cell
/// in linear order): the order in which the pair search visits them (`pairs.rs` scans them as runs
/// of consecutive cells, and its test holds it to this order).
#[cfg(test)]
pub(crate) const HALF_STENCIL: [[i64; 3]; 13] = [
    [1, 0, 0],
    [-1, 1, 0],
    [0, 1, 0],
    [1, 1, 0],
    [-1, -1, 1],
    [0, -1, 1],
    [1, -1, 1],
    [-1, 0, 1],
    [0, 0, 1],
    [1, 0, 1],
    [-1, 1, 1],
    [0, 1, 1],
    [1, 1, 1],
];

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_axis_with_the_most_cells_varies_slowest() {
        // a bin 2.0 m long, 0.6 m wide and 0.15 m deep, cells of 7 mm: z fastest, then y, then x
        let extent = DVec3::new(2.0, 0.6, 0.15);
        let g = Grid::new(DVec3::ZERO, 7e-3, extent, GridOrder::ByCellCount);
        assert_eq!(g.axes, [2, 1, 0]);
        assert_eq!(g.dims, [22, 86, 286]);
        // the world point's cell in grid axes, and the linear index with z fastest
        let c = g.coords(DVec3::new(10.5e-3, 3.5e-3, 17.5e-3));
        assert_eq!(c, [2, 0, 1]);
        assert_eq!(g.linear(c), 22 * 86 + 2);
        // equal counts keep the world order
        let cube = Grid::new(DVec3::ZERO, 1.0, DVec3::splat(3.5), GridOrder::ByCellCount);
        assert_eq!(cube.axes, [0, 1, 2]);
    }

    #[test]
    fn reach_cells_keep_the_neighbours_whose_face_is_near() {
        // cells of 1 m, 5 × 4 × 3 of them, x fastest
        let g = Grid::new(
            DVec3::ZERO,
            1.0,
            DVec3::new(4.5, 3.5, 2.5),
            GridOrder::WorldAxes,
        );
        assert_eq!(g.dims, [5, 4, 3]);
        // the middle of cell (2, 1, 1): a reach under half a cell stays in it
        let x = DVec3::new(2.5, 1.5, 1.5);
        assert_eq!(g.reach_cells(x, 0.4), [(2, 2), (1, 1), (1, 1)]);
        assert_eq!(g.reach_cells(x, 0.6), [(1, 3), (0, 2), (0, 2)]);
        // 0.2 from the low x face and 0.1 from the high z face
        let x = DVec3::new(2.2, 1.5, 1.9);
        assert_eq!(g.reach_cells(x, 0.3), [(1, 2), (1, 1), (1, 2)]);
        // a face exactly at the reach is kept (the margin), the grid's edges bound the cells
        let at_reach = DVec3::new(1.25, 1.5, 1.5);
        assert_eq!(g.reach_cells(at_reach, 0.25), [(0, 1), (1, 1), (1, 1)]);
        let edge = DVec3::new(4.9, 0.1, 2.5);
        assert_eq!(g.reach_cells(edge, 0.3), [(4, 4), (0, 0), (2, 2)]);
        // outside the grid (held in its edge cells): both neighbours, whatever the reach
        let out = g.reach_cells(DVec3::new(-1.0, 9.0, 1.5), 0.1);
        assert_eq!(out, [(0, 1), (2, 3), (1, 1)]);
    }

    #[test]
    fn the_world_order_keeps_x_fastest() {
        let extent = DVec3::new(2.0, 0.6, 0.15);
        let g = Grid::new(DVec3::ZERO, 7e-3, extent, GridOrder::WorldAxes);
        assert_eq!(g.dims, [286, 86, 22]);
        let c = g.coords(DVec3::new(10.5e-3, 3.5e-3, 17.5e-3));
        assert_eq!(c, [1, 0, 2]);
        assert_eq!(g.linear(c), 2 * 286 * 86 + 1);
    }
}
