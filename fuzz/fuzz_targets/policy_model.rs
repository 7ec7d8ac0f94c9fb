//! AFL++ target `policy_model`: the body is [`gmrnav_fuzz::policy_model`], shared with the replay test.

fn main() {
    afl::fuzz!(|data: &[u8]| {
        gmrnav_fuzz::policy_model(data);
    });
}
