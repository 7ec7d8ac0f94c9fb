//! Damaged, foreign and incomplete files give a clear `SimError::Recording`
//! naming the path, never a panic.

mod record_support;

use std::collections::BTreeMap;

use record_support::{frames, test_map};
use sim2d::SimError;
use sim2d::read::{read_run, read_run_bytes};
use sim2d::record::Recorder;

/// A valid recording's bytes: header, metadata, a zstd chunk, summary and footer.
fn valid_bytes() -> Vec<u8> {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.mcap");
    let mut rec = Recorder::create(&path, &test_map()).unwrap();
    for f in &frames(60) {
        rec.write(f).unwrap();
    }
    rec.finish().unwrap();
    std::fs::read(&path).unwrap()
}

fn recording_error(bytes: &[u8], what: &str) -> String {
    match read_run_bytes(bytes, "damaged.mcap") {
        Err(SimError::Recording { path, reason }) => {
            assert_eq!(path, std::path::Path::new("damaged.mcap"));
            reason
        }
        Err(other) => panic!("{what}: expected SimError::Recording, got {other}"),
        Ok(run) => panic!("{what}: read {} frames from a damaged file", run.len()),
    }
}

#[test]
fn the_fixture_is_valid() {
    assert_eq!(read_run_bytes(&valid_bytes(), "ok.mcap").unwrap().len(), 60);
}

#[test]
fn truncated_files_are_errors_at_every_cut() {
    let bytes = valid_bytes();
    let n = bytes.len();
    let mut cuts: Vec<usize> = vec![0, 1, 7, 8, 9, 20, n - 1, n - 7, n - 8, n - 9, n - 30];
    cuts.extend((1..40).map(|i| i * n / 40));
    for cut in cuts {
        let reason = recording_error(&bytes[..cut], &format!("cut at {cut} of {n}"));
        assert!(
            reason.contains("truncated") || reason.contains("not an MCAP"),
            "cut at {cut}: {reason}"
        );
    }
}

#[test]
fn corrupted_bytes_are_errors() {
    let bytes = valid_bytes();
    let n = bytes.len();
    // Flip one byte at offsets spread over the whole file, header to footer.
    let mut offsets: Vec<usize> = (0..97).map(|i| 8 + i * (n - 16) / 97).collect();
    offsets.extend([n - 9, n - 12, n - 20, n - 29]);
    for at in offsets {
        let mut damaged = bytes.clone();
        damaged[at] ^= 0x5a;
        recording_error(&damaged, &format!("byte {at} of {n} flipped"));
    }
    // A run of garbage over the middle.
    let mut damaged = bytes.clone();
    for (i, b) in damaged[n / 3..n / 3 + 200].iter_mut().enumerate() {
        *b = (i * 37 % 251) as u8;
    }
    recording_error(&damaged, "garbage in the middle");
}

#[test]
fn foreign_files_are_errors() {
    let reason = recording_error(br#"{"size": [7.5, 5.0]}"#, "a JSON file");
    assert!(reason.contains("not an MCAP"), "{reason}");
    let reason = recording_error(b"", "an empty file");
    assert!(reason.contains("not an MCAP"), "{reason}");
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("text.mcap");
    std::fs::write(&path, "hello").unwrap();
    match read_run(&path) {
        Err(SimError::Recording { path: p, reason }) => {
            assert!(p.ends_with("text.mcap"));
            assert!(reason.contains("not an MCAP"), "{reason}");
        }
        other => panic!("expected an error, got {other:?}"),
    }
}

fn other_mcap(build: impl FnOnce(&mut mcap::Writer<std::io::Cursor<Vec<u8>>>)) -> Vec<u8> {
    let mut w = mcap::Writer::new(std::io::Cursor::new(Vec::new())).unwrap();
    build(&mut w);
    w.finish().unwrap();
    w.into_inner().into_inner()
}

#[test]
fn an_mcap_without_the_expected_channels_is_an_error() {
    // Someone else's recording.
    let foreign = other_mcap(|w| {
        let s = w.add_schema("Foo", "jsonschema", b"{}").unwrap();
        let c = w.add_channel(s, "/foo", "json", &BTreeMap::new()).unwrap();
        let header = mcap::records::MessageHeader {
            channel_id: c,
            sequence: 0,
            log_time: 0,
            publish_time: 0,
        };
        w.write_to_known_channel(&header, b"{}").unwrap();
    });
    let reason = recording_error(&foreign, "a foreign MCAP");
    assert!(
        reason.contains("missing metadata record gmrnav.run"),
        "{reason}"
    );

    // gmrnav's metadata but no channels.
    let no_channels = other_mcap(gmrnav_metadata);
    let reason = recording_error(&no_channels, "no channels");
    assert!(reason.contains("missing channel /state"), "{reason}");

    // Two channels claiming to be /state.
    let twice = other_mcap(|w| {
        gmrnav_metadata(w);
        for name in ["gmrnav.FrameState", "other.State"] {
            let s = w.add_schema(name, "protobuf", b"").unwrap();
            w.add_channel(s, "/state", "protobuf", &BTreeMap::new())
                .unwrap();
        }
    });
    let reason = recording_error(&twice, "two /state channels");
    assert!(reason.contains("two channels are named /state"), "{reason}");

    // A later format version.
    let future = other_mcap(|w| gmrnav_metadata_version(w, "2"));
    let reason = recording_error(&future, "format version 2");
    assert!(
        reason.contains("version 2 is not supported (this build reads version 1)"),
        "{reason}"
    );
}

/// gmrnav's three metadata records, for an otherwise empty run.
fn gmrnav_metadata(w: &mut mcap::Writer<std::io::Cursor<Vec<u8>>>) {
    gmrnav_metadata_version(w, "1");
}

fn gmrnav_metadata_version(w: &mut mcap::Writer<std::io::Cursor<Vec<u8>>>, version: &str) {
    let map_json = serde_json::to_string(&test_map()).unwrap();
    let meta = |name: &str, kv: &[(&str, &str)]| mcap::records::Metadata {
        name: name.to_string(),
        metadata: kv
            .iter()
            .map(|(k, v)| (k.to_string(), v.to_string()))
            .collect(),
    };
    let run = [
        ("format", "gmrnav-run"),
        ("version", version),
        ("map_name", "x"),
        ("map_json", map_json.as_str()),
    ];
    w.write_metadata(&meta("gmrnav.run", &run)).unwrap();
    w.write_metadata(&meta("gmrnav.user", &[])).unwrap();
    w.write_metadata(&meta(
        "gmrnav.summary",
        &[("frame_count", "0"), ("scan_count", "0")],
    ))
    .unwrap();
}
