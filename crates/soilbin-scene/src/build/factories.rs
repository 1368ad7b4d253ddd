//! The scene's factories into engine factories: region, radius distribution, amount, schedule, each
//! factory's seed drawn from the scene's.

use super::v3;
use crate::build::materials::Materials;
use crate::error::{key, SceneError, Seg};
use crate::load::LoadedScene;
use crate::schema::{RadiusDef, RegionDef};
use soilbin_dem::{Amount, Factory, RadiusDistribution, Region, Schedule};

/// Every factory, in the file's order.
pub fn factories(ls: &LoadedScene, materials: &Materials) -> Result<Vec<Factory>, SceneError> {
    let s = &ls.scene;
    let mut out = Vec::new();
    for (k, f) in s.factories.iter().enumerate() {
        let p = |field: &str| vec![key("factories"), Seg::Index(k), key(field)];
        let here = vec![key("factories"), Seg::Index(k)];
        let m = materials.id(ls, p("material"), &f.material)?;
        let region = match f.region {
            RegionDef::Box { min, max } => Region::Box {
                min: v3(min),
                max: v3(max),
            },
            RegionDef::Cylinder {
                base,
                axis,
                radius,
                height,
            } => Region::Cylinder {
                base: v3(base),
                axis: v3(axis),
                radius,
                height,
            },
        };
        let radius = match &f.radius {
            RadiusDef::Fixed(r) => RadiusDistribution::Fixed(*r),
            RadiusDef::Uniform { min, max } => RadiusDistribution::Uniform {
                min: *min,
                max: *max,
            },
            RadiusDef::Normal {
                mean,
                std,
                min,
                max,
            } => RadiusDistribution::TruncatedNormal {
                mean: *mean,
                std_dev: *std,
                min: *min,
                max: *max,
            },
            RadiusDef::Table(t) => RadiusDistribution::MassFractions(t.clone()),
        };
        let amount = match (f.count, f.mass) {
            (Some(n), None) => Amount::Count(n),
            (None, Some(kg)) => Amount::Mass(kg),
            _ => {
                return Err(ls.err(&here, "expected exactly one of count and mass"));
            }
        };
        let schedule =
            match (amount, f.rate, f.mass_rate) {
                (_, None, None) => Schedule::AtOnce { time: f.start },
                (Amount::Count(_), Some(r), None) => Schedule::Rate {
                    start: f.start,
                    per_second: r,
                },
                (Amount::Mass(_), None, Some(r)) => Schedule::Rate {
                    start: f.start,
                    per_second: r,
                },
                (Amount::Count(_), _, Some(_)) => {
                    return Err(ls.err(
                        &p("mass_rate"),
                        "mass_rate (kg/s) goes with mass; a factory given by count takes rate \
                     (particles per second)",
                    ))
                }
                (Amount::Mass(_), Some(_), _) => return Err(ls.err(
                    &p("rate"),
                    "rate (particles per second) goes with count; a factory given by mass takes \
                     mass_rate (kg/s)",
                )),
            };
        let seed = s
            .seed
            .wrapping_mul(0x9e37_79b9_7f4a_7c15)
            .wrapping_add(k as u64 + 1);
        let mut fac = Factory::new(&f.name, m, region, radius, amount)
            .with_schedule(schedule)
            .with_velocity(v3(f.velocity))
            .with_seed(seed);
        if let Some(a) = f.attempts {
            fac.attempts = a;
        }
        fac.validate().map_err(|e| ls.err(&here, e.to_string()))?;
        out.push(fac);
    }
    Ok(out)
}
