//! Stage 4: the gather and the second half kick.

use super::*;

/// Stage 4: gather every contribution per particle in a fixed order, then the second half kick.
/// Returns the index of the first particle whose state is not finite, if any.
pub(crate) fn gather_kick(
    p: &mut Particles,
    nb: &Neighbours,
    gravity: DVec3,
    dt: f64,
    rolling: &mut [(DVec3, f64)],
    at_rest_limiter: bool,
) -> Option<usize> {
    let half = 0.5 * dt;
    let n = p.len();
    // what lets the loop index without bounds checks (the row totals are the pair stage's, sized
    // to n there)
    assert!(
        nb.fits_recorded(p) && rolling.len() == n && nb.pairs.row_total.len() == n,
        "{LISTS_UNFIT}"
    );
    let pl = &nb.pairs;
    let wl = &nb.walls;
    let Particles {
        velocity,
        angular_velocity,
        inv_mass,
        inv_inertia,
        force,
        torque,
        ..
    } = p;
    velocity
        .par_chunks_mut(ROW_CHUNK)
        .zip(angular_velocity.par_chunks_mut(ROW_CHUNK))
        .zip(force.par_chunks_mut(ROW_CHUNK))
        .zip(torque.par_chunks_mut(ROW_CHUNK))
        .zip(rolling.par_chunks_mut(ROW_CHUNK))
        .enumerate()
        .map(|(ch, ((((v, w), f), t), roll))| {
            let base = ch * ROW_CHUNK;
            let mut bad = None;
            // the chunks of equally long arrays are equally long
            let (w, f, t, roll) = (
                &mut w[..v.len()],
                &mut f[..v.len()],
                &mut t[..v.len()],
                &mut roll[..v.len()],
            );
            for k in 0..v.len() {
                let i = base + k;
                // SAFETY (every `at` of this loop): the lists fit the particles (asserted above),
                // so i < n indexes every per-particle array, each particle's range of pair and
                // wall outputs lies in the lists and each pair index is a pair of the list
                let (inv_m, inv_i) = unsafe { (*at(inv_mass, i), *at(inv_inertia, i)) };
                let row = unsafe { at(&pl.row_total, i) };
                let mut fi = gravity / inv_m + row.force;
                let mut ti = row.torque;
                let mut limit = row.rolling;
                let (lo, hi) = unsafe { (*at(&pl.second_start, i), *at(&pl.second_start, i + 1)) };
                for x in lo..hi {
                    let q = unsafe { *at(&pl.second_pairs, x as usize) };
                    let o = unsafe { at(&pl.out, q as usize) };
                    fi -= o.force;
                    ti += o.torque_j;
                    limit += o.rolling_j;
                }
                let (lo, hi) = unsafe { (*at(&wl.start, i), *at(&wl.start, i + 1)) };
                for x in lo..hi {
                    let o = unsafe { at(&wl.out, x as usize) };
                    fi += o.force;
                    ti += o.torque;
                    limit += o.rolling;
                }
                if limit > 0.0 {
                    let tr = if at_rest_limiter {
                        standard_torque(limit, w[k], ti, inv_i, dt)
                    } else {
                        standard_torque_unlimited(limit, w[k])
                    };
                    roll[k] = (tr, limit);
                    ti += tr;
                } else {
                    roll[k] = (DVec3::ZERO, 0.0);
                }
                f[k] = fi;
                t[k] = ti;
                v[k] += half * inv_m * fi;
                w[k] += half * inv_i * ti;
                if bad.is_none() && !(v[k].is_finite() && w[k].is_finite()) {
                    bad = Some(i);
                }
            }
            bad
        })
        .reduce(
            || None,
            |a, b| match (a, b) {
                (Some(x), Some(y)) => Some(x.min(y)),
                (x, None) => x,
                (None, y) => y,
            },
        )
}
