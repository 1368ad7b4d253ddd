//! The blade benchmark set beside the narrow-tine models (docs/validation.md): the soil's strength
//! from the two shear-box campaigns, the blade campaign's steady forces grouped by case, the
//! integrated model of Godwin & O'Dogherty (2007, `soilbin_soil::godwin::godwin_odogherty`, with
//! its inertial term) fed with that strength and the beds' bulk density, McKyes & Ali's narrow tine
//! (`soilbin_soil::tine::mckyes_ali`) and the static narrow tine on a log-spiral failure
//! (`soilbin_soil::log_spiral::narrow_tine`) beside it, and the tables and plots that compare them
//! ([`report`]). Reads finished campaign directories; runs nothing.

mod report;
pub use report::{plots, report};

use crate::calibration::fit::t975;
use crate::campaign::analysis::analyse;
use crate::campaign::mohr::Envelope;
use crate::campaign::plan::Manifest;
use crate::campaign::trial::read_result;
use crate::error::PlanError;
use soilbin_soil::godwin::godwin_odogherty;
use soilbin_soil::log_spiral::narrow_tine;
use soilbin_soil::tine::mckyes_ali;
pub use soilbin_soil::tine::TineError;
pub use soilbin_soil::{Soil, Tine, TineForces};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The closed-form tine models by name, for the faces over the library (Python): the plane-strain
/// wedge, McKyes & Ali's narrow tine with its inertial term, the log spiral (static) on the
/// blade's width and with the crescents, and Godwin & O'Dogherty's integrated narrow tine.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TineModel {
    /// `"wedge_2d"`: `soilbin_soil::tine::wedge_2d`.
    Wedge2d,
    /// `"mckyes_ali"`: `soilbin_soil::tine::mckyes_ali`.
    McKyesAli,
    /// `"log_spiral"`: `soilbin_soil::log_spiral::passive_2d`.
    LogSpiral,
    /// `"log_spiral_tine"`: `soilbin_soil::log_spiral::narrow_tine`.
    LogSpiralTine,
    /// `"godwin_odogherty"`: `soilbin_soil::godwin::godwin_odogherty`.
    GodwinODogherty,
}

/// A tine model's name that is none of them.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "tine model {0:?}: expected \"wedge_2d\", \"mckyes_ali\", \"log_spiral\", \"log_spiral_tine\" \
     or \"godwin_odogherty\""
)]
pub struct UnknownTineModel(pub String);

impl std::str::FromStr for TineModel {
    type Err = UnknownTineModel;
    fn from_str(name: &str) -> Result<Self, Self::Err> {
        Ok(match name {
            "wedge_2d" => TineModel::Wedge2d,
            "mckyes_ali" => TineModel::McKyesAli,
            "log_spiral" => TineModel::LogSpiral,
            "log_spiral_tine" => TineModel::LogSpiralTine,
            "godwin_odogherty" => TineModel::GodwinODogherty,
            other => return Err(UnknownTineModel(other.into())),
        })
    }
}

impl TineModel {
    /// The forces on `t` in soil `s` at `speed_m_s` (the log spiral is static and ignores it).
    pub fn forces(
        self,
        t: &Tine,
        s: &Soil,
        speed_m_s: f64,
        gravity_m_s2: f64,
    ) -> Result<TineForces, TineError> {
        match self {
            TineModel::Wedge2d => soilbin_soil::tine::wedge_2d(t, s, speed_m_s, gravity_m_s2),
            TineModel::McKyesAli => mckyes_ali(t, s, speed_m_s, gravity_m_s2),
            TineModel::LogSpiral => soilbin_soil::log_spiral::passive_2d(t, s, gravity_m_s2),
            TineModel::LogSpiralTine => narrow_tine(t, s, gravity_m_s2),
            TineModel::GodwinODogherty => godwin_odogherty(t, s, speed_m_s, gravity_m_s2),
        }
    }
}

/// The soil's strength as the shear boxes measured it, with the envelopes it came from.
#[derive(Debug, Clone)]
pub struct Strength {
    /// What the model is fed (cohesion and adhesion clamped at 0 where the fit went below).
    pub soil: Soil,
    /// The soil's peak envelope.
    pub soil_envelope: Envelope,
    /// The soil–steel interface's peak envelope.
    pub interface_envelope: Envelope,
    /// The critical state a steadily ploughed soil is sheared in: the ultimate envelopes (the last
    /// fifth of the box's travel) reduced for flow at constant volume (ψ = 0, Davis 1968:
    /// [`Soil::non_associated`]); `None` when a campaign has no `ultimate` envelope.
    pub critical: Option<Soil>,
}

fn envelope(dir: &Path, name: &str) -> Result<Option<Envelope>, PlanError> {
    Ok(analyse(dir)?.envelopes.into_iter().find(|e| e.name == name))
}

fn peak(dir: &Path) -> Result<Envelope, PlanError> {
    envelope(dir, "peak")?.ok_or_else(|| {
        PlanError::Log(format!(
            "{}: no `peak` Mohr–Coulomb envelope (a MohrCoulomb analysis with enough trials)",
            dir.display()
        ))
    })
}

/// The strength from a soil shear-box campaign and an interface campaign, at `bulk_density`.
pub fn strength(shear: &Path, interface: &Path, bulk_density: f64) -> Result<Strength, PlanError> {
    let s = peak(shear)?;
    let i = peak(interface)?;
    let critical = match (
        envelope(shear, "ultimate")?,
        envelope(interface, "ultimate")?,
    ) {
        (Some(su), Some(iu)) => Some(soil_of(&su, &iu, bulk_density).non_associated(0.0)),
        _ => None,
    };
    Ok(Strength {
        soil: soil_of(&s, &i, bulk_density),
        soil_envelope: s,
        interface_envelope: i,
        critical,
    })
}

/// The soil a soil envelope and an interface envelope describe (cohesion and adhesion clamped at 0).
fn soil_of(soil: &Envelope, interface: &Envelope, bulk_density: f64) -> Soil {
    Soil {
        cohesion_pa: soil.cohesion.0.max(0.0),
        friction_angle_deg: soil.angle_deg.0,
        interface_angle_deg: interface.angle_deg.0,
        adhesion_pa: interface.cohesion.0.max(0.0),
        bulk_density_kg_m3: bulk_density,
    }
}

/// A mean over seeds and its 95 % half-interval (NaN with one seed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Mean {
    /// The mean.
    pub mean: f64,
    /// Its 95 % half-interval (Student's t).
    pub half: f64,
    /// Seeds.
    pub n: usize,
}

fn mean(v: &[f64]) -> Mean {
    let n = v.len();
    let m = v.iter().sum::<f64>() / n as f64;
    let half = if n > 1 {
        let var = v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1) as f64;
        t975(n - 1) * (var / n as f64).sqrt()
    } else {
        f64::NAN
    };
    Mean { mean: m, half, n }
}

/// One blade case: its steady forces over the seeds and the model's.
#[derive(Debug, Clone)]
pub struct BladeCase {
    /// Depth of the tip below each bed's measured surface, mean (m).
    pub depth_m: f64,
    /// Speed (m/s).
    pub speed_m_s: f64,
    /// Steady draft −F_x (N).
    pub draft: Mean,
    /// Each finished trial's bed seed and steady draft (N).
    pub seed_drafts: Vec<(u64, f64)>,
    /// Steady vertical force on the blade, upward positive (N).
    pub lift: Mean,
    /// McKyes & Ali's narrow tine with its inertial term at this depth and speed.
    pub model: TineForces,
    /// Godwin & O'Dogherty's integrated narrow tine at this depth and speed, fed the peak soil.
    pub godwin: TineForces,
    /// The same fed the critical-state soil ([`Strength::critical`]), when there is one.
    pub godwin_critical: Option<TineForces>,
    /// The static narrow tine on the log spiral at this depth (no inertial term).
    pub log_spiral: TineForces,
    /// The same fed the critical-state soil ([`Strength::critical`]), when there is one.
    pub critical: Option<TineForces>,
    /// Wall-clock seconds a trial of this case took, mean over its seeds (of a resumed trial, its
    /// last segment's run only: see `resumed`).
    pub wall_s: f64,
    /// Whether a trial of this case was resumed from a checkpoint (its wall time is then partial).
    pub resumed: bool,
}

/// A number of a trial's result.
fn response(r: &crate::campaign::TrialResult, name: &str) -> Option<f64> {
    r.responses.get(name).and_then(|v| v.as_ref().ok()).copied()
}

/// The blade campaign's mean of response `name` over its finished trials.
pub fn campaign_mean(dir: &Path, name: &str) -> Result<f64, PlanError> {
    let m = Manifest::read(dir)?;
    let v: Vec<f64> = m
        .trials
        .iter()
        .filter_map(|t| read_result(&dir.join("trials").join(&t.id)))
        .filter_map(|r| response(&r, name))
        .collect();
    if v.is_empty() {
        return Err(PlanError::Log(format!(
            "{}: no finished trial has the response `{name}`",
            dir.display()
        )));
    }
    Ok(v.iter().sum::<f64>() / v.len() as f64)
}

/// A design point's speed, and each of its finished trials' seed, depth, draft, lift and wall time;
/// whether any was resumed.
#[derive(Default)]
struct PointSamples {
    speed: f64,
    seeds: Vec<u64>,
    depths: Vec<f64>,
    drafts: Vec<f64>,
    lifts: Vec<f64>,
    walls: Vec<f64>,
    resumed: bool,
}

/// The cases of a blade campaign (parameters `tip_z` and `speed`; responses `fx`, `fz`, `surface`),
/// the blade `width_m` wide, with the model fed `soil`.
pub fn blade_cases(
    dir: &Path,
    width_m: f64,
    soil: &Soil,
    critical: Option<&Soil>,
) -> Result<Vec<BladeCase>, PlanError> {
    let m = Manifest::read(dir)?;
    let col = |name: &str| {
        m.parameters.iter().position(|p| p == name).ok_or_else(|| {
            PlanError::Log(format!(
                "{}: expected a parameter `{name}`, the campaign has {:?}",
                dir.display(),
                m.parameters
            ))
        })
    };
    let (tip, speed) = (col("tip_z")?, col("speed")?);
    let mut points: BTreeMap<usize, PointSamples> = BTreeMap::new();
    for t in &m.trials {
        let Some(r) = read_result(&dir.join("trials").join(&t.id)) else {
            continue;
        };
        let (Some(fx), Some(fz), Some(surface)) = (
            response(&r, "fx"),
            response(&r, "fz"),
            response(&r, "surface"),
        ) else {
            continue;
        };
        let e = points.entry(t.point).or_insert_with(|| PointSamples {
            speed: t.values[speed],
            ..PointSamples::default()
        });
        e.seeds.push(t.seed);
        e.depths.push(surface - t.values[tip]);
        e.drafts.push(-fx);
        e.lifts.push(fz);
        e.walls.push(r.wall_s);
        e.resumed |= r.segments.len() > 1;
    }
    points
        .into_values()
        .map(|p| {
            let (v, depths) = (p.speed, &p.depths);
            let depth = depths.iter().sum::<f64>() / depths.len() as f64;
            let tine = Tine {
                width_m,
                depth_m: depth,
                rake_deg: 90.0,
            };
            let fail = |e: soilbin_soil::tine::TineError| PlanError::Log(e.to_string());
            let model = mckyes_ali(&tine, soil, v, 9.81).map_err(fail)?;
            let log_spiral = narrow_tine(&tine, soil, 9.81).map_err(fail)?;
            let critical_spiral = critical
                .map(|c| narrow_tine(&tine, c, 9.81).map_err(fail))
                .transpose()?;
            let godwin_critical = critical
                .map(|c| godwin_odogherty(&tine, c, v, 9.81).map_err(fail))
                .transpose()?;
            Ok(BladeCase {
                depth_m: depth,
                speed_m_s: v,
                draft: mean(&p.drafts),
                seed_drafts: p
                    .seeds
                    .iter()
                    .copied()
                    .zip(p.drafts.iter().copied())
                    .collect(),
                wall_s: p.walls.iter().sum::<f64>() / p.walls.len() as f64,
                resumed: p.resumed,
                lift: mean(&p.lifts),
                model,
                godwin: godwin_odogherty(&tine, soil, v, 9.81).map_err(fail)?,
                godwin_critical,
                log_spiral,
                critical: critical_spiral,
            })
        })
        .collect()
}

/// Least-squares draft = H₀ + k v² over cases at one depth: (H₀, k), with at least two speeds.
pub fn speed2_fit(cases: &[&BladeCase]) -> Option<(f64, f64)> {
    let speeds: Vec<f64> = cases.iter().map(|c| c.speed_m_s).collect();
    let drafts: Vec<f64> = cases.iter().map(|c| c.draft.mean).collect();
    least_squares_v2(&speeds, &drafts)
}

/// Least-squares y = a + b v² over (speeds, y): (a, b), with at least two distinct speeds.
fn least_squares_v2(speeds: &[f64], y: &[f64]) -> Option<(f64, f64)> {
    if speeds.len() < 2 || speeds.len() != y.len() {
        return None;
    }
    let n = speeds.len() as f64;
    let x: Vec<f64> = speeds.iter().map(|v| v.powi(2)).collect();
    let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    if sxx <= 0.0 {
        return None;
    }
    let k = x
        .iter()
        .zip(y)
        .map(|(a, b)| (a - mx) * (b - my))
        .sum::<f64>()
        / sxx;
    Some((my - k * mx, k))
}

/// [`speed2_fit`] seed by seed over the seeds every case of the group has — each bed's own H₀ and
/// k — as means over the seeds with their 95 % intervals; `None` with fewer than two such seeds.
/// The means equal the fit of the cases' means (least squares is linear in the drafts).
pub fn speed2_fit_by_seed(cases: &[&BladeCase]) -> Option<(Mean, Mean)> {
    let points: Vec<(f64, &[(u64, f64)])> = cases
        .iter()
        .map(|c| (c.speed_m_s, c.seed_drafts.as_slice()))
        .collect();
    seed_fits(&points)
}

/// [`speed2_fit_by_seed`] on (speed, [(seed, draft)]) points.
fn seed_fits(points: &[(f64, &[(u64, f64)])]) -> Option<(Mean, Mean)> {
    let has = |p: &[(u64, f64)], s: u64| p.iter().find(|(t, _)| *t == s).map(|d| d.1);
    let seeds: Vec<u64> = points
        .first()?
        .1
        .iter()
        .map(|(s, _)| *s)
        .filter(|s| points.iter().all(|p| has(p.1, *s).is_some()))
        .collect();
    let speeds: Vec<f64> = points.iter().map(|p| p.0).collect();
    let (mut h0, mut k) = (vec![], vec![]);
    for s in &seeds {
        let drafts: Vec<f64> = points.iter().filter_map(|p| has(p.1, *s)).collect();
        let (a, b) = least_squares_v2(&speeds, &drafts)?;
        h0.push(a);
        k.push(b);
    }
    (seeds.len() >= 2).then(|| (mean(&h0), mean(&k)))
}

/// The mean depth of a group of cases (m).
pub(crate) fn mean_depth(g: &[&BladeCase]) -> f64 {
    g.iter().map(|c| c.depth_m).sum::<f64>() / g.len() as f64
}

/// Groups cases by depth (to the millimetre), shallowest first.
pub(crate) fn by_depth(cases: &[BladeCase]) -> BTreeMap<i64, Vec<&BladeCase>> {
    let mut g: BTreeMap<i64, Vec<&BladeCase>> = BTreeMap::new();
    for c in cases {
        g.entry((c.depth_m * 1e3).round() as i64)
            .or_default()
            .push(c);
    }
    g
}

/// The whole comparison of a finished blade campaign `dir` (a blade `width_m` wide) with the model fed
/// by the soil shear-box campaign `shear` and the interface campaign `interface`, at the beds' mean
/// bulk density (`rho`): writes `analysis/blade-vs-model.md` and the plots; returns the Markdown and
/// the files written.
pub fn compare_blade(
    dir: &Path,
    width_m: f64,
    shear: &Path,
    interface: &Path,
) -> Result<(String, Vec<PathBuf>), PlanError> {
    let s = strength(shear, interface, campaign_mean(dir, "rho")?)?;
    let cases = blade_cases(dir, width_m, &s.soil, s.critical.as_ref())?;
    let out = dir.join("analysis");
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| PlanError::Io { path, source }
    };
    std::fs::create_dir_all(&out).map_err(io(&out))?;
    let md = report(&dir.display().to_string(), width_m, &s, &cases);
    let file = out.join("blade-vs-model.md");
    std::fs::write(&file, &md).map_err(io(&file))?;
    let mut files = vec![file];
    files.extend(plots(&cases, width_m, &s.soil, s.critical.as_ref(), &out)?);
    Ok((md, files))
}

#[cfg(test)]
mod tests {
    use super::{seed_fits, t975};

    #[test]
    fn each_bed_is_fitted_on_its_own_and_the_seeds_give_the_interval() {
        // bed s: draft = (10 + s) + (2 + s) v² exactly; bed 3 lacks one speed, so it is left out
        let v = [0.5, 1.0, 2.0];
        let line = |s: u64, v: f64| (s, (10.0 + s as f64) + (2.0 + s as f64) * v * v);
        let p0 = [line(1, v[0]), line(2, v[0]), line(3, v[0])];
        let p1 = [line(1, v[1]), line(2, v[1])];
        let p2 = [line(2, v[2]), line(1, v[2]), line(3, v[2])];
        let points: Vec<(f64, &[(u64, f64)])> =
            vec![(v[0], &p0[..]), (v[1], &p1[..]), (v[2], &p2[..])];
        let (h0, k) = seed_fits(&points).expect("two seeds at every speed");
        assert_eq!((h0.n, k.n), (2, 2));
        assert!((h0.mean - 11.5).abs() < 1e-12 && (k.mean - 3.5).abs() < 1e-12);
        // two values one apart: standard error 0.5, times Student's t at one degree of freedom
        let half = t975(1) * 0.5;
        assert!((h0.half - half).abs() < 1e-9 && (k.half - half).abs() < 1e-9);
        // one seed common to every speed: no interval to give
        let lone = [line(1, v[1])];
        let points: Vec<(f64, &[(u64, f64)])> = vec![(v[0], &p0[..]), (v[1], &lone[..])];
        assert!(seed_fits(&points).is_none());
    }
}
