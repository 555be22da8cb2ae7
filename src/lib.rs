//! splashlab: analyse high-speed videos of dense-suspension droplets hitting a solid surface,
//! simulate the impacts with the particle model of Klein Schaarsberg et al. ("From splashing to
//! bouncing"), and fit the model to the measurements.
//!
//! Data flows one way, each arrow a subcommand and a library function:
//!
//! ```text
//! video ──analyse──▶ measurements ──batch──▶ outcomes ──onset──▶ onsets ─┐
//!                                                                        ├─▶ compare ─▶ report
//! scene ──simulate──▶ simulated runs ────────────────────────────────────┤
//!                      ▲                                                 │
//!                      └────────── calibrate (α, s_c) ◀──────────────────┘
//! ```
//!
//! A stage never imports a later one. [`physics`] and [`materials`] are the ground floor.

pub mod config;
pub mod error;
pub mod fsutil;
pub mod materials;
pub mod physics;
pub mod readable;
pub mod union_find;

pub mod analysis;
pub mod fit;
pub mod report;
pub mod sim;
pub mod study;
pub mod sweep;
pub mod video;

pub use error::{Error, Result};
