//! `soilbin calibrate CAMPAIGN.ron`: the surface-energy calibration on this machine, its trials a
//! campaign directory in the output folder, with a progress bar over the trials.

use crate::CliError;
use soilbin_campaign::calibration::file::load_campaign;
use soilbin_campaign::calibration::report::summary;
use soilbin_campaign::calibration::run_campaign;
use soilbin_campaign::calibration::trials::open_trials;
use soilbin_campaign::campaign::plan::preflight;
use std::path::Path;

/// `soilbin calibrate CAMPAIGN [--slurm …]`.
pub fn calibrate(
    campaign: &Path,
    quiet: bool,
    slurm: Option<crate::campaign_cmd::SlurmArgs>,
) -> Result<(), CliError> {
    let c = load_campaign(campaign).map_err(CliError::scene)?;
    let slurm = slurm.map(|a| a.options()).transpose()?;
    let dir = open_trials(&c).map_err(CliError::failed)?;
    let f = preflight(&dir, 100).map_err(CliError::failed)?;
    println!("the campaign so far: {}", f.report());
    let bar = crate::progress_bar(quiet, "trials of the calibration (as planned so far)");
    let o = run_campaign(&c, slurm, &|done, planned| {
        bar.set_length(planned as u64);
        bar.set_position(done as u64);
    })
    .map_err(CliError::failed)?;
    bar.finish_and_clear();
    println!("{}", summary(&o));
    for f in &o.files {
        println!("wrote {}", f.display());
    }
    println!(
        "{} trials in the campaign directory {} (`soilbin campaign status` reads it; a rerun finds them done)",
        o.calibration.trials.len(),
        c.output_dir().display()
    );
    Ok(())
}
