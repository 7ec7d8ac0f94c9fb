//! Shared helpers for the criterion benchmarks in `benches/`.

pub mod gmr_model;
pub mod scene;

/// The `main` of every benchmark here: `criterion_main!` over the given
/// benchmark functions, with criterion's default configuration but no
/// plots (its plotters backend needs system fonts that CI machines may
/// lack, and panics with `FontUnavailable` without them; the numbers are
/// what we compare). Expands to criterion paths, so the bench using it
/// must depend on `criterion`.
#[macro_export]
macro_rules! bench_main {
    ($($target:path),+ $(,)?) => {
        criterion::criterion_group! {
            name = benches;
            config = criterion::Criterion::default().without_plots();
            targets = $($target),+
        }
        criterion::criterion_main!(benches);
    };
}
