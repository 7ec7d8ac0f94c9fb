//! AFL++ target `gmm_model`: the body is [`gmrnav_fuzz::gmm_model`], shared with the replay test.

fn main() {
    afl::fuzz!(|data: &[u8]| {
        gmrnav_fuzz::gmm_model(data);
    });
}
