//! The TP-GMM policies' frames, training data and fit
//! ([`crate::policy::tpgmm`] has the controllers; docs/method.md §18).
//!
//! - **Data**: each demonstration's time-indexed position rows [t, x, y],
//!   exactly the rows of the paper policy's x variable
//!   ([`Dataset::data`]`(Variable::X)`, T rows per run, t ∈ [0, D̄]).
//! - **Frames** of a demonstration ([`frames_for`]), time untransformed:
//!   1. the **start** pose: origin the run's first position, x axis along its
//!      first heading (the odometry pose the policy is reset with);
//!   2. the **goal**: origin the run's own goal, x axis along the direction
//!      start → goal;
//!   3. for the map-aware variant only, one **translation** frame per static
//!      obstacle of the run's own layout, at the obstacle's centre
//!      ([`obstacle_centre`]: the centre of its bounding box).
//! - **Fit**: tensor EM ([`gmm_core::tpgmm::TpGmmParams`]) on the joint
//!   frame-local data, shared priors and responsibilities, started from K
//!   equal time slices (deterministic). K is the one cross-validation chose
//!   for the paper model's x variable (the same rows, the same sweep over
//!   whole demonstrations, or the forced K), so the TP-GMM costs no sweep of
//!   its own; reg_covar = `reg_covar_rel` × the mean column variance of the
//!   world-frame rows, as for x ([`crate::learn::training`]); tol and
//!   max_iter are the training's.
//! - **File**: each fitted [`TpGmmModel`] is an optional section of the
//!   policy bundle (`tpgmm`, `tpgmm_map`; [`crate::learn::policy_model`]).

use gmm_core::tpgmm::{Frame, TpGmm, TpGmmParams};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};
use sim2d::map::{Obstacle, Shape};
use sim2d::read::RecordedRun;

use crate::error::{ControlError, Result};
use crate::learn::dataset::{Dataset, Variable};
use crate::learn::training::TrainConfig;

/// Which frames a TP-GMM uses.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TpFrames {
    /// The start pose and the goal (the `tpgmm` policy: sensor-side).
    StartGoal,
    /// The start pose, the goal and one translation frame per static
    /// obstacle of the map (the `tpgmm-map` policy: map-aware).
    StartGoalObstacles {
        /// Number of obstacle frames (the map's static obstacles).
        n_obstacles: usize,
    },
}

impl TpFrames {
    /// Number of frames P.
    pub fn n_frames(self) -> usize {
        match self {
            TpFrames::StartGoal => 2,
            TpFrames::StartGoalObstacles { n_obstacles } => 2 + n_obstacles,
        }
    }

    /// The frames' names, in model order (`start`, `goal`, `obstacle_0`, …).
    pub fn names(self) -> Vec<String> {
        let mut names = vec!["start".to_string(), "goal".into()];
        if let TpFrames::StartGoalObstacles { n_obstacles } = self {
            names.extend((0..n_obstacles).map(|i| format!("obstacle_{i}")));
        }
        names
    }
}

/// The centre of an obstacle: the centre of its axis-aligned bounding box
/// (a box's centre, a circle's centre; for a polygon, of its bounds).
pub fn obstacle_centre(obstacle: &Obstacle) -> [f64; 2] {
    let b = match &obstacle.shape {
        Shape::Circle([cx, cy, _]) => return [*cx, *cy],
        shape => shape.bounds(),
    };
    [0.5 * (b[0] + b[2]), 0.5 * (b[1] + b[3])]
}

/// The frames of one motion (module docs) from the start pose (`start`,
/// `start_heading`) to `goal`, with a translation frame at each of
/// `obstacles` (empty for [`TpFrames::StartGoal`]). Time is the one input.
///
/// # Errors
/// A non-finite pose or goal, or a goal at the start (the start → goal
/// heading is then undefined); the message names what to fix.
pub fn frames_for(
    start: [f64; 2],
    start_heading: f64,
    goal: [f64; 2],
    obstacles: &[[f64; 2]],
) -> Result<Vec<Frame>> {
    let mut frames = Vec::with_capacity(2 + obstacles.len());
    frames.push(Frame::pose(1, start, start_heading)?);
    frames.push(Frame::goal(1, start, goal)?);
    for c in obstacles {
        frames.push(Frame::translation(1, c)?);
    }
    Ok(frames)
}

/// The training set of a TP-GMM: one [t, x, y] matrix and one list of
/// frames per demonstration.
#[derive(Debug, Clone)]
pub struct TpDataset {
    /// Which frames.
    pub frames_kind: TpFrames,
    /// Per demonstration, T×3 rows [t, x, y] (world frame).
    pub demos: Vec<DMatrix<f64>>,
    /// Per demonstration, its frames in model order.
    pub frames: Vec<Vec<Frame>>,
}

/// The TP-GMM training set of `dataset` (module docs). `runs` are the
/// recordings `dataset` was built from, in the same order: the map-aware
/// variant (`with_obstacles`) reads each run's own obstacle layout from its
/// recorded map.
///
/// Returns `None` for the map-aware variant when the map has no static
/// obstacle (it would be the plain variant).
///
/// # Errors
/// `runs` and `dataset` disagree in length or in the obstacles' count; a
/// demonstration whose goal is its start.
pub fn build_tp_dataset(
    dataset: &Dataset,
    runs: &[(String, RecordedRun)],
    with_obstacles: bool,
) -> Result<Option<TpDataset>> {
    let n_obstacles = dataset.map.obstacles.len();
    if with_obstacles && n_obstacles == 0 {
        return Ok(None);
    }
    if with_obstacles && runs.len() != dataset.n_demos() {
        return Err(ControlError::InvalidArgument {
            name: "runs",
            reason: format!(
                "{} recordings for {} demonstrations; pass the runs the dataset was built from",
                runs.len(),
                dataset.n_demos()
            ),
        });
    }
    let frames_kind = if with_obstacles {
        TpFrames::StartGoalObstacles { n_obstacles }
    } else {
        TpFrames::StartGoal
    };
    let x = dataset.data(Variable::X);
    let tp = dataset.t.len();
    let mut demos = Vec::with_capacity(dataset.n_demos());
    let mut frames = Vec::with_capacity(dataset.n_demos());
    for (g, demo) in dataset.demos.iter().enumerate() {
        demos.push(x.rows(g * tp, tp).into_owned());
        let start = [demo.x[(0, 0)], demo.x[(0, 1)]];
        let centres: Vec<[f64; 2]> = if with_obstacles {
            let (src, run) = &runs[g];
            if run.map.obstacles.len() != n_obstacles {
                return Err(ControlError::Dataset {
                    path: src.into(),
                    reason: format!(
                        "has {} static obstacles, the base map {}; re-record it on the base map",
                        run.map.obstacles.len(),
                        n_obstacles
                    ),
                });
            }
            run.map.obstacles.iter().map(obstacle_centre).collect()
        } else {
            Vec::new()
        };
        let f = frames_for(start, demo.theta[0], demo.goal, &centres).map_err(|e| {
            ControlError::Dataset {
                path: demo.source.clone().into(),
                reason: format!("its TP-GMM frames: {e}"),
            }
        })?;
        frames.push(f);
    }
    Ok(Some(TpDataset {
        frames_kind,
        demos,
        frames,
    }))
}

/// A fitted TP-GMM and how it was fitted: what
/// [`crate::policy::tpgmm::TpGmmPolicy`] needs.
#[derive(Debug, Clone)]
pub struct TpGmmModel {
    /// Which frames, in model order.
    pub frames: TpFrames,
    /// K (the x variable's, module docs).
    pub chosen_k: usize,
    /// reg_covar used (absolute, in the frames' units).
    pub reg_covar: f64,
    /// Whether EM converged.
    pub converged: bool,
    /// EM iterations.
    pub n_iter: usize,
    /// Final mean log-likelihood per sample of the joint model.
    pub log_likelihood: f64,
    /// The mixture: one Gaussian over [t, x, y] per component and frame.
    pub model: TpGmm,
}

impl TpGmmModel {
    /// A model made elsewhere (by hand, or fitted outside `train`) with
    /// `frames`; no EM record behind it.
    ///
    /// # Errors
    /// `model` is not over [t, x, y] with time as the one input, or has
    /// another number of frames than `frames` says.
    pub fn from_model(model: TpGmm, frames: TpFrames) -> Result<Self> {
        check_shape(&model, frames).map_err(|reason| ControlError::InvalidArgument {
            name: "TpGmmModel.model",
            reason,
        })?;
        Ok(Self {
            frames,
            chosen_k: model.n_components(),
            reg_covar: 0.0,
            converged: true,
            n_iter: 0,
            log_likelihood: f64::NAN,
            model,
        })
    }

    /// One line for `train`'s output.
    pub fn summary(&self, name: &str) -> String {
        let mut s = format!(
            "{name} (TP-GMM on [t, x, y], frames {}): K = {} (the x variable's), mean log-likelihood {:.4}, {} EM iterations\n",
            self.frames.names().join(", "),
            self.chosen_k,
            self.log_likelihood,
            self.n_iter
        );
        if !self.converged {
            s += &format!(
                "  note: EM stopped at max_iter ({} iterations) without converging\n",
                self.n_iter
            );
        }
        s
    }
}

fn check_shape(model: &TpGmm, frames: TpFrames) -> std::result::Result<(), String> {
    if model.n_in() != 1 || model.n_features() != 3 {
        return Err(format!(
            "has {} inputs and {} features; a TP-GMM policy's model is over [t, x, y] (1 input, 3 features)",
            model.n_in(),
            model.n_features()
        ));
    }
    if model.n_frames() != frames.n_frames() {
        return Err(format!(
            "has {} frames; {} needs {} ({})",
            model.n_frames(),
            frames.names().join(", "),
            frames.n_frames(),
            "retrain"
        ));
    }
    Ok(())
}

/// Fits the TP-GMM of `ds` with `k` components (module docs).
///
/// # Errors
/// Bad parameters, or EM's (too few samples, a component that loses its
/// mass, a covariance not positive definite).
pub fn fit_tpgmm(ds: &TpDataset, k: usize, cfg: &TrainConfig) -> Result<TpGmmModel> {
    let all = DMatrix::from_rows(
        &ds.demos
            .iter()
            .flat_map(|d| d.row_iter().map(|r| r.into_owned()).collect::<Vec<_>>())
            .collect::<Vec<_>>(),
    );
    let reg_covar = cfg.reg_covar_rel * crate::learn::training::mean_column_variance(&all);
    let fit = TpGmmParams::new(k, 1)
        .reg_covar(reg_covar)
        .tol(cfg.tol)
        .max_iter(cfg.max_iter)
        .fit(&ds.demos, &ds.frames)?;
    Ok(TpGmmModel {
        frames: ds.frames_kind,
        chosen_k: k,
        reg_covar,
        converged: fit.converged(),
        n_iter: fit.n_iter(),
        log_likelihood: fit.lower_bound(),
        model: fit.into_model(),
    })
}

/// The `tpgmm` / `tpgmm_map` section of `model.json`.
#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct TpGmmDoc {
    frames: TpFrames,
    frame_names: Vec<String>,
    columns: Vec<String>,
    chosen_k: usize,
    reg_covar: f64,
    converged: bool,
    n_iter: usize,
    /// `null` for a hand-made model (JSON has no NaN).
    log_likelihood: Option<f64>,
    model: serde_json::Value,
}

impl TpGmmModel {
    pub(crate) fn to_doc(&self) -> TpGmmDoc {
        TpGmmDoc {
            frames: self.frames,
            frame_names: self.frames.names(),
            columns: vec!["t_s".into(), "x_m".into(), "y_m".into()],
            chosen_k: self.chosen_k,
            reg_covar: self.reg_covar,
            converged: self.converged,
            n_iter: self.n_iter,
            log_likelihood: self
                .log_likelihood
                .is_finite()
                .then_some(self.log_likelihood),
            model: serde_json::to_value(&self.model).expect("a TP-GMM always serialises"),
        }
    }

    /// Validates the section; errors name the field (`at` is its path).
    pub(crate) fn from_doc(doc: TpGmmDoc, at: &str) -> std::result::Result<Self, String> {
        if doc.frame_names != doc.frames.names() {
            return Err(format!(
                "{at}.frame_names is {:?}, expected {:?}",
                doc.frame_names,
                doc.frames.names()
            ));
        }
        let model: TpGmm =
            serde_json::from_value(doc.model).map_err(|e| format!("{at}.model: {e}"))?;
        check_shape(&model, doc.frames).map_err(|e| format!("{at}.model {e}"))?;
        if model.n_components() != doc.chosen_k {
            return Err(format!(
                "{at}.model has {} components but chosen_k is {}",
                model.n_components(),
                doc.chosen_k
            ));
        }
        Ok(Self {
            frames: doc.frames,
            chosen_k: doc.chosen_k,
            reg_covar: doc.reg_covar,
            converged: doc.converged,
            n_iter: doc.n_iter,
            log_likelihood: doc.log_likelihood.unwrap_or(f64::NAN),
            model,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn obstacle_centres_are_the_shapes_centres() {
        let o = |shape| Obstacle { shape };
        assert_eq!(
            obstacle_centre(&o(Shape::Box([3.5, 1.1, 4.1, 5.0]))),
            [3.8, 3.05]
        );
        assert_eq!(
            obstacle_centre(&o(Shape::Circle([1.0, 2.0, 0.3]))),
            [1.0, 2.0]
        );
        assert_eq!(
            obstacle_centre(&o(Shape::Polygon(vec![[0.0, 0.0], [2.0, 0.0], [0.0, 1.0]]))),
            [1.0, 0.5]
        );
    }

    #[test]
    fn frames_map_hand_checked_points() {
        // Start (1, 2) facing +y; goal (4, 6): 5 m away along (0.6, 0.8).
        let f = frames_for(
            [1.0, 2.0],
            std::f64::consts::FRAC_PI_2,
            [4.0, 6.0],
            &[[3.0, 3.0]],
        )
        .unwrap();
        assert_eq!(f.len(), 3);
        // A point 1 m ahead of the start is (1, 0) in the start frame.
        let p = DMatrix::from_row_slice(1, 3, &[0.5, 1.0, 3.0]);
        let local = f[0].project(&p).unwrap();
        assert!((local[(0, 0)] - 0.5).abs() < 1e-15);
        assert!((local[(0, 1)] - 1.0).abs() < 1e-12 && local[(0, 2)].abs() < 1e-12);
        // The start is 5 m behind the goal on the goal frame's x axis.
        let s = DMatrix::from_row_slice(1, 3, &[0.0, 1.0, 2.0]);
        let local = f[1].project(&s).unwrap();
        assert!((local[(0, 1)] + 5.0).abs() < 1e-12 && local[(0, 2)].abs() < 1e-12);
        // The obstacle frame only translates.
        let local = f[2].project(&s).unwrap();
        assert_eq!([local[(0, 1)], local[(0, 2)]], [-2.0, -1.0]);
        // Back to the world.
        let w = f[1].to_world(&f[1].project(&p).unwrap()).unwrap();
        assert!((w - p).amax() < 1e-12);
    }

    #[test]
    fn a_goal_at_the_start_is_an_error_that_says_why() {
        let e = frames_for([1.0, 1.0], 0.0, [1.0, 1.0], &[])
            .unwrap_err()
            .to_string();
        assert!(e.contains("equals the start"), "{e}");
    }

    #[test]
    fn frame_names_follow_the_kind() {
        assert_eq!(TpFrames::StartGoal.names(), ["start", "goal"]);
        let k = TpFrames::StartGoalObstacles { n_obstacles: 2 };
        assert_eq!(k.n_frames(), 4);
        assert_eq!(k.names(), ["start", "goal", "obstacle_0", "obstacle_1"]);
    }
}
