//! AFL++ target `demo_index`: the body is [`gmrnav_fuzz::demo_index`], shared with the replay test.

fn main() {
    afl::fuzz!(|data: &[u8]| {
        gmrnav_fuzz::demo_index(data);
    });
}
