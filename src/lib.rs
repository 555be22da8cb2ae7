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
//! A stage never imports a later one. The modules below are declared floor by floor, each using
//! only the floors above it in this list: the ground floor ([`physics`], [`materials`], the
//! [`outcomes`] table, the [`svg`] plot writer, the camera [`view`], ...), then [`video`], then [`analysis`] and [`sim`],
//! then [`fit`] (onsets from outcome tables) and [`sweep`] (which fits its onsets with
//! [`fit::logistic`]), then [`calibrate`] (which runs sweeps), and last [`report`] and [`study`].

pub mod config;
pub mod error;
pub mod fsutil;
pub mod materials;
pub mod outcomes;
pub mod physics;
pub mod readable;
pub mod svg;
pub mod union_find;
pub mod view;

pub mod video;

pub mod analysis;
pub mod sim;

pub mod fit;
pub mod sweep;

pub mod calibrate;

pub mod report;
pub mod study;

pub use error::{Error, Result};
