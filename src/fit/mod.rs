//! Fitting: splash onsets from outcome tables (the logistic fit the sweeps and the calibration
//! also use).

pub mod logistic;
pub mod onset;

pub use logistic::{
    fit_logistic, fit_logistic_binomial, fit_logistic_binomial_firth, fit_logistic_firth, LogisticFit, Method,
};
