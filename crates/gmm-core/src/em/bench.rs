//! Entry points into the EM passes, for the criterion benches
//! (`benches/benches/em.rs`) and for profiling: the whole fast pass and the
//! whole exact pass on a chosen body, each step of the fast pass's AVX-512
//! body on one block, and the AVX-512 FMA peak of the machine to compare
//! them with. Not needed to fit a model.
//! x86-64 only (the bodies it times are).

use nalgebra::DMatrix;

use crate::GaussianMixture;
use crate::kernel::exact::{self, BLOCK, Comps};
use crate::kernel::quadratic::{self, Basis, QuadForm, simd};

pub use crate::kernel::quadratic::Body;

/// Whether this CPU runs `body`.
pub fn available(body: Body) -> bool {
    body.available()
}

/// The body [`crate::em::GmmParams::fit`] uses on this CPU.
pub fn best() -> Body {
    Body::best()
}

/// The fast pass of one mixture over one data set.
#[derive(Debug, Clone)]
pub struct FastPass {
    q: QuadForm,
    k: usize,
    data: DMatrix<f64>,
}

impl FastPass {
    /// The pass of `model` over `data` (one sample per row), or `None`
    /// when the fast pass's precision bound declines this mixture (EM
    /// then uses the exact pass) or the widths differ.
    pub fn new(model: &GaussianMixture, data: DMatrix<f64>) -> Option<Self> {
        if data.ncols() != model.n_features() || data.nrows() == 0 {
            return None;
        }
        let comps = Comps::from_model(model);
        let q = QuadForm::new(&comps, &Basis::new(&data))?;
        Some(Self {
            q,
            k: model.n_components(),
            data,
        })
    }

    /// One E-step with the M-step statistics on `body`, on the rayon
    /// pool: the work of one EM iteration but the M-step's K small
    /// factorisations. Returns the log-likelihood; `None` when the CPU
    /// cannot run `body`.
    pub fn e_step(&self, body: Body) -> Option<f64> {
        body.available()
            .then(|| quadratic::e_step_stats_on(body, &self.q, self.k, &self.data).loglik)
    }

    /// The AVX-512 body's per-block state with the block of samples from
    /// row `start` taken through every step once, ready to time one step
    /// at a time with [`BlockSteps::run`]; `None` without AVX-512F or
    /// when `start` is past the data.
    pub fn avx512_block(&self, start: usize) -> Option<BlockSteps<'_>> {
        if !(Body::Avx512.available() && start < self.data.nrows()) {
            return None;
        }
        let mut s = BlockSteps {
            pass: self,
            chunk: simd::Chunk::new(self.q.n_features(), self.k),
            start,
        };
        for step in Step::ALL {
            s.run(step);
        }
        Some(s)
    }
}

/// The exact pass (per-component differences, the pass EM takes when the
/// fast pass's precision bound declines) of one mixture over one data set.
#[derive(Debug, Clone)]
pub struct ExactPass {
    comps: Comps,
    data: DMatrix<f64>,
}

impl ExactPass {
    /// The pass of `model` over `data` (one sample per row); `None` when
    /// the widths differ or `data` is empty.
    pub fn new(model: &GaussianMixture, data: DMatrix<f64>) -> Option<Self> {
        (data.ncols() == model.n_features() && data.nrows() > 0).then(|| Self {
            comps: Comps::from_model(model),
            data,
        })
    }

    /// One E-step with the M-step statistics on `body` (every body gives
    /// the same bits), on the rayon pool. Returns the log-likelihood;
    /// `None` when the CPU cannot run `body`.
    pub fn e_step(&self, body: Body) -> Option<f64> {
        body.available()
            .then(|| exact::e_step_stats_on(body, &self.comps, &self.data, None).loglik)
    }
}

/// One step of the AVX-512 body on one block (see `kernel::quadratic::simd`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Step {
    /// The F features of each sample (1, x − c, the products).
    Features,
    /// The K × F by F × BLOCK product: every log-density.
    LogDensities,
    /// Log-sum-exp, responsibilities and the block's log-likelihood.
    LogSumExp,
    /// The M-step statistics Γ·Zᵀ.
    Accumulate,
}

impl Step {
    /// Every step, in pass order.
    pub const ALL: [Step; 4] = [
        Step::Features,
        Step::LogDensities,
        Step::LogSumExp,
        Step::Accumulate,
    ];
}

/// One block's state for timing the AVX-512 steps one at a time.
pub struct BlockSteps<'a> {
    pass: &'a FastPass,
    chunk: simd::Chunk,
    start: usize,
}

impl BlockSteps<'_> {
    /// Samples per block.
    pub const BLOCK: usize = BLOCK;

    /// Runs `step` once on the block's current state and returns a value
    /// that depends on its result (for `black_box`). Re-running a step on
    /// its own output does the same work (the log-sum-exp then normalises
    /// responsibilities instead of log-densities).
    pub fn run(&mut self, step: Step) -> f64 {
        let p = self.pass;
        let (n, f, k) = (p.data.nrows(), p.q.n_features(), p.k);
        let len = BLOCK.min(n - self.start);
        let x = p.data.as_slice();
        let c = &mut self.chunk;
        // SAFETY: a BlockSteps exists only when AVX-512F was detected (see
        // FastPass::avx512_block).
        #[allow(unsafe_code)]
        unsafe {
            match step {
                Step::Features => simd::features(&p.q, x, n, self.start, len, &mut c.z),
                Step::LogDensities => simd::products(p.q.coef(), f, k, &c.z, &mut c.lp),
                Step::LogSumExp => return simd::normalise(k, len, &mut c.lp),
                Step::Accumulate => simd::accumulate(f, k, &c.lp, &c.z, &mut c.acc),
            }
        }
        c.z[BLOCK] + c.lp[0] + c.acc[0]
    }
}

/// Times `iters` rounds of 16 independent chains of 512-bit FMAs (16 ×
/// 8 lanes × 2 flop per round): the machine's FMA peak per core, to
/// compare the steps with. Returns a value for `black_box`; `None` without
/// AVX-512F.
pub fn avx512_fma_peak(iters: u64) -> Option<f64> {
    Body::Avx512.available().then(|| simd::fma_chains(iters))
}
