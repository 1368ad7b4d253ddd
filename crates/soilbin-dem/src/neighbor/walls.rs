//! The particle–wall candidate list, with the history carried from the old list.

use super::{refill, Neighbours, WallOutput, ROW_CHUNK};
use crate::contact::ContactHistory;
use crate::particles::Particles;
use crate::wall::Wall;
use glam::DVec3;
use rayon::prelude::*;

/// Whether world point `x` lies within `reach` of the box `bounds` (always, without a box): the
/// cheap cull before a shape's own candidate search.
#[inline]
fn near(bounds: &Option<(DVec3, DVec3)>, x: DVec3, reach: f64) -> bool {
    match bounds {
        None => true,
        Some((lo, hi)) => {
            let d = (*lo - x).max(x - *hi).max(DVec3::ZERO);
            d.length_squared() <= reach * reach
        }
    }
}

impl Neighbours {
    /// The wall list, its candidates within R + the JKR reach + the skin + `margin` of a wall.
    pub(super) fn build_walls(&mut self, p: &Particles, walls: &[Wall], margin: f64) {
        let n = p.len();
        let extra = self.gap_wall + self.skin + margin;
        self.wall_bounds.clear();
        self.wall_bounds
            .extend(walls.iter().map(|w| w.world_bounds()));
        let bounds = &self.wall_bounds;
        let wl = &mut self.walls;
        refill(&mut wl.start, n + 1, 0);
        if walls.is_empty() {
            for v in [&mut wl.particle, &mut wl.feature] {
                v.clear();
            }
            wl.wall.clear();
            wl.history.clear();
            wl.out.clear();
            wl.geometry.clear();
            return;
        }
        // Pass 1: each chunk of rows' candidates, searched once, and each row's count.
        let chunks = n.div_ceil(ROW_CHUNK);
        let mut found = std::mem::take(&mut self.found_walls);
        found.resize_with(chunks, Vec::new);
        wl.start[1..]
            .par_chunks_mut(ROW_CHUNK)
            .zip(found[..chunks].par_iter_mut())
            .enumerate()
            .for_each(|(ch, (rows, list))| {
                list.clear();
                let mut buf = Vec::with_capacity(16);
                for (k, slot) in rows.iter_mut().enumerate() {
                    let i = ch * ROW_CHUNK + k;
                    let before = list.len();
                    let (x, reach) = (p.position[i], p.radius[i] + extra);
                    for (wi, (w, b)) in walls.iter().zip(bounds).enumerate() {
                        if !near(b, x, reach) {
                            continue;
                        }
                        buf.clear();
                        w.candidates(x, reach, &mut buf);
                        list.extend(buf.iter().map(|&f| (wi as u16, f)));
                    }
                    *slot = (list.len() - before) as u32;
                }
            });
        for i in 0..n {
            wl.start[i + 1] += wl.start[i];
        }
        let total = wl.start[n] as usize;
        refill(&mut wl.particle, total, 0);
        refill(&mut wl.wall, total, 0);
        refill(&mut wl.feature, total, 0);
        refill(&mut wl.history, total, ContactHistory::default());
        refill(&mut wl.out, total, WallOutput::default());
        refill(&mut wl.geometry, total, None);
        // Pass 2: each chunk's candidates copied into the list, the history carried from the old one.
        let old = &self.old_walls;
        let perm = &self.perm;
        let start = &wl.start;
        let mut tasks = Vec::with_capacity(chunks);
        {
            let (mut pa, mut wa, mut fa, mut ha) = (
                &mut wl.particle[..],
                &mut wl.wall[..],
                &mut wl.feature[..],
                &mut wl.history[..],
            );
            for ch in 0..chunks {
                let r0 = ch * ROW_CHUNK;
                let r1 = ((ch + 1) * ROW_CHUNK).min(n);
                let len = (start[r1] - start[r0]) as usize;
                let (p0, p1) = pa.split_at_mut(len);
                let (w0, w1) = wa.split_at_mut(len);
                let (f0, f1) = fa.split_at_mut(len);
                let (h0, h1) = ha.split_at_mut(len);
                tasks.push((r0, r1, p0, w0, f0, h0));
                pa = p1;
                wa = w1;
                fa = f1;
                ha = h1;
            }
        }
        let has_old = !old.start.is_empty();
        tasks
            .into_par_iter()
            .zip(found[..chunks].par_iter())
            .for_each(|((r0, r1, pa, wa, fa, ha), list)| {
                let base = start[r0] as usize;
                for i in r0..r1 {
                    let oi = perm[i] as usize;
                    for k in start[i] as usize - base..start[i + 1] as usize - base {
                        let (wi, feat) = list[k];
                        pa[k] = i as u32;
                        wa[k] = wi;
                        fa[k] = feat;
                        if has_old && oi + 1 < old.start.len() {
                            for q in old.start[oi] as usize..old.start[oi + 1] as usize {
                                if old.wall[q] == wi && old.feature[q] == feat {
                                    ha[k] = old.history[q];
                                    break;
                                }
                            }
                        }
                    }
                }
            });
        self.found_walls = found;
    }
}
