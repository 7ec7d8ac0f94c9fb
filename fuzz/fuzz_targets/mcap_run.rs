//! AFL++ target `mcap_run`: the body is [`gmrnav_fuzz::mcap_run`], shared with the replay test.

fn main() {
    afl::fuzz!(|data: &[u8]| {
        gmrnav_fuzz::mcap_run(data);
    });
}
