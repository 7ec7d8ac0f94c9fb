//! Helpers shared by the control crate's integration tests.

use std::path::Path;

use control::jobs::demo;

/// Records `n` demonstrations of the builtin map `map` into
/// `dir/demos/demo_000.mcap`, … with the `demo` job in the paper's setup
/// (seed 0, one goal, one layout: `demo::Options::paper`; these tests
/// were written against it), with its index.json.
pub fn record_demos(map: &str, n: u32, dir: &Path) -> demo::Output {
    let opts = demo::Options {
        n,
        ..demo::Options::paper(map, dir)
    };
    demo::run(&opts, &mut ()).unwrap()
}
