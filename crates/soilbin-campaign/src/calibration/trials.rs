//! Funnel trials as a campaign (`docs/campaigns.md`): the calibration's output folder is a campaign
//! directory — `template.ron` (the funnel trial, its stopping rule in `time.until`), `campaign.ron`
//! (the soil's surface energy by path, the responses), `manifest.json`, and one folder a trial
//! (`trials/0003/scene.ron`, its log segments, lock and `result.json`). Each (surface energy, seed)
//! the search asks for is found there or added, then run by the campaign's runner: a trial done is
//! never rerun, a killed one resumes from its last checkpoint, two runners never run the same trial,
//! and `soilbin campaign status DIR` tells where it stands.

use super::file::{LoadedCampaign, TrialDef};
use super::funnel::{trial_heights, trial_scene};
use super::radii::max_radius;
use super::{Arching, Observation, TrialOutcome, TrialRequest};
use crate::campaign::design::DesignDef;
use crate::campaign::file::{AnalysisDef, CampaignFile, ParameterDef, Scale};
use crate::campaign::heap::repose_of_log;
use crate::campaign::plan::{add_trials, plan, Manifest, MANIFEST};
use crate::campaign::responses::{ResponseDef, Stat, Window};
use crate::campaign::runner::{run_some, status, Standing};
use crate::campaign::slurm::{submit_for, SlurmOptions};
use crate::campaign::trial::{read_result, TrialResult};
use crate::campaign::{load_campaign_file, LoadedCampaignFile};
use crate::error::TrialRunError;
use soilbin_cosim::repose::{Repose, ReposeOptions};
use soilbin_cosim::trial::Ending;
use soilbin_cosim::StopFlag;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The responses every funnel trial records.
pub mod response {
    /// The heap's angle of repose (deg).
    pub const ANGLE: &str = "angle_deg";
    /// The fraction of the particles still above the funnel's outlet.
    pub const HELD: &str = "held_fraction";
    /// Steps taken.
    pub const STEPS: &str = "steps";
    /// Particles at the end.
    pub const PARTICLES: &str = "particles";
}

/// One measured funnel trial.
#[derive(Debug, Clone, PartialEq)]
pub struct FunnelResult {
    /// The heap's measurement.
    pub repose: Repose,
    /// Simulated time at the end (s).
    pub time: f64,
    /// Wall-clock seconds (of the last run of its log segments).
    pub wall: f64,
    /// Particle-steps computed.
    pub particle_steps: f64,
    /// How it ended.
    pub ending: Ending,
    /// Its log (the last segment).
    pub log: PathBuf,
}

impl Observation for FunnelResult {
    fn angle_deg(&self) -> f64 {
        self.repose.mean_deg
    }
}

impl FunnelResult {
    /// The four views' angles (+x, −x, +y, −y), None where rejected.
    pub fn views(&self) -> [Option<f64>; 4] {
        let mut v = [None; 4];
        for (k, name) in ["+x", "-x", "+y", "-y"].iter().enumerate() {
            v[k] = self
                .repose
                .views
                .iter()
                .find(|p| p.name == *name)
                .and_then(|p| p.angle_deg);
        }
        v
    }
}

/// The heap's measurement as the trial's campaign reads it (the funnel's plate, the file's bins).
fn angle_response(t: &TrialDef) -> ResponseDef {
    ResponseDef::AngleOfRepose {
        plate_z: Some(0.0),
        plate_radius: Some(0.5 * t.funnel.plate_diameter),
        bin_diameters: Some(t.measure.bin_diameters),
        min_bins: Some(t.measure.min_bins),
        min_r2: Some(t.measure.min_r2),
        sectors: Some(t.measure.sectors),
    }
}

/// The campaign the calibration's trials belong to: the soil's surface energy by path over the
/// starting levels (the search adds levels outside them as it needs), the responses of a funnel
/// trial, a table.
pub fn trial_campaign(c: &LoadedCampaign) -> CampaignFile {
    let d = &c.def;
    let t = &d.trial;
    let mut levels = d.surface_energy_levels.clone();
    levels.sort_by(f64::total_cmp);
    levels.dedup();
    let lo = levels.first().copied().unwrap_or(0.0);
    let hi = levels.last().copied().unwrap_or(1.0);
    let diag = |field: &str| ResponseDef::Series {
        topic: "/diagnostics".into(),
        field: field.into(),
        stat: Stat::Final,
        window: Window::All,
    };
    let mut responses = BTreeMap::new();
    responses.insert(response::ANGLE.to_string(), angle_response(t));
    responses.insert(
        response::HELD.to_string(),
        ResponseDef::FractionAbove {
            z: trial_heights(t).0,
        },
    );
    responses.insert(response::STEPS.to_string(), diag("step"));
    responses.insert(response::PARTICLES.to_string(), diag("particles"));
    CampaignFile {
        name: d.name.clone(),
        template: "template.ron".into(),
        parameters: vec![ParameterDef {
            path: format!("interactions[{0},{0}].surface_energy", t.soil),
            range: (lo, if hi > lo { hi } else { lo + 1.0 }),
            name: Some("surface_energy".into()),
            scale: Scale::Linear,
        }],
        derived: vec![],
        design: DesignDef::Levels(vec![levels]),
        seeds: d.seeds_per_level,
        design_seed: 1,
        responses,
        checkpoint_every: None,
        analysis: AnalysisDef::Table,
    }
}

/// The calibration's campaign directory (its output folder), planned on first use with the starting
/// levels; one planned from another campaign file or trial is refused, never mixed in.
pub fn open_trials(c: &LoadedCampaign) -> Result<PathBuf, TrialRunError> {
    let dir = c.output_dir();
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source| TrialRunError::Io { path, source }
    };
    std::fs::create_dir_all(&dir).map_err(io(&dir))?;
    let levels = &c.def.surface_energy_levels;
    let first = levels.iter().copied().fold(f64::INFINITY, f64::min);
    let scene = trial_scene(
        c,
        if first.is_finite() { first } else { 0.0 },
        1,
        "trial.mcap",
    );
    let pretty = ron::ser::PrettyConfig::default().struct_names(true);
    let body = ron::ser::to_string_pretty(&scene, pretty.clone())
        .map_err(|e| TrialRunError::Scene("template.ron".into(), e.to_string()))?;
    let template = format!(
        "// The funnel trial of `soilbin calibrate {}`: each trial sets the soil's surface energy\n\
         // and seed; `soilbin run` runs it until the heap is at rest (time.until) or time.end.\n{body}",
        c.path.display()
    );
    let campaign = trial_campaign(c);
    let campaign_text = format!(
        "// The trials of `soilbin calibrate {}` as a campaign; the search adds trials as it goes.\n{}",
        c.path.display(),
        ron::ser::to_string_pretty(&campaign, pretty)
            .map_err(|e| TrialRunError::Scene("campaign.ron".into(), e.to_string()))?
    );
    let (template_path, campaign_path) = (dir.join("template.ron"), dir.join("campaign.ron"));
    if dir.join(MANIFEST).exists() {
        let same = |p: &Path, text: &str| {
            std::fs::read_to_string(p).is_ok_and(|t| strip_comment(&t) == strip_comment(text))
        };
        if !(same(&template_path, &template) && same(&campaign_path, &campaign_text)) {
            return Err(TrialRunError::OtherCampaign(dir));
        }
        return Ok(dir);
    }
    std::fs::write(&template_path, &template).map_err(io(&template_path))?;
    std::fs::write(&campaign_path, &campaign_text).map_err(io(&campaign_path))?;
    let lc: LoadedCampaignFile = load_campaign_file(&campaign_path)?;
    plan(&lc, &dir)?;
    Ok(dir)
}

/// A generated file without its leading comment lines (which name the file it came from).
fn strip_comment(text: &str) -> String {
    text.lines()
        .skip_while(|l| l.starts_with("//"))
        .collect::<Vec<_>>()
        .join("\n")
}

/// The trial of `r` in the campaign: the planned or added one with its surface energy (bit for bit),
/// seed and kind, else a new one.
fn trial_of(dir: &Path, r: &TrialRequest) -> Result<usize, TrialRunError> {
    let m = Manifest::read(dir)?;
    let found = m.trials.iter().find(|t| {
        t.seed == r.seed
            && t.verification == r.verification
            && t.values.first().map(|v| v.to_bits()) == Some(r.surface_energy.to_bits())
    });
    match found {
        Some(t) => Ok(t.index),
        None => Ok(add_trials(dir, &[r.surface_energy], &[r.seed], r.verification)?[0].index),
    }
}

/// Who runs a batch of trials.
#[derive(Debug, Clone)]
pub enum Runner {
    /// This machine, `jobs` trials at once (each on its own share of the cores).
    Here {
        /// Trials at once.
        jobs: usize,
    },
    /// A Slurm cluster: each batch a job array over its trials not done, waited for
    /// (`sbatch --wait`) before the search goes on.
    Slurm(SlurmOptions),
}

/// Runs a batch of trials in the campaign directory `dir` and reads what each gave. `progress`
/// hears (trials of the batch finished, trials in the batch).
pub fn run_batch(
    c: &LoadedCampaign,
    dir: &Path,
    batch: &[TrialRequest],
    runner: &Runner,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> Result<Vec<TrialOutcome<FunnelResult>>, TrialRunError> {
    let indices = batch
        .iter()
        .map(|r| trial_of(dir, r))
        .collect::<Result<Vec<_>, _>>()?;
    match runner {
        Runner::Here { jobs } => {
            // a trial that failed before (an instability) is run again: the search needs it
            let summary = run_some(dir, &indices, *jobs, true, &StopFlag::default(), progress)?;
            if let Some((id, why)) = summary.failed.first() {
                return Err(TrialRunError::Failed(id.clone(), why.clone()));
            }
        }
        Runner::Slurm(o) => {
            // failed trials are in the array too: each removes its failed.json when it starts
            submit_for(dir, o, Some(&indices), true)?;
            progress(indices.len(), indices.len());
        }
    }
    let m = Manifest::read(dir)?;
    let st = status(dir)?;
    indices
        .iter()
        .map(|&k| {
            let id = &m.trials[k].id;
            let tdir = dir.join("trials").join(id);
            let Some(result) = read_result(&tdir) else {
                return Err(match &st.trials[k].1 {
                    Standing::Failed(why) => TrialRunError::Failed(id.clone(), why.clone()),
                    Standing::Running => TrialRunError::Busy(id.clone()),
                    s => TrialRunError::NotFinished(id.clone(), format!("{s:?}")),
                });
            };
            outcome(c, &tdir, id, &result)
        })
        .collect()
}

/// What one finished trial gave: a heap measured again from its last frame (the four views for the
/// table), or an arched funnel.
fn outcome(
    c: &LoadedCampaign,
    tdir: &Path,
    id: &str,
    result: &TrialResult,
) -> Result<TrialOutcome<FunnelResult>, TrialRunError> {
    let t = &c.def.trial;
    let value = |name: &str| {
        result
            .responses
            .get(name)
            .cloned()
            .unwrap_or(Err(format!("no `{name}`")))
    };
    let log = tdir.join(
        result
            .segments
            .last()
            .map(String::as_str)
            .unwrap_or("trial.mcap"),
    );
    let particles = value(response::PARTICLES).unwrap_or(t.count as f64);
    if let Err(why) = value(response::ANGLE) {
        let held = value(response::HELD).unwrap_or(0.0);
        if held > 0.05 {
            return Ok(TrialOutcome::Arched(Arching {
                held: (held * particles).round() as usize,
                total: particles as usize,
            }));
        }
        return Err(TrialRunError::Unmeasurable(id.to_string(), why));
    }
    let options = ReposeOptions {
        plate_z: Some(0.0),
        bin_diameters: t.measure.bin_diameters,
        min_bins: t.measure.min_bins,
        min_r2: t.measure.min_r2,
        sectors: t.measure.sectors,
        ..ReposeOptions::default()
    };
    let heap = repose_of_log(&log, None, &options, Some(0.5 * t.funnel.plate_diameter))
        .map_err(|e| TrialRunError::Unmeasurable(id.to_string(), e.to_string()))?;
    // a heap up to the outlet is joined to the soil in the funnel: its angle is the funnel's
    let (outlet_z, d_max) = (trial_heights(t).0, 2.0 * max_radius(&t.radius));
    if heap.repose.height >= outlet_z - d_max {
        return Err(TrialRunError::Choked {
            trial: id.to_string(),
            height: heap.repose.height,
            outlet: outlet_z,
        });
    }
    let at_rest = soilbin_log::read_summary(&log)
        .ok()
        .and_then(|s| {
            s.metadata
                .get("rest")
                .and_then(|r| r.get("at_rest").cloned())
        })
        .is_some_and(|v| v == "true");
    Ok(TrialOutcome::Measured(FunnelResult {
        repose: heap.repose,
        time: heap.time,
        wall: result.wall_s,
        particle_steps: value(response::STEPS).unwrap_or(0.0) * particles,
        ending: if at_rest {
            Ending::AtRest
        } else {
            Ending::MaxTime
        },
        log,
    }))
}
