//! The bed's surface height of a particle frame (the `BedHeight` response): the mean over square
//! columns of about two mean diameters of the highest sphere top in each occupied column.
//!
//! The columns tile the measured rectangle in whole cells: its width and depth are each divided
//! into the whole number of cells nearest to two mean diameters (at least one), so every column
//! is the same size. A grid anchored elsewhere (at the origin, as before 2026-12-24) cuts the
//! rectangle's last row and column down to slivers a fraction of a millimetre wide: such a column
//! holds a sphere or two from anywhere in the bed's depth, its "highest top" lies below the
//! surface, and the mean came out 3.4 and 5.9 mm low on two blade beds (docs/validation.md).

use soilbin_cosim::repose::Sphere;

/// The surface height (m) of the spheres whose centres lie in the xy rectangle `min`–`max` (a side
/// not given is bounded by those spheres' centres); None when no sphere lies there.
pub fn bed_height(s: &[Sphere], min: Option<(f64, f64)>, max: Option<(f64, f64)>) -> Option<f64> {
    let within = |x: f64, y: f64| {
        min.is_none_or(|m| x >= m.0 && y >= m.1) && max.is_none_or(|m| x <= m.0 && y <= m.1)
    };
    let chosen: Vec<&Sphere> = s
        .iter()
        .filter(|p| within(p.position.x, p.position.y))
        .collect();
    if chosen.is_empty() {
        return None;
    }
    let target = 4.0 * chosen.iter().map(|p| p.radius).sum::<f64>() / chosen.len() as f64;
    let extent = |axis: fn(&Sphere) -> f64, lo: Option<f64>, hi: Option<f64>| {
        let lo = lo.unwrap_or_else(|| chosen.iter().map(|p| axis(p)).fold(f64::INFINITY, f64::min));
        let hi = hi.unwrap_or_else(|| {
            chosen
                .iter()
                .map(|p| axis(p))
                .fold(f64::NEG_INFINITY, f64::max)
        });
        Cells::new(lo, hi, target)
    };
    let cx = extent(|p| p.position.x, min.map(|m| m.0), max.map(|m| m.0));
    let cy = extent(|p| p.position.y, min.map(|m| m.1), max.map(|m| m.1));
    // occupied columns only (a rectangle far larger than the bed costs nothing), summed row by row
    let mut tops = std::collections::BTreeMap::<(usize, usize), f64>::new();
    for p in chosen {
        let top = tops
            .entry((cy.index(p.position.y), cx.index(p.position.x)))
            .or_insert(f64::NEG_INFINITY);
        *top = top.max(p.position.z + p.radius);
    }
    Some(tops.values().sum::<f64>() / tops.len() as f64)
}

/// One axis of the columns: `count` equal cells from `lo` to `hi`.
struct Cells {
    lo: f64,
    width: f64,
    count: usize,
}

impl Cells {
    /// The whole number of cells nearest to `target` wide (at least one) between `lo` and `hi`.
    fn new(lo: f64, hi: f64, target: f64) -> Cells {
        let span = (hi - lo).max(0.0);
        let count = ((span / target).round() as usize).max(1);
        Cells {
            lo,
            width: span / count as f64,
            count,
        }
    }

    /// The cell of coordinate `x` (the bounds' own cells at either end).
    fn index(&self, x: f64) -> usize {
        if self.width > 0.0 {
            (((x - self.lo) / self.width).floor().max(0.0) as usize).min(self.count - 1)
        } else {
            0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec3;

    /// A bed with a known surface: a top layer of spheres of radius 2.5 mm with their centres at
    /// 150 mm, one in every 5 mm square (jittered by up to ±1 mm), over 0.45 × 0.3 m; below it
    /// spheres of 2–2.8 mm at random, their tops at least 7.5 mm under the top layer's.
    fn bed() -> Vec<Sphere> {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64
        };
        let mut s = Vec::new();
        for i in 0..90 {
            for j in 0..60 {
                let x = 0.0025 + 0.005 * i as f64 + 0.002 * (uniform() - 0.5);
                let y = 0.0025 + 0.005 * j as f64 + 0.002 * (uniform() - 0.5);
                s.push(sphere(x, y, 0.15, 0.0025));
            }
        }
        for _ in 0..60_000 {
            let r = 0.002 + 0.0008 * uniform();
            let (x, y) = (0.45 * uniform(), 0.3 * uniform());
            s.push(sphere(x, y, (0.145 - r) * uniform(), r));
        }
        s
    }

    fn sphere(x: f64, y: f64, z: f64, radius: f64) -> Sphere {
        Sphere {
            position: DVec3::new(x, y, z),
            radius,
            speed: 0.0,
        }
    }

    #[test]
    fn whole_columns_read_the_top_layer_wherever_the_rectangle_ends() {
        let s = bed();
        // the mean radius is not 2.5 mm, so two mean diameters do not divide these rectangles
        let mean_r = s.iter().map(|p| p.radius).sum::<f64>() / s.len() as f64;
        assert!((4.0 * mean_r - 0.01).abs() > 1e-5, "{mean_r}");
        for (min, max) in [
            ((0.02, 0.1), (0.3, 0.2)),
            ((0.02, 0.1), (0.3003, 0.2002)),
            ((0.013, 0.051), (0.377, 0.249)),
        ] {
            let h = bed_height(&s, Some(min), Some(max)).unwrap();
            assert!((h - 0.1525).abs() < 1e-12, "{min:?}–{max:?}: {h}");
        }
        // unbounded: the columns span the centres
        let h = bed_height(&s, None, None).unwrap();
        assert!((h - 0.1525).abs() < 1e-12, "{h}");
    }

    #[test]
    fn a_grid_anchored_at_the_origin_would_read_low() {
        // the rule this module replaced: cells of two mean diameters counted from the origin, which
        // cuts slivers off a rectangle that ends 0.2 mm past a cell; kept here to show that the
        // test above can fail
        let s = bed();
        let cell_of = |min: (f64, f64), max: (f64, f64)| {
            let inside: Vec<&Sphere> = s
                .iter()
                .filter(|p| (min.0..=max.0).contains(&p.position.x))
                .filter(|p| (min.1..=max.1).contains(&p.position.y))
                .collect();
            let cell = 4.0 * inside.iter().map(|p| p.radius).sum::<f64>() / inside.len() as f64;
            (inside, cell)
        };
        let min = (0.02, 0.1);
        let (_, cell) = cell_of(min, (0.3, 0.2));
        let max = (
            (0.3 / cell).floor() * cell + 2e-4,
            (0.2 / cell).floor() * cell + 2e-4,
        );
        let (inside, cell) = cell_of(min, max);
        let mut tops = std::collections::BTreeMap::<(i64, i64), f64>::new();
        for p in &inside {
            let key = (
                (p.position.x / cell).floor() as i64,
                (p.position.y / cell).floor() as i64,
            );
            let t = tops.entry(key).or_insert(f64::NEG_INFINITY);
            *t = t.max(p.position.z + p.radius);
        }
        let old = tops.values().sum::<f64>() / tops.len() as f64;
        let new = bed_height(&s, Some(min), Some(max)).unwrap();
        assert!((new - 0.1525).abs() < 1e-12, "{new}");
        assert!(new - old > 1e-3, "old {old}, new {new}");
    }

    #[test]
    fn a_rectangle_far_larger_than_the_bed_reads_its_top() {
        let s = bed();
        let h = bed_height(&s, Some((-1e6, -1e6)), Some((1e6, 1e6))).unwrap();
        // the cells then fall where they may across the bed's edges, whose part-columns can hold a
        // sphere below the top layer: within a mean radius of it (it reads 0.15155), never above
        assert!(h <= 0.1525 + 1e-12 && 0.1525 - h < 0.0025, "{h}");
    }

    #[test]
    fn one_sphere_and_none() {
        let s = [sphere(0.1, 0.1, 0.05, 0.002)];
        assert_eq!(bed_height(&s, None, None), Some(0.05 + 0.002));
        assert_eq!(bed_height(&s, Some((0.2, 0.2)), None), None);
    }
}
