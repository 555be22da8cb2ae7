//! Sweeps: many independent simulation cases planned from one file, run on one machine or across
//! a cluster (SLURM job arrays), and merged into one table.
//!
//! The three steps are separate commands so that a scheduler can carry the middle one:
//!
//! 1. [`plan`]: a sweep file (a base scene, a grid or a list of `--set`-style overrides, seeds)
//!    becomes a manifest of cases with stable ids, every case validated against the scene before
//!    anything runs.
//! 2. [`run()`]: one share of the cases (`--shard I/N`, or the SLURM array task) runs, each case
//!    written atomically under `cases/ID/`; finished cases are skipped on a rerun and a failed
//!    case is recorded without stopping the others.
//! 3. [`collect()`]: the summaries become `results.csv`, naming any case that is missing or failed.
//!
//! [`bounce_map`] takes a finished simulator sweep point by point over its seeds (restored energy,
//! bounces).
//!
//! What runs a case is a [`CaseRunner`]: the simulator, or the [`synthetic`] model with a known
//! splash onset that the tests and the calibration's own checks use.

pub mod bounce_map;
pub mod claim;
pub mod collect;
pub mod manifest;
pub mod onset;
pub mod plan;
pub mod run;
pub mod runner;
pub mod shard;
pub mod sim_runner;
pub mod slurm;
pub mod splash_rule;
pub mod synthetic;

pub use collect::{collect, Collected};
pub use manifest::{Case, Manifest};
pub use plan::{plan_file, SweepFile};
pub use run::{run, RunReport, RunSettings};
pub use runner::{runner_for, CaseRunner, ImpactScales, Model};
pub use shard::Shard;
