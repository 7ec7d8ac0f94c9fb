//! AFL++ target `map_json`: the body is [`gmrnav_fuzz::map_json`], shared with the replay test.

fn main() {
    afl::fuzz!(|data: &[u8]| {
        gmrnav_fuzz::map_json(data);
    });
}
