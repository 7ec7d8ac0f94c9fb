//! Which learned policies `track` runs, and the one place that builds them.
//!
//! `track --policy paper|state|tpgmm|tpgmm-map|dwa|apf|all` parses into a
//! [`PolicySelection`]; each [`PolicyKind`] has its report name
//! ([`PolicyKind::name`]) and its constructor in [`PolicyKind::make`].
//! The classical baselines are not learned and are map-aware: they are
//! [`BaselineKind`]s ([`crate::baselines`]), selected by name here too
//! ([`PolicySelection::Baseline`]), and `all` runs them after the learned
//! policies ([`PolicySelection::baselines`]). Adding a policy (e.g. `tpgmm`,
//! `state`) is a variant here, its name, and its arm in `make`: the job, the
//! report and the figures take the list from [`PolicySelection::kinds`].

use sim2d::world::WorldConfig;

use crate::baselines::BaselineKind;
use crate::controller::Controller;
use crate::error::{ControlError, Result};
use crate::learn::policy_model::PolicyModel;
use crate::policy::state::{StateConfig, StatePolicy};
use crate::policy::tpgmm::{TPGMM_MAP_NAME, TPGMM_NAME, TpGmmMapPolicy, TpGmmPolicy};
use crate::policy::tracking::{PolicyConfig, TrackingPolicy};

/// One learned policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum PolicyKind {
    /// The paper's GMR tracking policy (docs/method.md §9–10), [`TrackingPolicy`].
    Paper,
    /// The time-free state policy, [`StatePolicy`]: GMR from the goal's
    /// distance and bearing and the scan's sector minima to (v, ω).
    State,
    /// The TP-GMM policy with start and goal frames, [`TpGmmPolicy`].
    TpGmm,
    /// The map-aware TP-GMM policy, with obstacle frames from the map,
    /// [`TpGmmMapPolicy`].
    TpGmmMap,
}

impl PolicyKind {
    /// Every policy, in report order.
    pub const ALL: [PolicyKind; 4] = [
        PolicyKind::Paper,
        PolicyKind::State,
        PolicyKind::TpGmm,
        PolicyKind::TpGmmMap,
    ];

    /// The name in reports, file names and `--policy` (the controller's
    /// [`Controller::name`]).
    pub fn name(self) -> &'static str {
        match self {
            PolicyKind::Paper => "paper",
            PolicyKind::State => "state",
            PolicyKind::TpGmm => TPGMM_NAME,
            PolicyKind::TpGmmMap => TPGMM_MAP_NAME,
        }
    }

    /// Whether the policy reads the map file (`tpgmm-map`): such a policy
    /// is not wrapped in scan-matched odometry ([`crate::localise`]).
    pub fn map_aware(self) -> bool {
        self == PolicyKind::TpGmmMap
    }

    /// The policy named `name`, if any.
    pub fn from_name(name: &str) -> Option<PolicyKind> {
        PolicyKind::ALL.into_iter().find(|k| k.name() == name)
    }

    /// A fresh controller of this kind from the trained `model`, with the
    /// defaults matched to `world` (its robot limits and control period).
    ///
    /// # Errors
    /// The model or the configuration is unusable for this policy (e.g. a
    /// bundle trained with `train --no-state` has no state model).
    pub fn make(self, model: &PolicyModel, world: &WorldConfig) -> Result<Box<dyn Controller>> {
        match self {
            PolicyKind::Paper => Ok(Box::new(TrackingPolicy::new(
                model.clone(),
                PolicyConfig::for_world(world),
            )?)),
            PolicyKind::State => {
                let state = model
                    .state
                    .clone()
                    .ok_or_else(|| ControlError::InvalidArgument {
                        name: "--policy",
                        reason:
                            "the model has no state policy (trained with `train --no-state`?): \
                             retrain without --no-state, or choose --policy paper"
                                .into(),
                    })?;
                Ok(Box::new(StatePolicy::new(
                    state,
                    StateConfig::for_world(world),
                )?))
            }
            PolicyKind::TpGmm => Ok(Box::new(TpGmmPolicy::from_bundle(
                model,
                PolicyConfig::for_world(world),
            )?)),
            PolicyKind::TpGmmMap => Ok(Box::new(TpGmmMapPolicy::from_bundle(
                model,
                PolicyConfig::for_world(world),
            )?)),
        }
    }
}

/// What `track --policy` asks for: one learned policy, one baseline, or
/// all of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolicySelection {
    /// One learned policy.
    One(PolicyKind),
    /// One classical (map-aware, not learned) baseline.
    Baseline(BaselineKind),
    /// Every [`PolicyKind`], in [`PolicyKind::ALL`] order, then every
    /// [`BaselineKind`], in [`BaselineKind::ALL`] order.
    All,
}

impl Default for PolicySelection {
    /// The paper's policy.
    fn default() -> Self {
        PolicySelection::One(PolicyKind::Paper)
    }
}

impl PolicySelection {
    /// The learned policies selected, in report order.
    pub fn kinds(self) -> Vec<PolicyKind> {
        match self {
            PolicySelection::One(k) => vec![k],
            PolicySelection::Baseline(_) => Vec::new(),
            PolicySelection::All => PolicyKind::ALL.to_vec(),
        }
    }

    /// The baselines selected, in report order (after the learned policies).
    pub fn baselines(self) -> Vec<BaselineKind> {
        match self {
            PolicySelection::One(_) => Vec::new(),
            PolicySelection::Baseline(b) => vec![b],
            PolicySelection::All => BaselineKind::ALL.to_vec(),
        }
    }

    /// Parses `--policy`: a learned policy's or a baseline's name, or `all`.
    ///
    /// # Errors
    /// An unknown name; the message lists the valid ones.
    pub fn parse(s: &str) -> Result<Self> {
        if s == "all" {
            return Ok(PolicySelection::All);
        }
        if let Some(b) = BaselineKind::from_name(s) {
            return Ok(PolicySelection::Baseline(b));
        }
        PolicyKind::from_name(s)
            .map(PolicySelection::One)
            .ok_or_else(|| ControlError::InvalidArgument {
                name: "--policy",
                reason: format!(
                    "unknown policy `{s}`: use a learned policy ({}), a baseline ({}), or all",
                    PolicyKind::ALL.map(PolicyKind::name).join(", "),
                    BaselineKind::ALL.map(BaselineKind::name).join(", ")
                ),
            })
    }
}

impl std::str::FromStr for PolicySelection {
    type Err = ControlError;

    fn from_str(s: &str) -> Result<Self> {
        PolicySelection::parse(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parses_names_and_all() {
        assert_eq!(
            PolicySelection::parse("paper").unwrap(),
            PolicySelection::One(PolicyKind::Paper)
        );
        assert_eq!(
            PolicySelection::parse("all").unwrap().kinds(),
            PolicyKind::ALL.to_vec()
        );
        for k in PolicyKind::ALL {
            assert_eq!(PolicyKind::from_name(k.name()), Some(k));
        }
        assert_eq!(
            PolicySelection::parse("tpgmm-map").unwrap(),
            PolicySelection::One(PolicyKind::TpGmmMap)
        );
        assert_eq!(
            PolicySelection::parse("all").unwrap().baselines(),
            BaselineKind::ALL.to_vec()
        );
        let dwa = PolicySelection::parse("dwa").unwrap();
        assert_eq!(dwa, PolicySelection::Baseline(BaselineKind::Dwa));
        assert!(dwa.kinds().is_empty());
        assert_eq!(
            PolicySelection::parse("apf").unwrap().baselines(),
            vec![BaselineKind::Apf]
        );
        assert!(
            PolicySelection::parse("paper")
                .unwrap()
                .baselines()
                .is_empty()
        );
        // No learned policy and baseline share a name.
        for b in BaselineKind::ALL {
            assert!(PolicyKind::from_name(b.name()).is_none());
        }
        let err = PolicySelection::parse("gmr").unwrap_err().to_string();
        assert!(
            err.contains("gmr") && err.contains("paper") && err.contains("dwa"),
            "{err}"
        );
    }
}
