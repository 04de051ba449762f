//! tilth-campaign — `tilth calibrate`: the paper's whole calibration study (Processes 2021, 9,
//! 845, §2.3 and §3.1; SPEC §7) as one resumable campaign.
//!
//! campaign.toml → Plackett-Burman screening runs → significant factors (the others held at
//! their middle level) → Box-Behnken / central-composite runs → quadratic model and ANOVA →
//! candidate solutions of ŷ = measured target → verification runs → the chosen set (smallest
//! relative error) → `report.md`, `report.html`, `result.json`.
//!
//! - [`check`]: the check of a campaign before any run (every run's scenario, the response);
//! - [`config`]: the campaign file, validated (errors name the field, value and allowed range);
//! - [`campaign`]: the driver; the campaign directory is the state ([`Campaign::advance`]);
//! - [`executor`]: local child processes, Slurm job arrays, in-process closures;
//! - [`rundir`]: one run's directory and when a run counts as done / failed / pending;
//! - [`lock`]: lock files against two commands on one campaign or one run at a time;
//! - [`stats`]: every call into `tilth-doe`; [`report`]: the report; [`plan`]: the plan and
//!   its cost; [`patch`]: dotted-path edits of the scenario;
//! - [`noise`]: the noise stage (centre-point replicates, σ, the screening's detectable effect
//!   and replicates) and replicated verification; [`target`]: the target with its uncertainty
//!   (a value, a measured mean and SD, replicate measurements, a twin experiment); [`rest`]:
//!   whether a run's response was read at rest;
//! - [`tracking`]: whether the calibrated response follows the quantity it stands for
//!   (`[tracking] reference`), over the screening design points;
//! - [`archive`]: the campaign's record without what it can make again (checkpoints, the
//!   shared bed, unfinished runs), to keep or move a long campaign part-way and resume it;
//! - [`fake_sim`]: a test double of the simulator (Eq. (6) plus seeded noise).
//!
//! Choices where the spec is silent: replicated runs get distinct scenario seeds
//! (`seeds.runs + 1000·stage + index − 1`), because a DEM run is deterministic and identical
//! seeds would make replicates identical; the response-surface factors are the significant
//! ones in campaign-file order, filled up (or trimmed) by p-value to what the design takes;
//! candidates are the optimiser's distinct solutions, picked farthest point first over the
//! solution set and listed nearest the centre first; a run with a summary that says
//! `finished: false` counts as failed; replicates of a design are run in blocks (`screening-001`
//! … `-012` the first replicate, `-013` … `-024` the second), so that the first block's names
//! and scenarios do not depend on how many replicates the noise stage chooses.

pub mod archive;
pub mod campaign;
pub mod check;
pub mod config;
pub mod error;
pub mod executor;
pub mod fake_sim;
pub mod lock;
pub mod noise;
pub mod patch;
pub mod plan;
pub mod report;
pub mod rest;
pub mod result;
pub mod rundir;
pub mod stats;
pub mod target;
pub mod tracking;

pub use campaign::{AdvanceOptions, Campaign, FailedRun, Outcome, RunSpec, StagePlan, StateRecord};
pub use config::CampaignConfig;
pub use error::{CampaignError, Result};
pub use executor::{Dispatch, Executor, InProcessExecutor, Job, LocalExecutor, SlurmExecutor};
pub use lock::Lock;
pub use result::CampaignResult;
pub use rundir::RunState;
