//! Which learned policies `track` runs, and the one place that builds them.
//!
//! `track --policy paper|state|tpgmm|tpgmm-map|all` parses into a [`PolicySelection`]; each
//! [`PolicyKind`] has its report name ([`PolicyKind::name`]) and its
//! constructor in [`PolicyKind::make`]. Adding a policy (e.g. `tpgmm`,
//! `state`) is a variant here, its name, and its arm in `make`: the job, the
//! report and the figures take the list from [`PolicySelection::kinds`].

use sim2d::world::WorldConfig;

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

/// What `track --policy` asks for: one policy or all of them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PolicySelection {
    /// One policy.
    One(PolicyKind),
    /// Every [`PolicyKind`], in [`PolicyKind::ALL`] order.
    All,
}

impl Default for PolicySelection {
    /// The paper's policy.
    fn default() -> Self {
        PolicySelection::One(PolicyKind::Paper)
    }
}

impl PolicySelection {
    /// The policies selected, in report order.
    pub fn kinds(self) -> Vec<PolicyKind> {
        match self {
            PolicySelection::One(k) => vec![k],
            PolicySelection::All => PolicyKind::ALL.to_vec(),
        }
    }

    /// Parses `--policy`: a policy's name or `all`.
    ///
    /// # Errors
    /// An unknown name; the message lists the valid ones.
    pub fn parse(s: &str) -> Result<Self> {
        if s == "all" {
            return Ok(PolicySelection::All);
        }
        PolicyKind::from_name(s)
            .map(PolicySelection::One)
            .ok_or_else(|| ControlError::InvalidArgument {
                name: "--policy",
                reason: format!(
                    "unknown policy `{s}`: use one of {}, or all",
                    PolicyKind::ALL.map(PolicyKind::name).join(", ")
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
        let err = PolicySelection::parse("gmr").unwrap_err().to_string();
        assert!(err.contains("gmr") && err.contains("paper"), "{err}");
    }
}
