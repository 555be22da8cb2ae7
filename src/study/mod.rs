//! Studies over many runs: what accuracy costs in time ([`tradeoff`]), and the end-to-end demo
//! ([`demo`]).

pub mod demo;
pub mod demo_calibration;
pub mod demo_film;
pub mod demo_sim;
pub mod tradeoff;
