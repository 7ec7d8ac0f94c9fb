//! Recording a run to MCAP, with schemas Foxglove draws for a 2D robot.
//!
//! A [`Recorder`] writes one [`Frame`] per control step. Log times are the
//! simulated time in nanoseconds. The channels (see the crate README):
//!
//! | topic | schema | what |
//! |---|---|---|
//! | `/pose` | `foxglove.PoseInFrame` | ground-truth pose, frame `world` |
//! | `/odom` | `foxglove.PoseInFrame` | odometry pose, frame `world` (= the odometry frame at reset) |
//! | `/tf` | `foxglove.FrameTransform` | ground truth `world` → `base_link` |
//! | `/scan` | `foxglove.LaserScan` | the scan, frame `base_link`, only when its stamp changes |
//! | `/cmd_vel` | `gmrnav.Twist2DStamped` | commanded (v, ω) |
//! | `/paper` | `gmrnav.PaperVariables` | t, x, y, θ, d_ro (+ flag), d_rg ([`PaperVariables`]) |
//! | `/state` | `gmrnav.FrameState` | every frame field exactly, for [`read_run`](crate::read::read_run) |
//! | `/map` | `foxglove.SceneUpdate` | walls and obstacles, once at the start |
//!
//! Metadata records: `gmrnav.run` (format, version, map name and JSON,
//! sensor offset), `gmrnav.user` (the caller's key/value pairs) and
//! `gmrnav.summary` (frame and scan counts, goal, final contact count),
//! the last written by [`Recorder::finish`].
//!
//! The file is written as `<name>.partial` beside the final path and renamed
//! by [`Recorder::finish`]: an interrupted run (the recorder dropped without
//! `finish`, or a panic) never leaves a file under the final name, and never
//! touches an earlier complete file of that name.

mod frame;
mod scene;
mod validate;

use validate::check_finite;
pub mod schema;

pub use frame::{Frame, PaperVariables};

use std::collections::BTreeMap;
use std::ffi::OsString;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use foxglove::schemas::{
    FrameTransform, LaserScan as FgLaserScan, Pose, PoseInFrame, Quaternion, SceneUpdate,
    Timestamp, Vector3,
};
use prost::Message as _;

use crate::error::{Result, SimError};
use crate::map::Map;
use crate::types::{LaserScan, Pose2, Twist};
use schema::{FrameState, PaperVariablesMsg, Pose2D, ScanInfo, Twist2D, Twist2DStamped, Vector2};

/// Options of a recording beyond the map.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RecordOptions {
    /// The caller's key/value pairs (seed, demonstrator, ...), written as the
    /// `gmrnav.user` metadata record and returned by `read_run`.
    pub metadata: BTreeMap<String, String>,
    /// Forward offset (m) of the scan origin from `base_link` (the sensor's
    /// mount offset), so Foxglove draws the scan where it was taken.
    pub sensor_offset: f64,
}

/// Writes a run to MCAP. See the [module docs](self) for the channels.
pub struct Recorder {
    writer: Option<mcap::Writer<BufWriter<File>>>,
    path: PathBuf,
    partial: PathBuf,
    channels: Channels,
    frames: u32,
    scans: u32,
    last_scan: Option<LaserScan>,
    last_t: f64,
    goal: Option<[f64; 2]>,
    contact_count: u64,
    sensor_offset: f64,
}

/// Channel ids.
struct Channels {
    pose: u16,
    odom: u16,
    tf: u16,
    scan: u16,
    cmd: u16,
    paper: u16,
    state: u16,
}

/// Simulated seconds → nanoseconds (the log time).
fn nanos(t: f64) -> u64 {
    // Callers validated 0 ≤ t ≤ validate::MAX_T, so this neither saturates nor wraps.
    (t * 1e9).round() as u64
}

fn stamp(t: f64) -> Option<Timestamp> {
    let ns = nanos(t);
    Some(Timestamp::new(
        (ns / 1_000_000_000) as u32,
        (ns % 1_000_000_000) as u32,
    ))
}

fn yaw(theta: f64) -> Quaternion {
    let (s, c) = (0.5 * theta).sin_cos();
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: s,
        w: c,
    }
}

fn pose_in_world(t: f64, p: Pose2) -> PoseInFrame {
    PoseInFrame {
        timestamp: stamp(t),
        frame_id: "world".to_string(),
        pose: Some(Pose {
            position: Some(Vector3 {
                x: p.x,
                y: p.y,
                z: 0.0,
            }),
            orientation: Some(yaw(p.theta)),
        }),
    }
}

fn pose2d(p: Pose2) -> Pose2D {
    Pose2D {
        x: p.x,
        y: p.y,
        theta: p.theta,
    }
}

fn twist2d(t: Twist) -> Twist2D {
    Twist2D {
        v: t.v,
        omega: t.omega,
    }
}

impl Recorder {
    /// Starts a recording of a run on `map` at `path` (written as
    /// `<path>.partial` until [`finish`](Self::finish)).
    pub fn create(path: &Path, map: &Map) -> Result<Recorder> {
        Self::create_with(path, map, RecordOptions::default())
    }

    /// [`create`](Self::create) with the caller's metadata and sensor offset.
    pub fn create_with(path: &Path, map: &Map, options: RecordOptions) -> Result<Recorder> {
        let path_buf = path.to_path_buf();
        let Some(file_name) = path.file_name() else {
            return Err(SimError::Recording {
                path: path_buf,
                reason: "the path has no file name: give a file such as runs/demo_000.mcap"
                    .to_string(),
            });
        };
        if path.is_dir() {
            return Err(SimError::Recording {
                path: path_buf,
                reason: "is a directory: give a file path such as runs/demo_000.mcap".to_string(),
            });
        }
        check_finite("options.sensor_offset", &[options.sensor_offset])?;
        let mut partial_name = OsString::from(file_name);
        partial_name.push(".partial");
        let partial = path.with_file_name(partial_name);
        let file = File::create(&partial).map_err(|source| SimError::Io {
            path: partial.clone(),
            source,
        })?;
        Self::start(file, path, partial.clone(), map, options).inspect_err(|_| {
            // Nothing usable was written: leave no partial file behind.
            let _ = std::fs::remove_file(&partial);
        })
    }

    /// Writes the header, channels, metadata and map scene to the new file.
    fn start(
        file: File,
        path: &Path,
        partial: PathBuf,
        map: &Map,
        options: RecordOptions,
    ) -> Result<Recorder> {
        let path_buf = path.to_path_buf();
        let write_err = |e: mcap::McapError| SimError::Recording {
            path: partial.clone(),
            reason: format!("cannot write MCAP: {}", mcap_reason(&e)),
        };
        let opts = mcap::WriteOptions::new()
            .profile("")
            .library(format!("gmrnav sim2d {}", env!("CARGO_PKG_VERSION")))
            // Single-threaded zstd: worlds are stepped in parallel already.
            .compression_threads(0);
        let mut writer = opts.create(BufWriter::new(file)).map_err(write_err)?;

        let no_meta = BTreeMap::new();
        let fox = |w: &mut mcap::Writer<_>, topic: &str, s: (String, String, Vec<u8>)| {
            let id = w.add_schema(&s.0, &s.1, &s.2)?;
            w.add_channel(id, topic, "protobuf", &no_meta)
        };
        let own = schema::gmrnav_descriptor_set();
        let setup = |w: &mut mcap::Writer<_>| -> mcap::McapResult<(Channels, u16)> {
            let pose = fox(
                w,
                schema::TOPIC_POSE,
                schema::foxglove_schema::<PoseInFrame>(),
            )?;
            let odom = fox(
                w,
                schema::TOPIC_ODOM,
                schema::foxglove_schema::<PoseInFrame>(),
            )?;
            let tf = fox(
                w,
                schema::TOPIC_TF,
                schema::foxglove_schema::<FrameTransform>(),
            )?;
            let scan = fox(
                w,
                schema::TOPIC_SCAN,
                schema::foxglove_schema::<FgLaserScan>(),
            )?;
            let map_ch = fox(
                w,
                schema::TOPIC_MAP,
                schema::foxglove_schema::<SceneUpdate>(),
            )?;
            let mut ours = |topic: &str, name: &str| {
                let id = w.add_schema(name, "protobuf", &own)?;
                w.add_channel(id, topic, "protobuf", &no_meta)
            };
            let cmd = ours(schema::TOPIC_CMD_VEL, schema::SCHEMA_TWIST_STAMPED)?;
            let paper = ours(schema::TOPIC_PAPER, schema::SCHEMA_PAPER)?;
            let state = ours(schema::TOPIC_STATE, schema::SCHEMA_FRAME_STATE)?;
            Ok((
                Channels {
                    pose,
                    odom,
                    tf,
                    scan,
                    cmd,
                    paper,
                    state,
                },
                map_ch,
            ))
        };
        let (channels, map_channel) = setup(&mut writer).map_err(write_err)?;

        let map_json = serde_json::to_string(map).map_err(|e| SimError::Recording {
            path: path_buf.clone(),
            reason: format!("cannot serialise the map: {e}"),
        })?;
        let run = BTreeMap::from([
            ("format".to_string(), schema::FORMAT.to_string()),
            ("version".to_string(), schema::FORMAT_VERSION.to_string()),
            ("map_name".to_string(), map.name.clone()),
            ("map_json".to_string(), map_json),
            (
                "sensor_offset".to_string(),
                format!("{:?}", options.sensor_offset),
            ),
        ]);
        writer
            .write_metadata(&mcap::records::Metadata {
                name: schema::META_RUN.to_string(),
                metadata: run,
            })
            .and_then(|()| {
                writer.write_metadata(&mcap::records::Metadata {
                    name: schema::META_USER.to_string(),
                    metadata: options.metadata.clone(),
                })
            })
            .and_then(|()| {
                let scene = scene::map_scene(map).encode_to_vec();
                let header = mcap::records::MessageHeader {
                    channel_id: map_channel,
                    sequence: 0,
                    log_time: 0,
                    publish_time: 0,
                };
                writer.write_to_known_channel(&header, &scene)
            })
            .map_err(write_err)?;

        Ok(Recorder {
            writer: Some(writer),
            path: path.to_path_buf(),
            partial,
            channels,
            frames: 0,
            scans: 0,
            last_scan: None,
            last_t: 0.0,
            goal: None,
            contact_count: 0,
            sensor_offset: options.sensor_offset,
        })
    }

    /// The final path (exists only after [`finish`](Self::finish)).
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The temporary path written until [`finish`](Self::finish).
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// Writes one frame. The frame is validated first (finite values, time
    /// order, one goal, no NaN range); an invalid frame writes nothing.
    pub fn write(&mut self, frame: &Frame) -> Result<()> {
        self.validate(frame)?;
        let Some(writer) = self.writer.as_mut() else {
            return Err(SimError::Recording {
                path: self.partial.clone(),
                reason: "the recorder already failed; start a new recording".to_string(),
            });
        };
        let new_scan = self
            .last_scan
            .as_ref()
            .is_none_or(|s| s.stamp != frame.scan.stamp);
        let scan_index = if new_scan { self.scans } else { self.scans - 1 };
        let log_time = nanos(frame.t);
        let seq = self.frames;
        let c = &self.channels;
        let s = &frame.scan;
        let state = FrameState {
            t: frame.t,
            pose: Some(pose2d(frame.pose)),
            odom_pose: Some(pose2d(frame.odom.pose)),
            odom_twist: Some(twist2d(frame.odom.twist)),
            cmd: Some(twist2d(frame.cmd)),
            closest_point: frame.closest_point.map(|p| Vector2 { x: p[0], y: p[1] }),
            goal: Some(Vector2 {
                x: frame.goal[0],
                y: frame.goal[1],
            }),
            contact_count: frame.contact_count,
            scan_index,
            scan: Some(ScanInfo {
                stamp: s.stamp,
                angle_min: s.angle_min,
                angle_max: s.angle_max,
                angle_increment: s.angle_increment,
                range_min: s.range_min,
                range_max: s.range_max,
                beam_count: s.ranges.len() as u32,
            }),
        };
        let p = frame.pose;
        let tf = FrameTransform {
            timestamp: stamp(frame.t),
            parent_frame_id: "world".to_string(),
            child_frame_id: "base_link".to_string(),
            translation: Some(Vector3 {
                x: p.x,
                y: p.y,
                z: 0.0,
            }),
            rotation: Some(yaw(p.theta)),
        };
        let cmd = Twist2DStamped {
            t: frame.t,
            v: frame.cmd.v,
            omega: frame.cmd.omega,
        };
        let paper = PaperVariablesMsg::from(&frame.paper_variables());
        let mut messages: Vec<(u16, u32, u64, Vec<u8>)> = vec![
            (
                c.pose,
                seq,
                log_time,
                pose_in_world(frame.t, frame.pose).encode_to_vec(),
            ),
            (
                c.odom,
                seq,
                log_time,
                pose_in_world(frame.t, frame.odom.pose).encode_to_vec(),
            ),
            (c.tf, seq, log_time, tf.encode_to_vec()),
            (c.cmd, seq, log_time, cmd.encode_to_vec()),
            (c.paper, seq, log_time, paper.encode_to_vec()),
            (c.state, seq, log_time, state.encode_to_vec()),
        ];
        if new_scan {
            let scan = FgLaserScan {
                timestamp: stamp(s.stamp),
                frame_id: "base_link".to_string(),
                pose: Some(Pose {
                    position: Some(Vector3 {
                        x: self.sensor_offset,
                        y: 0.0,
                        z: 0.0,
                    }),
                    orientation: Some(yaw(0.0)),
                }),
                start_angle: s.angle_min,
                end_angle: s.angle_max,
                ranges: s.ranges.clone(),
                intensities: Vec::new(),
            };
            messages.push((c.scan, self.scans, nanos(s.stamp), scan.encode_to_vec()));
        }
        for (channel_id, sequence, publish_time, data) in messages {
            let header = mcap::records::MessageHeader {
                channel_id,
                sequence,
                log_time,
                publish_time,
            };
            if let Err(e) = writer.write_to_known_channel(&header, &data) {
                // A failed mcap writer cannot continue: stop and remove the
                // partial file now.
                let path = self.partial.clone();
                self.abandon();
                return Err(SimError::Recording {
                    path,
                    reason: format!(
                        "cannot write frame {seq}: {}; the partial file was removed",
                        mcap_reason(&e)
                    ),
                });
            }
        }
        if new_scan {
            self.scans += 1;
            self.last_scan = Some(frame.scan.clone());
        }
        self.frames += 1;
        self.last_t = frame.t;
        self.goal = Some(frame.goal);
        self.contact_count = frame.contact_count;
        Ok(())
    }

    /// Finalises the file (summary metadata, MCAP footer), flushes it to
    /// disk and renames `<path>.partial` to `path`. Returns `path`.
    pub fn finish(mut self) -> Result<PathBuf> {
        let partial = self.partial.clone();
        let Some(mut writer) = self.writer.take() else {
            return Err(SimError::Recording {
                path: partial,
                reason: "the recorder already failed; nothing was saved".to_string(),
            });
        };
        let fail = |reason: String| SimError::Recording {
            path: partial.clone(),
            reason,
        };
        let mut summary = BTreeMap::from([
            ("frame_count".to_string(), self.frames.to_string()),
            ("scan_count".to_string(), self.scans.to_string()),
            ("contact_count".to_string(), self.contact_count.to_string()),
            ("t_end".to_string(), format!("{:?}", self.last_t)),
        ]);
        if let Some(goal) = self.goal {
            summary.insert("goal_x".to_string(), format!("{:?}", goal[0]));
            summary.insert("goal_y".to_string(), format!("{:?}", goal[1]));
        }
        writer
            .write_metadata(&mcap::records::Metadata {
                name: schema::META_SUMMARY.to_string(),
                metadata: summary,
            })
            .and_then(|()| writer.finish().map(|_| ()))
            .map_err(|e| fail(format!("cannot finalise MCAP: {}", mcap_reason(&e))))?;
        let file = writer
            .into_inner()
            .into_inner()
            .map_err(|e| fail(format!("cannot flush: {}", e.error())))?;
        file.sync_all()
            .map_err(|e| fail(format!("cannot sync to disk: {e}")))?;
        drop(file);
        std::fs::rename(&self.partial, &self.path)
            .map_err(|e| fail(format!("cannot rename to {}: {e}", self.path.display())))?;
        // The rename is durable once the directory is synced; failing to
        // open a directory (some platforms) only weakens durability.
        if let Some(dir) = self.path.parent()
            && let Ok(d) = File::open(if dir.as_os_str().is_empty() {
                Path::new(".")
            } else {
                dir
            })
        {
            let _ = d.sync_all();
        }
        self.partial = PathBuf::new();
        Ok(self.path.clone())
    }

    /// Stops writing and removes the partial file.
    fn abandon(&mut self) {
        if let Some(writer) = self.writer.take() {
            // into_inner skips writing a summary we are about to delete.
            drop(writer.into_inner());
        }
        if !self.partial.as_os_str().is_empty() {
            let _ = std::fs::remove_file(&self.partial);
            self.partial = PathBuf::new();
        }
    }
}

impl Drop for Recorder {
    /// An unfinished recording (dropped without `finish`, or unwound by a
    /// panic) deletes its partial file; the final path is never touched.
    fn drop(&mut self) {
        self.abandon();
    }
}

/// An mcap error with its cause: mcap's own message for an I/O error
/// ("I/O error from writing, or reading a compression stream") does not say
/// which (e.g. "No space left on device").
fn mcap_reason(e: &mcap::McapError) -> String {
    match std::error::Error::source(e) {
        Some(cause) => format!("{e}: {cause}"),
        None => e.to_string(),
    }
}
