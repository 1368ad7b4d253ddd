//! The angle-of-repose trial's pieces that outlive a run: the particles as the heap's measurement
//! takes them, and how a trial ended. The trial itself is an ordinary scene whose `time.until`
//! carries the spec's stopping rule ([`crate::rest`], `soil-and-repose.md` §3): a run of it stops when
//! the heap is at rest, and the calibration's campaign plans, runs and resumes it like any other.

use crate::repose::Sphere;
use soilbin_dem::Simulation;

/// Why a trial ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Every particle slow and the angle steady (the spec's rule).
    AtRest,
    /// The longest time reached first.
    MaxTime,
}

/// The particles as the measurement takes them.
pub fn spheres(sim: &Simulation) -> Vec<Sphere> {
    let p = sim.particles();
    (0..p.len())
        .map(|i| Sphere {
            position: p.position[i],
            radius: p.radius[i],
            speed: p.velocity[i].length(),
        })
        .collect()
}
