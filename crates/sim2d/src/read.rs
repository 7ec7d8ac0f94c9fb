//! Reading a recorded run back as arrays, one entry per recorded frame.
//!
//! The file is read in one linear pass with mcap's sans-io reader, which
//! checks every chunk CRC and the data- and summary-section CRCs, so a
//! truncated or corrupted file is an error ([`SimError::Recording`] naming
//! the path and the problem), never a panic or silently wrong data. The
//! values come from the lossless `/state` channel and the scans' ranges from
//! `/scan`; the other per-frame channels are checked to have one message per
//! frame.

use std::collections::{BTreeMap, HashMap};
use std::path::Path;

use foxglove::schemas::LaserScan as FgLaserScan;
use mcap::records::Record;
use mcap::sans_io::linear_reader::{LinearReadEvent, LinearReader, LinearReaderOptions};

use crate::error::{Result, SimError};
use crate::map::Map;
use crate::record::PaperVariables;
use crate::record::schema::{self, FrameState, PaperVariablesMsg, Twist2DStamped};
use crate::types::{LaserScan, Odometry, Pose2, Twist};

/// A recorded run: one entry per recorded frame in every `Vec`.
#[derive(Debug, Clone, PartialEq)]
pub struct RecordedRun {
    /// The map's name.
    pub map_name: String,
    /// The map the run was recorded on.
    pub map: Map,
    /// The goal of the run (the frames' goal; the map's when no frame was recorded).
    pub goal: [f64; 2],
    /// Simulated times (s).
    pub t: Vec<f64>,
    /// Ground-truth poses.
    pub pose: Vec<Pose2>,
    /// Odometry.
    pub odom: Vec<Odometry>,
    /// Commanded twists.
    pub cmd: Vec<Twist>,
    /// Closest points seen (world frame), `None` when nothing was in range.
    pub closest_point: Vec<Option<[f64; 2]>>,
    /// The scan of each frame (frames between two sensor updates share one).
    pub scans: Vec<LaserScan>,
    /// The paper's variables, as written on `/paper`.
    pub paper: Vec<PaperVariables>,
    /// Contacts started since reset, at each frame.
    pub contacts: Vec<u64>,
    /// Contacts of the whole run (the last frame's count; 0 when empty).
    pub contact_count: u64,
    /// The caller's key/value metadata given at recording time.
    pub metadata: BTreeMap<String, String>,
}

impl RecordedRun {
    /// Number of recorded frames.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether no frame was recorded.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }
}

/// Reads the run recorded at `path` by [`Recorder`](crate::record::Recorder).
pub fn read_run(path: &Path) -> Result<RecordedRun> {
    let bytes = std::fs::read(path).map_err(|source| SimError::Io {
        path: path.to_path_buf(),
        source,
    })?;
    read_run_bytes(&bytes, &path.display().to_string())
}

/// [`read_run`] on the bytes of a file; `source` names it in errors.
pub fn read_run_bytes(bytes: &[u8], source: &str) -> Result<RecordedRun> {
    let err = |reason: String| SimError::Recording {
        path: source.into(),
        reason,
    };
    let raw = scan_records(bytes).map_err(err)?;
    assemble(raw).map_err(err)
}

/// What one pass over the file collects.
#[derive(Default)]
struct RawFile {
    /// id → (name, encoding).
    schemas: HashMap<u16, (String, String)>,
    /// id → (topic, schema id, message encoding).
    channels: HashMap<u16, (String, u16, String)>,
    /// channel id → (sequence, data) in file order.
    messages: HashMap<u16, Vec<(u32, Vec<u8>)>>,
    /// name → key/value pairs.
    metadata: HashMap<String, BTreeMap<String, String>>,
}

/// Smallest possible MCAP: magic, header, footer, magic.
const MIN_LEN: usize = 8 + 9 + 4 + 4 + 9 + 20 + 8;

/// Limit on one record's (or decompressed chunk's) length: the file's own
/// length, but at least 64 MiB since chunks compress. A corrupted length
/// then fails instead of asking for a huge allocation.
fn record_limit(len: usize) -> usize {
    len.max(64 << 20)
}

fn scan_records(bytes: &[u8]) -> std::result::Result<RawFile, String> {
    if !bytes.starts_with(mcap::MAGIC) {
        return Err("not an MCAP file: it does not start with the MCAP magic bytes".to_string());
    }
    if bytes.len() < MIN_LEN || !bytes.ends_with(mcap::MAGIC) {
        return Err(format!(
            "truncated MCAP file ({} bytes, no end magic): the recording was interrupted or \
             the file was cut short; record the run again",
            bytes.len()
        ));
    }
    let options = LinearReaderOptions::default()
        .with_prevalidate_chunk_crcs(true)
        .with_validate_data_section_crc(true)
        .with_validate_summary_section_crc(true)
        .with_check_finishes_after_end_magic(true)
        .with_record_length_limit(record_limit(bytes.len()));
    let mut reader = LinearReader::new_with_options(options);
    let mut rest = bytes;
    let mut raw = RawFile::default();
    let mut past_data_end = false;
    let corrupt = |e: mcap::McapError| format!("corrupt MCAP file: {e}");
    while let Some(event) = reader.next_event() {
        match event.map_err(corrupt)? {
            LinearReadEvent::ReadRequest(need) => {
                let n = need.min(rest.len());
                reader.insert(n).copy_from_slice(&rest[..n]);
                reader.notify_read(n);
                rest = &rest[n..];
            }
            LinearReadEvent::Record { data, opcode } => {
                // The summary section repeats schemas and channels: the data
                // section is the record of the run.
                if past_data_end {
                    continue;
                }
                match mcap::parse_record(opcode, data).map_err(corrupt)? {
                    Record::Schema { header, .. } => {
                        raw.schemas
                            .insert(header.id, (header.name, header.encoding));
                    }
                    Record::Channel(c) => {
                        raw.channels
                            .insert(c.id, (c.topic, c.schema_id, c.message_encoding));
                    }
                    Record::Message { header, data } => {
                        raw.messages
                            .entry(header.channel_id)
                            .or_default()
                            .push((header.sequence, data.into_owned()));
                    }
                    Record::Metadata(m) => {
                        raw.metadata.insert(m.name, m.metadata);
                    }
                    Record::DataEnd(_) => past_data_end = true,
                    _ => {}
                }
            }
        }
    }
    Ok(raw)
}

impl RawFile {
    /// The messages of `topic`, checking its schema and encodings.
    fn topic(
        &self,
        topic: &str,
        schema_name: &str,
    ) -> std::result::Result<&[(u32, Vec<u8>)], String> {
        let mut found = self.channels.iter().filter(|(_, c)| c.0 == topic);
        let first = found.next();
        if found.next().is_some() {
            return Err(format!(
                "two channels are named {topic}: not a gmrnav sim2d recording"
            ));
        }
        let Some((&id, (_, schema_id, encoding))) = first else {
            return Err(format!(
                "missing channel {topic} ({schema_name}): not a gmrnav sim2d recording, or an \
                 incomplete one"
            ));
        };
        let schema = self.schemas.get(schema_id);
        let ok = encoding == "protobuf"
            && schema.is_some_and(|(name, enc)| name == schema_name && enc == "protobuf");
        if !ok {
            return Err(format!(
                "channel {topic} has schema {:?} / message encoding {encoding:?}; expected \
                 {schema_name} in protobuf",
                schema.map(|s| &s.0)
            ));
        }
        Ok(self.messages.get(&id).map(Vec::as_slice).unwrap_or(&[]))
    }

    fn meta(&self, name: &str) -> std::result::Result<&BTreeMap<String, String>, String> {
        self.metadata.get(name).ok_or_else(|| {
            format!("missing metadata record {name}: not a complete gmrnav recording")
        })
    }
}

fn meta_value<'a>(
    m: &'a BTreeMap<String, String>,
    record: &str,
    key: &str,
) -> std::result::Result<&'a str, String> {
    m.get(key)
        .map(String::as_str)
        .ok_or_else(|| format!("metadata {record} has no key {key}"))
}

fn meta_parse<T: std::str::FromStr>(
    m: &BTreeMap<String, String>,
    record: &str,
    key: &str,
) -> std::result::Result<T, String> {
    let v = meta_value(m, record, key)?;
    v.parse()
        .map_err(|_| format!("metadata {record}.{key} = {v:?} is not a valid number"))
}

fn decode<T: prost::Message + Default>(
    messages: &[(u32, Vec<u8>)],
    topic: &str,
) -> std::result::Result<Vec<T>, String> {
    messages
        .iter()
        .enumerate()
        .map(|(i, (seq, data))| {
            if *seq as usize != i {
                return Err(format!(
                    "message {i} on {topic} has sequence {seq}: messages are missing or out of order"
                ));
            }
            T::decode(data.as_slice()).map_err(|e| format!("message {i} on {topic} does not decode: {e}"))
        })
        .collect()
}

fn missing(i: usize, field: &str) -> String {
    format!(
        "frame {i} on {}: field {field} is missing",
        schema::TOPIC_STATE
    )
}

fn assemble(raw: RawFile) -> std::result::Result<RecordedRun, String> {
    let run_meta = raw.meta(schema::META_RUN)?;
    schema::HEADER
        .check_fields(
            run_meta.get("format").map(String::as_str),
            run_meta.get("version").and_then(|v| v.parse().ok()),
        )
        .map_err(|e| format!("metadata {}: {e}", schema::META_RUN))?;
    let map_name = meta_value(run_meta, schema::META_RUN, "map_name")?.to_string();
    let map: Map = serde_json::from_str(meta_value(run_meta, schema::META_RUN, "map_json")?)
        .map_err(|e| format!("metadata {}.map_json is not a map: {e}", schema::META_RUN))?;
    let metadata = raw.meta(schema::META_USER)?.clone();
    let summary = raw.meta(schema::META_SUMMARY)?;
    let frame_count: usize = meta_parse(summary, schema::META_SUMMARY, "frame_count")?;
    let scan_count: usize = meta_parse(summary, schema::META_SUMMARY, "scan_count")?;

    let states: Vec<FrameState> = decode(
        raw.topic(schema::TOPIC_STATE, schema::SCHEMA_FRAME_STATE)?,
        schema::TOPIC_STATE,
    )?;
    let fg_scans: Vec<FgLaserScan> = decode(
        raw.topic(schema::TOPIC_SCAN, "foxglove.LaserScan")?,
        schema::TOPIC_SCAN,
    )?;
    let papers: Vec<PaperVariablesMsg> = decode(
        raw.topic(schema::TOPIC_PAPER, schema::SCHEMA_PAPER)?,
        schema::TOPIC_PAPER,
    )?;
    let cmds: Vec<Twist2DStamped> = decode(
        raw.topic(schema::TOPIC_CMD_VEL, schema::SCHEMA_TWIST_STAMPED)?,
        schema::TOPIC_CMD_VEL,
    )?;
    let mut counts = vec![
        (schema::TOPIC_STATE, states.len()),
        (schema::TOPIC_PAPER, papers.len()),
        (schema::TOPIC_CMD_VEL, cmds.len()),
    ];
    for (topic, name) in [
        (schema::TOPIC_POSE, "foxglove.PoseInFrame"),
        (schema::TOPIC_ODOM, "foxglove.PoseInFrame"),
        (schema::TOPIC_TF, "foxglove.FrameTransform"),
    ] {
        counts.push((topic, raw.topic(topic, name)?.len()));
    }
    if let Some((topic, n)) = counts.iter().find(|(_, n)| *n != frame_count) {
        return Err(format!(
            "channel {topic} has {n} messages but the run has {frame_count} frames: the file is \
             damaged"
        ));
    }
    if fg_scans.len() != scan_count {
        return Err(format!(
            "channel {} has {} messages but the run has {scan_count} scans: the file is damaged",
            schema::TOPIC_SCAN,
            fg_scans.len()
        ));
    }
    let maps = raw.topic(schema::TOPIC_MAP, "foxglove.SceneUpdate")?;
    if maps.len() != 1 {
        return Err(format!(
            "channel {} has {} messages, expected 1",
            schema::TOPIC_MAP,
            maps.len()
        ));
    }

    let mut run = RecordedRun {
        map_name,
        goal: map.goal,
        map,
        t: Vec::with_capacity(frame_count),
        pose: Vec::with_capacity(frame_count),
        odom: Vec::with_capacity(frame_count),
        cmd: Vec::with_capacity(frame_count),
        closest_point: Vec::with_capacity(frame_count),
        scans: Vec::with_capacity(frame_count),
        paper: Vec::with_capacity(frame_count),
        contacts: Vec::with_capacity(frame_count),
        contact_count: 0,
        metadata,
    };
    for (i, (s, p)) in states.iter().zip(&papers).enumerate() {
        let pose = s.pose.ok_or_else(|| missing(i, "pose"))?;
        let odom_pose = s.odom_pose.ok_or_else(|| missing(i, "odom_pose"))?;
        let odom_twist = s.odom_twist.ok_or_else(|| missing(i, "odom_twist"))?;
        let cmd = s.cmd.ok_or_else(|| missing(i, "cmd"))?;
        let goal = s.goal.ok_or_else(|| missing(i, "goal"))?;
        let info = s.scan.ok_or_else(|| missing(i, "scan"))?;
        let fg = fg_scans.get(s.scan_index as usize).ok_or_else(|| {
            format!(
                "frame {i} refers to scan {} of {}",
                s.scan_index,
                fg_scans.len()
            )
        })?;
        if fg.ranges.len() != info.beam_count as usize
            || fg.start_angle != info.angle_min
            || fg.end_angle != info.angle_max
        {
            return Err(format!(
                "frame {i}: scan {} on {} does not match the frame's scan ({} beams, \
                 angles {}..{})",
                s.scan_index,
                schema::TOPIC_SCAN,
                info.beam_count,
                info.angle_min,
                info.angle_max
            ));
        }
        let d_ro = p
            .d_ro
            .ok_or_else(|| format!("frame {i} on /paper: d_ro is missing"))?;
        let d_rg = p
            .d_rg
            .ok_or_else(|| format!("frame {i} on /paper: d_rg is missing"))?;
        if i == 0 {
            run.goal = [goal.x, goal.y];
        }
        run.t.push(s.t);
        run.pose.push(Pose2 {
            x: pose.x,
            y: pose.y,
            theta: pose.theta,
        });
        run.odom.push(Odometry {
            pose: Pose2 {
                x: odom_pose.x,
                y: odom_pose.y,
                theta: odom_pose.theta,
            },
            twist: Twist {
                v: odom_twist.v,
                omega: odom_twist.omega,
            },
        });
        run.cmd.push(Twist {
            v: cmd.v,
            omega: cmd.omega,
        });
        run.closest_point.push(s.closest_point.map(|c| [c.x, c.y]));
        run.scans.push(LaserScan {
            stamp: info.stamp,
            angle_min: info.angle_min,
            angle_max: info.angle_max,
            angle_increment: info.angle_increment,
            range_min: info.range_min,
            range_max: info.range_max,
            ranges: fg.ranges.clone(),
        });
        run.paper.push(PaperVariables {
            t: p.t,
            x: p.x,
            y: p.y,
            theta: p.theta,
            has_obstacle: p.has_obstacle,
            d_ro: [d_ro.x, d_ro.y],
            d_rg: [d_rg.x, d_rg.y],
        });
        run.contacts.push(s.contact_count);
    }
    run.contact_count = run.contacts.last().copied().unwrap_or(0);
    Ok(run)
}
