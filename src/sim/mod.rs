//! The particle simulator of the paper's numerical model.
//!
//! - [`scene`]: scene files, their checks, and the resolved scene (effects, time step);
//! - [`packing`]: the initial random packing in the drop's shape;
//! - [`particles`]: structure-of-arrays particle data;
//! - [`numerics`]: the numerical settings (`[numerics]`), each field's default and range;
//! - [`preset`]: the named accuracy presets (`numerics.preset`), overlays on the numerics;
//! - [`neighbours`]: cell list and Verlet list;
//! - [`effects`]: one file per force law, and the time-step rule;
//! - [`integrate`]: velocity Verlet with implicit lubrication;
//! - [`observe`]: timeseries rows;
//! - [`overlap_limits`]: the overlaps a run warns or stops at, and the fastest closing speed;
//! - [`ejection`]: the splash rule shared with the video analysis;
//! - [`escapes`]: where the particles the rule ejects come from (`summary.json`'s `escapes`);
//! - [`surface`]: surface detection; [`effects::capillary`]: the capillary bridges;
//! - [`render`]: PNG snapshots and filming a run through the synthetic camera;
//! - [`vtp`]: ParaView snapshots;
//! - [`team`]: the threads of a run's step passes;
//! - [`run`]: running a scene ([`run_scene_file`], [`simulate`]).

pub mod effects;
pub mod ejection;
pub mod escapes;
pub mod feasibility;
pub mod integrate;
pub mod neighbours;
pub mod numerics;
pub mod observe;
pub mod overlap_limits;
pub mod packing;
pub mod particles;
pub mod preset;
pub mod render;
pub mod run;
pub mod scene;
pub mod surface;
pub mod team;
pub mod vtp;

pub use run::{
    end_of_run_block, no_progress, run_scene_file, run_scene_file_with_progress, simulate,
    simulate_with_progress, Outcome, Progress, ProgressFn, RenderOptions, RunOptions, Summary,
};
pub use scene::{load_scene, ResolvedScene};
