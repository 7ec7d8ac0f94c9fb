//! The paper's tracking experiment (§5, figs. 11–12): follow a desired
//! trajectory in closed loop from the start of a recorded demonstration
//! (the paper uses its second one, and the `track` job follows that
//! demonstration's own trajectory, [`crate::policy::reference::RecordedReference`]),
//! then compare
//! - the expected path (the desired trajectory) with
//!   the actual one: [`path_rmse`];
//! - the computed body velocities (u_x, u_y, ω) with the demonstrator's
//!   recorded commands (v, ω) after dynamic time warping
//!   ([`gmm_core::dtw::dtw`]): [`compare_series`].
//!
//! # Definitions
//! - `path_rmse_m`: symmetric RMSE between the two paths as curves: the root
//!   mean square, over every actual point and every expected point, of its
//!   distance to the *other* polyline. Being symmetric, a robot that stops
//!   half-way is penalised for the half it left out; being spatial, it does
//!   not penalise a robot for following the path later than the reference
//!   clock (the policy's phase may pause).
//! - `demo_path_rmse_m`: the same between the followed demonstration's
//!   recorded path and the actual one (how closely the run reproduces that
//!   demonstration rather than the mean).
//! - `dtw_v`, `dtw_omega`: the DTW distance (sum of |a_i − b_j| along the
//!   optimal alignment, unconstrained band) divided by the alignment's length,
//!   i.e. the mean absolute difference after alignment (m/s, rad/s).
//! - `corr_v`, `corr_omega`: Pearson correlation of the aligned series
//!   (`null` when a series is constant), unconstrained DTW as in the paper.
//!   An unconstrained warp may map a long stretch of one series onto one
//!   sample of the other, which flatters the correlation; so next to it:
//! - `banded_corr_*`: the same after DTW within a Sakoe–Chiba band of
//!   [`BAND_FRACTION`] (10 %) of the longer series (widened to the length
//!   difference when that is larger, so an alignment always exists);
//! - `same_clock_corr_*`: Pearson correlation sample by sample on the common
//!   clock, no warping at all (over the shorter series' length).
//! - The `model_*` fields are the model's own tracking (the policy following
//!   its GMR mean x̂(t) from the mean's own start, not a demonstration's
//!   rows). Its commands are compared with the command profile the mean
//!   itself implies ([`mean_commands`]): whether the executed motion is the
//!   model's motion, in path and in velocities. `model_from_demo_start_*` is
//!   the same policy started at the followed demonstration's start, its
//!   commands compared with that demonstration's (the paper's comparison;
//!   it mixes the model's tracking with how far that one demonstration is
//!   from the mean). The unprefixed fields are the replay of the followed
//!   demonstration's own rows, a check of the controller rather than of the
//!   model.
//! - v is compared as computed u_x against the recorded commanded v, ω as the
//!   issued ω against the recorded commanded ω. u_y is reported for the
//!   figure (it stays near 0 for a differential drive's policy).

use gmm_core::dtw::dtw;
use serde::Serialize;
use sim2d::map::Map;
use sim2d::world::World;
use sim2d::{Pose2, Twist};

use crate::controller::{
    Access, Controller, Localisation, MapAwareController, SensorController, SensorView,
};
use crate::episode::{Episode, EpisodeLimits, run_episode};
use crate::error::{ControlError, Result};

/// Distance from `p` to the polyline `line` (≥ 1 point).
pub fn distance_to_polyline(p: [f64; 2], line: &[[f64; 2]]) -> f64 {
    if line.len() == 1 {
        return (p[0] - line[0][0]).hypot(p[1] - line[0][1]);
    }
    line.windows(2)
        .map(|w| {
            let (a, b) = (w[0], w[1]);
            let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
            let l2 = dx * dx + dy * dy;
            let u = if l2 > 0.0 {
                (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2).clamp(0.0, 1.0)
            } else {
                0.0
            };
            (p[0] - a[0] - u * dx).hypot(p[1] - a[1] - u * dy)
        })
        .fold(f64::INFINITY, f64::min)
}

fn check_path(name: &'static str, path: &[[f64; 2]]) -> Result<()> {
    if path.is_empty() {
        return Err(ControlError::InvalidArgument {
            name,
            reason: "empty path: need at least one point".into(),
        });
    }
    if let Some(i) = path
        .iter()
        .position(|p| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(ControlError::InvalidArgument {
            name,
            reason: format!("point {i} is not finite: {:?}", path[i]),
        });
    }
    Ok(())
}

/// Symmetric path RMSE (module docs) between `expected` and `actual`.
pub fn path_rmse(expected: &[[f64; 2]], actual: &[[f64; 2]]) -> Result<f64> {
    check_path("expected path", expected)?;
    check_path("actual path", actual)?;
    let mut s = 0.0;
    for &p in actual {
        s += distance_to_polyline(p, expected).powi(2);
    }
    for &p in expected {
        s += distance_to_polyline(p, actual).powi(2);
    }
    Ok((s / (expected.len() + actual.len()) as f64).sqrt())
}

/// The command profile (v, ω) that a path x̂(t), θ̂(t) sampled every `dt`
/// implies for a differential drive: v_k = (x̂_{k+1} − x̂_k)·(cos θ̂_k, sin θ̂_k)/Δt
/// (the advance along the heading) and ω_k = wrap(θ̂_{k+1} − θ̂_k)/Δt, for
/// k = 0 … n−2. The model's own tracking compares the policy's commands with
/// this: the motion the GMR mean describes, in the same units as a
/// demonstration's recorded commands.
///
/// # Errors
/// Fewer than 2 samples, lengths that differ, a non-finite value, or
/// `dt ≤ 0`.
pub fn mean_commands(path: &[[f64; 2]], theta: &[f64], dt: f64) -> Result<Vec<[f64; 2]>> {
    check_path("mean path", path)?;
    if path.len() != theta.len() || path.len() < 2 {
        return Err(ControlError::InvalidArgument {
            name: "mean path",
            reason: format!(
                "{} positions and {} headings: need the same number, at least 2",
                path.len(),
                theta.len()
            ),
        });
    }
    if !(dt > 0.0 && dt.is_finite()) || theta.iter().any(|t| !t.is_finite()) {
        return Err(ControlError::InvalidArgument {
            name: "mean path",
            reason: format!("need a finite heading series and dt > 0 (dt = {dt})"),
        });
    }
    Ok((0..path.len() - 1)
        .map(|k| {
            let (s, c) = theta[k].sin_cos();
            let dx = path[k + 1][0] - path[k][0];
            let dy = path[k + 1][1] - path[k][1];
            [
                (dx * c + dy * s) / dt,
                base::angle::wrap_angle(theta[k + 1] - theta[k]) / dt,
            ]
        })
        .collect())
}

/// The Sakoe–Chiba band of the banded correlations, as a fraction of the
/// longer series' length.
pub const BAND_FRACTION: f64 = 0.1;

/// The band half-width (samples) for series of `n` and `m` samples:
/// [`BAND_FRACTION`] of the longer one (rounded up), at least the length
/// difference (narrower, no alignment from (0, 0) to (n−1, m−1) exists).
pub fn band_width(n: usize, m: usize) -> usize {
    let w = (BAND_FRACTION * n.max(m) as f64).ceil() as usize;
    w.max(n.abs_diff(m))
}

/// Two series compared after DTW.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SeriesComparison {
    /// DTW distance over the alignment length (mean |a − b| after alignment).
    pub dtw: f64,
    /// Pearson correlation after alignment (None when a series is constant).
    pub corr: Option<f64>,
    /// Pearson correlation after DTW within the band of [`band_width`].
    pub banded_corr: Option<f64>,
    /// Pearson correlation on the common clock, over the shorter length.
    pub same_clock_corr: Option<f64>,
    /// The alignment (i in the computed series, j in the recorded one).
    #[serde(skip)]
    pub path: Vec<(usize, usize)>,
}

/// Compares a computed series with a recorded one: after unconstrained DTW,
/// after banded DTW and on the same clock (module docs).
pub fn compare_series(computed: &[f64], recorded: &[f64]) -> Result<SeriesComparison> {
    let err = |e: gmm_core::GmmError| ControlError::InvalidArgument {
        name: "velocity series",
        reason: e.to_string(),
    };
    let r = dtw(computed, recorded, None).map_err(err)?;
    let band = band_width(computed.len(), recorded.len());
    let banded = dtw(computed, recorded, Some(band)).map_err(err)?;
    // Band 0 on equal lengths is the diagonal: sample i against sample i.
    let k = computed.len().min(recorded.len());
    let same = dtw(&computed[..k], &recorded[..k], Some(0)).map_err(err)?;
    Ok(SeriesComparison {
        dtw: r.distance / r.path.len().max(1) as f64,
        corr: r.correlation.filter(|c| c.is_finite()),
        banded_corr: banded.correlation.filter(|c| c.is_finite()),
        same_clock_corr: same.correlation.filter(|c| c.is_finite()),
        path: r.path,
    })
}

/// The aligned pairs (computed, recorded) along a DTW path, for figure 12.
pub fn aligned_pairs(computed: &[f64], recorded: &[f64], path: &[(usize, usize)]) -> Vec<[f64; 2]> {
    path.iter()
        .filter(|&&(i, j)| i < computed.len() && j < recorded.len())
        .map(|&(i, j)| [computed[i], recorded[j]])
        .collect()
}

/// The tracking experiment's numbers for one controller (a `report.json` entry).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrackingMetrics {
    /// The controller.
    pub controller: String,
    /// The demonstration followed (its file name).
    pub demo: String,
    /// The model's own tracking (the policy following its GMR mean x̂(t)
    /// from the mean's own start (x̂(0), θ̂(0))): symmetric path RMSE vs
    /// x̂(t) (m; set by the caller, `null` for the demonstrator).
    pub model_path_rmse_m: Option<f64>,
    /// The model's own tracking: correlation of the issued v with the mean's
    /// own command profile ([`mean_commands`]) after banded DTW.
    pub model_banded_corr_v: Option<f64>,
    /// The model's own tracking: the same for ω.
    pub model_banded_corr_omega: Option<f64>,
    /// The model's own tracking: correlation of v with the mean's profile
    /// on the same clock.
    pub model_same_clock_corr_v: Option<f64>,
    /// The model's own tracking: the same for ω.
    pub model_same_clock_corr_omega: Option<f64>,
    /// The model's own tracking: correlation of v with the mean's profile
    /// after unconstrained DTW.
    pub model_corr_v: Option<f64>,
    /// The model's own tracking: the same for ω.
    pub model_corr_omega: Option<f64>,
    /// The same policy following x̂(t), started at the followed
    /// demonstration's start instead: symmetric path RMSE vs x̂(t) (m). The
    /// clock-indexed mean does not know that start, so this includes the
    /// offset between the two starts.
    pub model_from_demo_start_path_rmse_m: Option<f64>,
    /// That run's issued v against the demonstration's recorded v, after
    /// banded DTW.
    pub model_from_demo_start_banded_corr_v: Option<f64>,
    /// That run's issued ω against the demonstration's recorded ω, after
    /// banded DTW.
    pub model_from_demo_start_banded_corr_omega: Option<f64>,
    /// That run's v against the demonstration's, on the same clock.
    pub model_from_demo_start_same_clock_corr_v: Option<f64>,
    /// That run's ω against the demonstration's, on the same clock.
    pub model_from_demo_start_same_clock_corr_omega: Option<f64>,
    /// The replay check (the policy following the demonstration's own rows):
    /// symmetric path RMSE, expected vs actual (m).
    pub path_rmse_m: f64,
    /// Symmetric path RMSE, the followed demonstration's recorded path vs actual (m).
    pub demo_path_rmse_m: f64,
    /// The same tracking with the obstacle term p_k − d̂_ro kept in the
    /// solve: symmetric path RMSE vs the desired path (m; set by the caller).
    pub with_obstacle_path_rmse_m: Option<f64>,
    /// With the obstacle term: correlation of u_x and v_rec after DTW.
    pub with_obstacle_corr_v: Option<f64>,
    /// With the obstacle term: correlation of ω and ω_rec after DTW.
    pub with_obstacle_corr_omega: Option<f64>,
    /// Mean |u_x − v_rec| after DTW (m/s).
    pub dtw_v: f64,
    /// Mean |ω − ω_rec| after DTW (rad/s).
    pub dtw_omega: f64,
    /// Correlation of u_x and v_rec after DTW.
    pub corr_v: Option<f64>,
    /// Correlation of ω and ω_rec after DTW.
    pub corr_omega: Option<f64>,
    /// Correlation of u_x and v_rec after banded DTW.
    pub banded_corr_v: Option<f64>,
    /// Correlation of ω and ω_rec after banded DTW.
    pub banded_corr_omega: Option<f64>,
    /// Correlation of u_x and v_rec on the same clock.
    pub same_clock_corr_v: Option<f64>,
    /// Correlation of ω and ω_rec on the same clock.
    pub same_clock_corr_omega: Option<f64>,
    /// Largest |u_y| computed (m/s).
    pub max_abs_u_y: f64,
    /// Whether the goal was reached.
    pub reached: bool,
    /// Contacts.
    pub collisions: u64,
    /// Control steps.
    pub steps: usize,
}

/// Everything behind figures 11 and 12.
#[derive(Debug, Clone, PartialEq)]
pub struct TrackingRun {
    /// The metrics.
    pub metrics: TrackingMetrics,
    /// The expected path.
    pub expected: Vec<[f64; 2]>,
    /// The actual (ground-truth) path.
    pub actual: Vec<[f64; 2]>,
    /// Computed (u_x, u_y, ω) per control step.
    pub computed: Vec<[f64; 3]>,
    /// Recorded (v, ω) of the demonstration.
    pub recorded: Vec<[f64; 2]>,
    /// DTW alignment of v.
    pub align_v: Vec<(usize, usize)>,
    /// DTW alignment of ω.
    pub align_omega: Vec<(usize, usize)>,
}

impl TrackingRun {
    /// The metrics of one run of `controller` following `reference`:
    /// `expected` is the desired path, `actual` the driven one, `computed`
    /// the (u_x, u_y, ω) after each command; the `model_*` and
    /// `with_obstacle_*` fields are left for the caller.
    ///
    /// # Errors
    /// A path is empty or not finite, or a velocity series cannot be
    /// aligned (empty or not finite).
    pub fn evaluate(
        reference: &DemoReference,
        controller: &str,
        expected: Vec<[f64; 2]>,
        actual: Vec<[f64; 2]>,
        computed: Vec<[f64; 3]>,
        reached: bool,
        collisions: u64,
    ) -> Result<TrackingRun> {
        let rmse = path_rmse(&expected, &actual)?;
        let demo_rmse = path_rmse(&reference.path, &actual)?;
        let ux: Vec<f64> = computed.iter().map(|c| c[0]).collect();
        let w: Vec<f64> = computed.iter().map(|c| c[2]).collect();
        let rv: Vec<f64> = reference.recorded.iter().map(|c| c[0]).collect();
        let rw: Vec<f64> = reference.recorded.iter().map(|c| c[1]).collect();
        let cv = compare_series(&ux, &rv)?;
        let cw = compare_series(&w, &rw)?;
        let metrics = TrackingMetrics {
            controller: controller.to_string(),
            demo: reference.name.clone(),
            path_rmse_m: rmse,
            model_path_rmse_m: None,
            model_banded_corr_v: None,
            model_banded_corr_omega: None,
            model_same_clock_corr_v: None,
            model_same_clock_corr_omega: None,
            model_corr_v: None,
            model_corr_omega: None,
            model_from_demo_start_path_rmse_m: None,
            model_from_demo_start_banded_corr_v: None,
            model_from_demo_start_banded_corr_omega: None,
            model_from_demo_start_same_clock_corr_v: None,
            model_from_demo_start_same_clock_corr_omega: None,
            demo_path_rmse_m: demo_rmse,
            with_obstacle_path_rmse_m: None,
            with_obstacle_corr_v: None,
            with_obstacle_corr_omega: None,
            dtw_v: cv.dtw,
            dtw_omega: cw.dtw,
            corr_v: cv.corr,
            corr_omega: cw.corr,
            banded_corr_v: cv.banded_corr,
            banded_corr_omega: cw.banded_corr,
            same_clock_corr_v: cv.same_clock_corr,
            same_clock_corr_omega: cw.same_clock_corr,
            max_abs_u_y: computed.iter().map(|c| c[1].abs()).fold(0.0, f64::max),
            reached,
            collisions,
            steps: computed.len(),
        };
        Ok(TrackingRun {
            metrics,
            expected,
            actual,
            computed,
            recorded: reference.recorded.clone(),
            align_v: cv.path,
            align_omega: cw.path,
        })
    }
}

/// A controller wrapper that records the body velocities a probe reads after
/// each command. It is driven as its inner controller is (its
/// [`Controller::access`] mirrors the inner one's), so it passes on exactly
/// what the inner controller may see.
struct Probed<'a, C, F> {
    inner: &'a mut C,
    probe: F,
    out: Vec<[f64; 3]>,
}

impl<C: Controller, F> Probed<'_, C, F> {
    /// The error for an inner controller whose access changed between the
    /// wrapper's `access` and the call it forwards.
    fn access_changed(&self) -> ControlError {
        ControlError::InvalidArgument {
            name: "controller",
            reason: format!(
                "`{}` changed its Controller::access during an episode: it must always return the same kind",
                self.inner.name()
            ),
        }
    }
}

impl<C: Controller, F: FnMut(&C, &Twist) -> [f64; 3]> Controller for Probed<'_, C, F> {
    fn name(&self) -> &str {
        self.inner.name()
    }

    fn access(&mut self) -> Access<'_> {
        if matches!(self.inner.access(), Access::Sensors(_)) {
            Access::Sensors(self)
        } else {
            Access::MapAware(self)
        }
    }
}

impl<C: Controller, F: FnMut(&C, &Twist) -> [f64; 3]> SensorController for Probed<'_, C, F> {
    fn reset(&mut self, view: &SensorView<'_>) -> Result<()> {
        self.out.clear();
        match self.inner.access() {
            Access::Sensors(c) => c.reset(view),
            Access::MapAware(_) => Err(self.access_changed()),
        }
    }

    fn command(&mut self, view: &SensorView<'_>) -> Result<Twist> {
        let cmd = match self.inner.access() {
            Access::Sensors(c) => c.command(view)?,
            Access::MapAware(_) => return Err(self.access_changed()),
        };
        self.out.push((self.probe)(self.inner, &cmd));
        Ok(cmd)
    }
}

impl<C: Controller, F: FnMut(&C, &Twist) -> [f64; 3]> MapAwareController for Probed<'_, C, F> {
    fn reset(&mut self, map: &Map, view: &SensorView<'_>, loc: &Localisation) -> Result<()> {
        self.out.clear();
        match self.inner.access() {
            Access::MapAware(c) => c.reset(map, view, loc),
            Access::Sensors(_) => Err(self.access_changed()),
        }
    }

    fn command(&mut self, view: &SensorView<'_>, loc: &Localisation) -> Result<Twist> {
        let cmd = match self.inner.access() {
            Access::MapAware(c) => c.command(view, loc)?,
            Access::Sensors(_) => return Err(self.access_changed()),
        };
        self.out.push((self.probe)(self.inner, &cmd));
        Ok(cmd)
    }
}

/// The demonstration to follow: its name, start and recorded commands.
#[derive(Debug, Clone, PartialEq)]
pub struct DemoReference {
    /// File name, for the report.
    pub name: String,
    /// Its start pose.
    pub start: Pose2,
    /// Its world seed.
    pub seed: u64,
    /// Its recorded commands (v, ω), one per frame.
    pub recorded: Vec<[f64; 2]>,
    /// Its recorded (ground-truth) path.
    pub path: Vec<[f64; 2]>,
}

/// Runs the experiment: `controller` from the demo's start in `world`;
/// `expected` is the desired path; `probe` reads (u_x, u_y, ω) after each
/// command (for a controller without a body-velocity estimate, (v, 0, ω)).
pub fn run_tracking<C: Controller>(
    world: &mut World,
    controller: &mut C,
    reference: &DemoReference,
    expected: Vec<[f64; 2]>,
    limits: EpisodeLimits,
    probe: impl FnMut(&C, &Twist) -> [f64; 3],
) -> Result<TrackingRun> {
    if reference.recorded.len() < 2 {
        return Err(ControlError::InvalidArgument {
            name: "demonstration",
            reason: format!(
                "`{}` has {} recorded commands: need at least 2",
                reference.name,
                reference.recorded.len()
            ),
        });
    }
    let mut probed = Probed {
        inner: controller,
        probe,
        out: Vec::new(),
    };
    let ep: Episode = run_episode(
        world,
        &mut probed,
        reference.start,
        reference.seed,
        limits,
        None,
    )?;
    let actual: Vec<[f64; 2]> = ep.poses.iter().map(|p| [p.x, p.y]).collect();
    TrackingRun::evaluate(
        reference,
        &ep.controller,
        expected,
        actual,
        probed.out,
        ep.reached,
        ep.collisions,
    )
}
