//! Which rules run and how loud they are: the rule part of `sdf-normals.toml` and of the
//! `--select`/`--ignore` flags.
//!
//! Selectors are rule codes (`SN101`), code prefixes (`SN1`, `SN`) or rule names
//! (`epsilon-too-small`). When both a `select` and an `ignore` selector match a rule, the more
//! specific one wins (a full code beats a prefix, a longer prefix a shorter one); on a tie the
//! rule is ignored. This is how ruff resolves `select` against `ignore`.

use std::collections::BTreeMap;

use super::{Rule, ALL};
use crate::diagnostic::Severity;

/// Epsilon bounds used by SN101 (below `min`) and SN102 (above `max`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct EpsilonBounds {
    pub min: f64,
    pub max: f64,
}

impl Default for EpsilonBounds {
    fn default() -> Self {
        EpsilonBounds {
            min: crate::analysis::normal::MIN_EPSILON,
            max: crate::analysis::normal::LARGE_EPSILON,
        }
    }
}

/// Rule selection, severity overrides and rule parameters for one file.
#[derive(Debug, Clone, PartialEq)]
pub struct RuleSettings {
    /// Selectors of the rules that run (default: `SN`, every rule).
    pub select: Vec<String>,
    /// Selectors of the rules that do not.
    pub ignore: Vec<String>,
    /// Severity per rule code, replacing the rule's own.
    pub severity: BTreeMap<&'static str, Severity>,
    pub epsilon: EpsilonBounds,
}

impl Default for RuleSettings {
    fn default() -> Self {
        RuleSettings {
            select: vec!["SN".into()],
            ignore: Vec::new(),
            severity: BTreeMap::new(),
            epsilon: EpsilonBounds::default(),
        }
    }
}

impl RuleSettings {
    /// Whether the rule with this code reports anything.
    pub fn enabled(&self, code: &str) -> bool {
        let Some(rule) = super::find(code) else {
            return false;
        };
        let best =
            |selectors: &[String]| selectors.iter().filter_map(|s| specificity(s, rule)).max();
        match (best(&self.select), best(&self.ignore)) {
            (Some(s), Some(i)) => s > i,
            (Some(_), None) => true,
            (None, _) => false,
        }
    }

    /// The severity a finding of `rule` that the rule gave `found` is reported with: the
    /// configured override, else the rule's own (SN201 gives a larger one where it matters).
    pub fn severity_for(&self, rule: &dyn Rule, found: Severity) -> Severity {
        self.severity.get(rule.code()).copied().unwrap_or(found)
    }

    /// The severity findings of `rule` are reported with.
    pub fn severity_of(&self, rule: &dyn Rule) -> Severity {
        self.severity
            .get(rule.code())
            .copied()
            .unwrap_or(rule.severity())
    }
}

/// How specifically `selector` names `rule`: `None` when it does not match, else a number
/// that grows with the length of the matched code prefix (a name counts as the full code).
fn specificity(selector: &str, rule: &dyn Rule) -> Option<usize> {
    if selector == rule.name() {
        return Some(rule.code().len());
    }
    let upper = selector.to_ascii_uppercase();
    rule.code().starts_with(&upper).then_some(upper.len())
}

/// Checks that a selector names at least one rule; `Err` is the message for the user.
pub fn validate_selector(selector: &str) -> Result<(), String> {
    if !selector.is_empty() && ALL.iter().any(|r| specificity(selector, *r).is_some()) {
        Ok(())
    } else {
        Err(format!(
            "`{selector}` matches no rule code, prefix or name (see `sdf-normals rules`)"
        ))
    }
}

/// The rule a severity override names: its code or its name, not a prefix.
pub fn rule_for_override(key: &str) -> Result<&'static dyn Rule, String> {
    super::find(key).ok_or_else(|| {
        format!("`{key}` is not a rule code or name (see `sdf-normals rules`); severity overrides take one rule each")
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn settings(select: &[&str], ignore: &[&str]) -> RuleSettings {
        RuleSettings {
            select: select.iter().map(|s| s.to_string()).collect(),
            ignore: ignore.iter().map(|s| s.to_string()).collect(),
            ..RuleSettings::default()
        }
    }

    #[test]
    fn everything_runs_by_default() {
        let s = RuleSettings::default();
        assert!(ALL.iter().all(|r| s.enabled(r.code())));
    }

    #[test]
    fn the_more_specific_selector_wins() {
        let s = settings(&["SN"], &["SN1"]);
        assert!(s.enabled("SN001"));
        assert!(!s.enabled("SN101"));
        let s = settings(&["SN103"], &["SN1"]);
        assert!(s.enabled("SN103"));
        assert!(!s.enabled("SN101"));
        let s = settings(&["SN1"], &["SN1"]);
        assert!(!s.enabled("SN101"), "a tie ignores");
        let s = settings(&["sn2"], &["epsilon-too-small"]);
        assert!(s.enabled("SN201"));
        assert!(!s.enabled("SN001"), "not selected");
    }

    #[test]
    fn rule_names_select_like_codes() {
        let s = settings(&["SN"], &["epsilon-too-small"]);
        assert!(!s.enabled("SN101"));
        assert!(s.enabled("SN102"));
    }

    #[test]
    fn selectors_must_match_a_rule() {
        assert!(validate_selector("SN1").is_ok());
        assert!(validate_selector("not-normalized").is_ok());
        assert!(validate_selector("SN9999").is_err());
        assert!(validate_selector("E501").is_err());
        assert!(validate_selector("").is_err());
    }

    #[test]
    fn severity_overrides_replace_the_rules_own() {
        let mut s = RuleSettings::default();
        let rule = super::super::find("SN103").unwrap();
        assert_eq!(s.severity_of(rule), rule.severity());
        s.severity.insert("SN103", Severity::Error);
        assert_eq!(s.severity_of(rule), Severity::Error);
    }
}
