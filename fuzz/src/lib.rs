//! The fuzz targets' bodies: one function per loader, from the input's bytes
//! to the loader and, when it accepts them, to what its caller does next
//! with the result. An `Err` is a correct answer to bad input; a panic, an
//! abort or a hang is a bug.
//!
//! This file is shared: the AFL++ binaries in `fuzz/fuzz_targets/` call
//! these functions, and the workspace's replay test
//! (`tests/tests/fuzz_corpus.rs`) includes this same file with `#[path]`
//! and runs every committed corpus file through them, so a crash the fuzzer
//! once found stays found without AFL++ installed. It therefore uses only
//! crates the `gmrnav-tests` crate depends on (gmm-core, sim2d, control,
//! nalgebra) and nothing of afl.

use std::path::Path;

use control::learn::demo_index::DemoIndex;
use control::learn::policy_model::PolicyModel;
use control::policy::kind::PolicyKind;
use gmm_core::dtw::{dtw, dtw_multi};
use gmm_core::em::{GmmParams, InitMethod};
use gmm_core::gmr::Gmr;
use gmm_core::model_file::ModelFile;
use gmm_core::trajectory::{
    moving_average, moving_average_columns, resample_uniform, savitzky_golay,
    savitzky_golay_columns, trim_still, unwrap_angles,
};
use gmm_core::{CovarianceType, GaussianMixture};
use nalgebra::{DMatrix, DVector};
use sim2d::Map;
use sim2d::read::read_run_bytes;
use sim2d::world::WorldConfig;

/// A fuzz target: its name (the folder under `fuzz/corpus/` and the AFL++
/// binary's name) and its body.
pub struct Target {
    /// The target's name.
    pub name: &'static str,
    /// Runs one input.
    pub run: fn(&[u8]),
}

/// Every target, in the order of `fuzz/README.md`.
pub const TARGETS: [Target; 6] = [
    Target {
        name: "map_json",
        run: map_json,
    },
    Target {
        name: "gmm_model",
        run: gmm_model,
    },
    Target {
        name: "policy_model",
        run: policy_model,
    },
    Target {
        name: "demo_index",
        run: demo_index,
    },
    Target {
        name: "mcap_run",
        run: mcap_run,
    },
    Target {
        name: "py_arrays",
        run: py_arrays,
    },
];

/// The text loaders read files with `read_to_string`, which refuses bytes
/// that are not UTF-8 before any parsing: such inputs are not the parser's.
fn text(data: &[u8]) -> Option<&str> {
    std::str::from_utf8(data).ok()
}

/// A map file (`--map`, `gmrnav.Map`): [`Map::from_json`] parses and
/// validates it; a map it accepts is then serialised and queried the way
/// the jobs use a map (bounds, the start region, obstacle distances).
pub fn map_json(data: &[u8]) {
    let Some(s) = text(data) else { return };
    let Ok(map) = Map::from_json(s, "fuzz") else {
        return;
    };
    let _ = map.to_json();
    let _ = map.validate();
    let start = map.start_centre();
    let _ = map.distance_to_obstacles([start.x, start.y]);
    let _ = map.distance_to_walls(map.goal);
    for o in &map.obstacles {
        let _ = o.shape.bounds();
    }
}

/// A GMM model file (`GaussianMixture.load`, each variable of a bundle):
/// [`ModelFile::from_json`]; an accepted model is scored at its own means,
/// which touches every component's Cholesky factor.
pub fn gmm_model(data: &[u8]) {
    let Some(s) = text(data) else { return };
    let Ok(file) = ModelFile::from_json(s, "fuzz") else {
        return;
    };
    let m = &file.model;
    let d = m.n_features();
    let rows: Vec<f64> = m.means().iter().flat_map(|v| v.iter().copied()).collect();
    let x = DMatrix::from_row_slice(m.n_components(), d, &rows);
    let _ = m.score_samples(&x);
    let _ = m.predict(&x);
    let _ = file.to_json();
}

/// The policy bundle `model.json` (`track --model`, `gmrnav` policies):
/// [`PolicyModel::from_json`]; from an accepted bundle every learned policy
/// is built as `track` builds it ([`PolicyKind::make`]).
pub fn policy_model(data: &[u8]) {
    let Some(s) = text(data) else { return };
    let Ok(model) = PolicyModel::from_json(s, "fuzz") else {
        return;
    };
    let _ = model.to_json();
    let world = WorldConfig::default();
    for kind in PolicyKind::ALL {
        let _ = kind.make(&model, &world);
    }
}

/// `demos/index.json` (read by `train` and `track`): [`DemoIndex::from_json`].
pub fn demo_index(data: &[u8]) {
    let Some(s) = text(data) else { return };
    if let Ok(index) = DemoIndex::from_json(s, Path::new("fuzz")) {
        let _ = index.to_json();
    }
}

/// A recorded run (`demos/*.mcap`, `gmrnav.read_run`): [`read_run_bytes`],
/// the body of `sim2d::read::read_run` after the file is read.
pub fn mcap_run(data: &[u8]) {
    if let Ok(run) = read_run_bytes(data, "fuzz") {
        let _ = run.map.to_json();
        let _ = run.len();
    }
}

/// Reads the fuzzer's bytes as small counts and numbers. Running out of
/// bytes gives zeros, so every input decodes.
struct Reader<'a> {
    data: &'a [u8],
}

impl Reader<'_> {
    fn byte(&mut self) -> u8 {
        match self.data.split_first() {
            Some((b, rest)) => {
                self.data = rest;
                *b
            }
            None => 0,
        }
    }

    /// 1 (one value more than the function expects, to test its length
    /// check) for the byte 0xff, else 0.
    fn one_more(&mut self) -> usize {
        usize::from(self.byte() == 0xff)
    }

    /// A count in `0..n`.
    fn below(&mut self, n: usize) -> usize {
        usize::from(self.byte()) % n
    }

    /// A number: most tags are small values on a 1/16 grid (so that
    /// well-formed weights and covariances are easy to hit), the rest the
    /// edge cases a numpy array can hold, or any 8 bytes as an f64.
    fn num(&mut self) -> f64 {
        match self.byte() {
            t @ 0..=0xef => (f64::from(t) - 120.0) / 16.0,
            0xf0 => {
                let mut b = [0u8; 8];
                for x in &mut b {
                    *x = self.byte();
                }
                f64::from_le_bytes(b)
            }
            0xf1 => f64::NAN,
            0xf2 => f64::INFINITY,
            0xf3 => f64::NEG_INFINITY,
            0xf4 => f64::MAX,
            0xf5 => -f64::MAX,
            0xf6 => f64::MIN_POSITIVE,
            0xf7 => 5e-324,
            0xf8 => 1e-12,
            0xf9 => 1e12,
            0xfa => -0.0,
            0xfb => 1e154,
            0xfc => 1e-154,
            0xfd => std::f64::consts::PI,
            0xfe => 1e300,
            0xff => -1e300,
        }
    }

    fn nums(&mut self, n: usize) -> Vec<f64> {
        (0..n).map(|_| self.num()).collect()
    }

    fn matrix(&mut self, r: usize, c: usize) -> DMatrix<f64> {
        DMatrix::from_row_slice(r, c, &self.nums(r * c))
    }

    /// `n` feature indices, in `0..bound + 1` so that one past the end,
    /// and repeats, are drawn too.
    fn indices(&mut self, n: usize, bound: usize) -> Vec<usize> {
        (0..n).map(|_| self.below(bound + 1)).collect()
    }

    fn covariance_type(&mut self) -> CovarianceType {
        if self.byte() & 1 == 0 {
            CovarianceType::Full
        } else {
            CovarianceType::Diag
        }
    }

    /// A mixture's parameters as `Mixture.from_params` passes them on:
    /// K weights, K means of length d, K d×d covariances (diagonal for a
    /// diagonal model). A flag byte asks for the weights normalised and the
    /// covariances made A·Aᵀ + I/16, as a user's would be, so that the
    /// queries behind construction are reached; otherwise the raw values
    /// test construction's own checks.
    fn mixture_params(
        &mut self,
        k: usize,
        d: usize,
        t: CovarianceType,
    ) -> (DVector<f64>, Vec<DVector<f64>>, Vec<DMatrix<f64>>) {
        let tidy = self.byte();
        let mut w = DVector::from_vec(self.nums(k));
        if tidy & 1 != 0 {
            w = w.map(f64::abs);
            let s = w.sum();
            if s > 0.0 {
                w /= s;
            }
        }
        let means = (0..k).map(|_| DVector::from_vec(self.nums(d))).collect();
        let covs = (0..k)
            .map(|_| {
                let a = self.matrix(d, d);
                let mut c = if tidy & 2 != 0 {
                    &a * a.transpose() + DMatrix::identity(d, d) / 16.0
                } else {
                    a
                };
                if t == CovarianceType::Diag && tidy & 4 == 0 {
                    c = DMatrix::from_diagonal(&c.diagonal());
                }
                c
            })
            .collect();
        (w, means, covs)
    }

    /// A mixture built through `GaussianMixture::from_params`, if it accepts
    /// the drawn parameters.
    fn mixture(&mut self) -> Option<GaussianMixture> {
        let (k, d) = (1 + self.below(4), 1 + self.below(4));
        let t = self.covariance_type();
        let (w, m, c) = self.mixture_params(k, d, t);
        GaussianMixture::from_params(w, m, c, t).ok()
    }
}

/// The Python API's array arguments, after `py/src/conv.rs` has turned them
/// into f64 vectors and matrices, through the gmm-core functions that the
/// bindings (`py/src/gmm.rs`, `py/src/preprocess.rs`) call with them:
/// mixture construction and queries, GMR, conditioning, the EM fit, DTW and
/// the trajectory preprocessing. The conversion itself needs a Python
/// interpreter and numpy (it calls `numpy.asarray`), so it is not linked
/// here; the values reach gmm-core unfiltered (NaN and infinities
/// included), which is stricter than through Python, where `conv::array`
/// refuses them first. The first byte picks the function; the sizes are
/// small so that one input runs in well under a millisecond.
pub fn py_arrays(data: &[u8]) {
    let mut r = Reader { data };
    match r.byte() % 8 {
        0 => {
            // Mixture.from_params, then score_samples/score/predict_proba/predict/bic/sample.
            let Some(m) = r.mixture() else { return };
            let n = 1 + r.below(8);
            let x = r.matrix(n, m.n_features());
            let _ = m.score_samples(&x);
            let _ = m.score(&x);
            let _ = m.predict_proba(&x);
            let _ = m.predict(&x);
            let _ = m.bic(&x);
            let _ = m.aic(&x);
            let _ = m.sample(r.below(8), u64::from(r.byte()));
            let wrong = r.matrix(n, m.n_features() + 1);
            let _ = m.score_samples(&wrong);
        }
        1 => {
            // Mixture.regress: Gmr::new, then the batch with and without covariances.
            let Some(m) = r.mixture() else { return };
            let d = m.n_features();
            let (ni, no) = (r.below(d + 1), r.below(d + 1));
            let input = r.indices(ni, d);
            let output = r.indices(no, d);
            let Ok(gmr) = Gmr::new(&m, &input, &output) else {
                return;
            };
            let n = r.below(6);
            let cols = input.len() + r.one_more();
            let x = r.matrix(n, cols);
            let _ = gmr.predict_batch(&x);
            let _ = gmr.predict_mean_batch(&x);
            let one = r.nums(cols);
            let _ = gmr.predict(&one);
            let _ = gmr.predict_with_derivative(&one);
        }
        2 => {
            // Mixture.condition.
            let Some(m) = r.mixture() else { return };
            let d = m.n_features();
            let ni = r.below(d + 2);
            let input = r.indices(ni, d);
            let extra = r.one_more();
            let x = r.nums(ni + extra);
            if let Ok(c) = m.condition(&input, &x) {
                let _ = c.to_json();
            }
        }
        3 => {
            // fit: the EM fit with every init method.
            let n = r.below(24);
            let d = 1 + r.below(3);
            let x = r.matrix(n, d);
            let k = 1 + r.below(4);
            let t = r.covariance_type();
            let init = match r.byte() % 4 {
                0 => InitMethod::KMeansPlusPlus,
                1 => InitMethod::KBins {
                    column: r.below(d + 1),
                },
                2 => InitMethod::Random,
                _ => {
                    let (weights, means, covariances) = r.mixture_params(k, d, t);
                    InitMethod::Given {
                        weights,
                        means,
                        covariances,
                    }
                }
            };
            let params = GmmParams::new(k)
                .covariance_type(t)
                .tol(r.num())
                .reg_covar(r.num())
                .max_iter(r.below(8))
                .n_init(r.below(3))
                .init(init)
                .seed(u64::from(r.byte()));
            let _ = params.fit(&x);
        }
        4 => {
            // dtw, 1-D and multivariate.
            let (na, nb) = (r.below(24), r.below(24));
            let band = match r.byte() {
                b @ 0..=127 => Some(usize::from(b % 32)),
                _ => None,
            };
            let a = r.nums(na);
            let b = r.nums(nb);
            let _ = dtw(&a, &b, band);
            let c = r.below(3);
            let am = r.matrix(na, c);
            let extra = r.one_more();
            let bm = r.matrix(nb, c + extra);
            let _ = dtw_multi(&am, &bm, band);
        }
        5 => {
            // moving_average, savitzky_golay.
            let n = r.below(24);
            let c = r.below(3);
            let x = r.matrix(n, c);
            let (window, poly) = (r.below(32), r.below(12));
            let _ = moving_average_columns(&x, window);
            let _ = savitzky_golay_columns(&x, window, poly);
            let v = r.nums(n);
            let _ = moving_average(&v, window);
            let _ = savitzky_golay(&v, window, poly);
        }
        6 => {
            // unwrap, resample.
            let n = r.below(24);
            let extra = r.one_more();
            let t = r.nums(n + extra);
            let c = r.below(3);
            let v = r.matrix(n, c);
            let _ = resample_uniform(&t, &v, r.below(64));
            let _ = unwrap_angles(&t);
        }
        _ => {
            // trim_still_range.
            let n = r.below(24);
            let extra = r.one_more();
            let t = r.nums(n + extra);
            let c = r.below(4);
            let p = r.matrix(n, c);
            let _ = trim_still(&t, &p, r.num());
        }
    }
}
