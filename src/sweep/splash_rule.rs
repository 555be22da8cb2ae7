//! When a run counts as a splash in an onset measurement.
//!
//! The paper's rule is "the ejection of one or more particles" (`sim::ejection`), each run's
//! `splashed`. A drop of thousands of particles sheds a few single particles at every We_p (see
//! `reports/calibration/README.md`), and the rule then measures where those strays start rather
//! than where the drop splashes; the fraction rule asks for a share of the drop instead. The
//! paper's rule is the default.

use crate::config::Checker;
use crate::error::Result;
use serde::{Deserialize, Serialize};

/// Ejected particles a run needs to count as a splash: at least `min_ejected`, and at least the
/// fraction `min_ejected_fraction` of the drop's particles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SplashRule {
    /// At least this many particles ejected. Default 1 (the paper's rule).
    pub min_ejected: usize,
    /// At least this fraction of the drop's particles ejected (the count rounded up). Default 0.
    pub min_ejected_fraction: f64,
}

impl Default for SplashRule {
    fn default() -> Self {
        Self { min_ejected: 1, min_ejected_fraction: 0.0 }
    }
}

impl SplashRule {
    /// Check a rule read from a file (`field`: its name there).
    pub fn check(&self, c: &Checker, field: &str) -> Result<()> {
        if self.min_ejected == 0 {
            return Err(c.fail(
                &format!("{field}.min_ejected"),
                "expected at least 1 (0 would call every run a splash)",
            ));
        }
        if !(0.0..1.0).contains(&self.min_ejected_fraction) {
            return Err(c.fail(
                &format!("{field}.min_ejected_fraction"),
                format!("expected a fraction in [0, 1), got {}", self.min_ejected_fraction),
            ));
        }
        Ok(())
    }

    /// The smallest ejected count that splashes a drop of `particles`.
    pub fn threshold(&self, particles: usize) -> usize {
        self.min_ejected.max((self.min_ejected_fraction * particles as f64 - 1e-9).ceil() as usize)
    }

    /// Whether a run's `summary.json` is a splash: its `splashed` under the paper's rule, else
    /// its `ejected_count` against [`SplashRule::threshold`] of its `particles` (needed only
    /// with a fraction). None when the fields it needs are missing.
    pub fn splashed(&self, summary: &serde_json::Map<String, serde_json::Value>) -> Option<bool> {
        if *self == SplashRule::default() {
            return summary.get("splashed").and_then(|v| v.as_bool());
        }
        let ejected = summary.get("ejected_count")?.as_u64()? as usize;
        let particles = match self.min_ejected_fraction > 0.0 {
            true => summary.get("particles")?.as_u64()? as usize,
            false => 0,
        };
        Some(ejected >= self.threshold(particles))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn summary(ejected: u64, particles: u64) -> serde_json::Map<String, serde_json::Value> {
        let v =
            serde_json::json!({"splashed": ejected > 0, "ejected_count": ejected, "particles": particles});
        v.as_object().unwrap().clone()
    }

    #[test]
    fn fraction_rule_counts_a_share_of_the_drop() {
        let paper = SplashRule::default();
        assert_eq!(paper.splashed(&summary(1, 3000)), Some(true));
        assert_eq!(paper.splashed(&summary(0, 3000)), Some(false));
        let one_percent = SplashRule { min_ejected_fraction: 0.01, ..paper };
        assert_eq!(one_percent.threshold(2873), 29);
        assert_eq!(one_percent.threshold(100), 1);
        assert_eq!(one_percent.splashed(&summary(28, 2873)), Some(false));
        assert_eq!(one_percent.splashed(&summary(29, 2873)), Some(true));
        let five = SplashRule { min_ejected: 5, min_ejected_fraction: 0.0 };
        assert_eq!(five.splashed(&summary(4, 200)), Some(false));
        assert_eq!(five.splashed(&summary(5, 200)), Some(true));
        let no_count = serde_json::json!({"splashed": true}).as_object().unwrap().clone();
        assert_eq!(one_percent.splashed(&no_count), None);
        let count_only =
            serde_json::json!({"splashed": true, "ejected_count": 6}).as_object().unwrap().clone();
        assert_eq!(five.splashed(&count_only), Some(true));
        assert_eq!(one_percent.splashed(&count_only), None, "a fraction needs the particle count");
    }
}
