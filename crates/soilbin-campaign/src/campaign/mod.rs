//! Campaigns: many independent trials of one template scene, planned into a directory, run here
//! (`campaign run`) or as a Slurm job array whose tasks each run one trial (`campaign submit`), their
//! responses read from the trials' logs and analysed.
//!
//! A campaign directory is the whole state: `manifest.json` (the trials, their parameters, who
//! planned them), `campaign.ron` (the file it was planned from), and one folder a trial
//! (`trials/0007/`: its scene, its log segments, its lock, its `result.json`). A killed runner, a
//! second runner or another machine carries on from it.
//!
//! The rooms: [`file`] (the campaign file), [`design`] (where the points go), [`plan`] (trial scenes
//! and the manifest), [`trial`] (one trial: lock, resume, responses), [`runner`] (this machine, and
//! the status), [`slurm`] (job arrays), [`archive`] (the record without the logs), [`rescore`] (the responses read again), [`responses`] (numbers from logs; [`shear`] for the shear box, [`surface`] for a bed's height), [`analysis`] ([`mohr`]
//! for the Mohr–Coulomb envelope; [`inversion`] and [`gp`] for the calibration's surrogates; [`refine`]
//! for its verification rounds).

pub mod analysis;
pub mod archive;
pub mod calibrate;
pub mod design;
pub mod file;
pub mod gp;
pub mod heap;
pub mod inversion;
pub mod linalg;
pub mod material;
pub mod mohr;
pub mod plan;
pub mod profile;
pub mod refine;
pub mod rescore;
pub mod responses;
pub mod runner;
pub mod shear;
pub mod slurm;
pub mod stats;
pub mod surface;
pub mod trial;

pub use archive::{archive, Archived};
pub use file::{load_campaign_file, CampaignFile, LoadedCampaignFile};
pub use plan::{plan, Manifest, Planned};
pub use runner::{run_all, run_some, status, RunSummary, Standing, Status};
pub use trial::{run_trial, run_trial_until, TrialResult, TrialState};
