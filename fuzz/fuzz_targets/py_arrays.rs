//! AFL++ target `py_arrays`: the body is [`gmrnav_fuzz::py_arrays`], shared with the replay test.

fn main() {
    afl::fuzz!(|data: &[u8]| {
        gmrnav_fuzz::py_arrays(data);
    });
}
