//! The channels of a recording, and gmrnav's own protobuf messages with the
//! `FileDescriptorSet` that describes them.
//!
//! Foxglove's schemas come from the `foxglove` crate. gmrnav's messages
//! (package `gmrnav`, file `gmrnav/sim2d.proto`) are prost structs whose
//! descriptor is built here by hand from one table per message, so that any
//! protobuf reader (Foxglove, Python's `mcap-protobuf-support`) decodes them
//! without generated code. The `.proto` equivalent is in the crate README.

use foxglove::Encode;
use prost::Message as _;

/// Topic of the ground-truth pose (`foxglove.PoseInFrame`, frame `world`).
pub const TOPIC_POSE: &str = "/pose";
/// Topic of the odometry pose (`foxglove.PoseInFrame`, frame `world`, which
/// is the odometry frame: they coincide at reset).
pub const TOPIC_ODOM: &str = "/odom";
/// Topic of the ground-truth transform `world` → `base_link` (`foxglove.FrameTransform`).
pub const TOPIC_TF: &str = "/tf";
/// Topic of the scans (`foxglove.LaserScan`, frame `base_link`), written when the stamp changes.
pub const TOPIC_SCAN: &str = "/scan";
/// Topic of the commanded velocity (`gmrnav.Twist2DStamped`).
pub const TOPIC_CMD_VEL: &str = "/cmd_vel";
/// Topic of the paper's variables (`gmrnav.PaperVariables`).
pub const TOPIC_PAPER: &str = "/paper";
/// Topic of the map drawn as a scene (`foxglove.SceneUpdate`), written once.
pub const TOPIC_MAP: &str = "/map";
/// Topic of the lossless per-frame record (`gmrnav.FrameState`) that
/// [`read_run`](crate::read::read_run) reads.
pub const TOPIC_STATE: &str = "/state";

/// Name of the metadata record written at the start (map, format version).
pub const META_RUN: &str = "gmrnav.run";
/// Name of the metadata record holding the caller's key/value pairs.
pub const META_USER: &str = "gmrnav.user";
/// Name of the metadata record written by `finish` (counts, final state).
pub const META_SUMMARY: &str = "gmrnav.summary";
/// Value of the `format` key of [`META_RUN`].
pub const FORMAT: &str = "gmrnav-run";
/// Value of the `version` key of [`META_RUN`] (written as a decimal string,
/// as every MCAP metadata value is a string).
pub const FORMAT_VERSION: u32 = 1;

/// How the `format` and `version` of [`META_RUN`] are checked, with the
/// wording of every versioned gmrnav file.
pub(crate) const HEADER: base::file::Header<'static> = base::file::Header {
    format: FORMAT,
    version: FORMAT_VERSION,
    kind: "a gmrnav run recording",
    wrong_format_hint: "",
    version_hint: "; record it again with this build",
};

/// Schema name, encoding and data for a Foxglove message type.
pub(crate) fn foxglove_schema<T: Encode>() -> (String, String, Vec<u8>) {
    // Every foxglove::schemas type returns Some; None would be a crate bug.
    let schema = T::get_schema().unwrap_or_else(|| foxglove::Schema::new("", "", Vec::new()));
    (schema.name, schema.encoding, schema.data.into_owned())
}

/// A 2D vector (m).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Vector2 {
    /// x (m).
    #[prost(double, tag = "1")]
    pub x: f64,
    /// y (m).
    #[prost(double, tag = "2")]
    pub y: f64,
}

/// A planar pose: position (m) and heading (rad), kept exactly (no quaternion).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Pose2D {
    /// x (m).
    #[prost(double, tag = "1")]
    pub x: f64,
    /// y (m).
    #[prost(double, tag = "2")]
    pub y: f64,
    /// Heading (rad), as given (not wrapped).
    #[prost(double, tag = "3")]
    pub theta: f64,
}

/// A body twist: forward speed (m/s) and yaw rate (rad/s).
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Twist2D {
    /// Forward speed (m/s).
    #[prost(double, tag = "1")]
    pub v: f64,
    /// Yaw rate (rad/s).
    #[prost(double, tag = "2")]
    pub omega: f64,
}

/// `/cmd_vel`: the commanded (v, ω) at simulated time `t`.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct Twist2DStamped {
    /// Simulated time (s).
    #[prost(double, tag = "1")]
    pub t: f64,
    /// Commanded forward speed (m/s).
    #[prost(double, tag = "2")]
    pub v: f64,
    /// Commanded yaw rate (rad/s).
    #[prost(double, tag = "3")]
    pub omega: f64,
}

/// `/paper`: the variables of Zhang et al. 2016 at one frame. See
/// [`PaperVariables`](crate::record::PaperVariables) for their definitions.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct PaperVariablesMsg {
    /// Simulated time (s).
    #[prost(double, tag = "1")]
    pub t: f64,
    /// Odometry x (m).
    #[prost(double, tag = "2")]
    pub x: f64,
    /// Odometry y (m).
    #[prost(double, tag = "3")]
    pub y: f64,
    /// Odometry heading (rad).
    #[prost(double, tag = "4")]
    pub theta: f64,
    /// Whether the sensor saw anything within range.
    #[prost(bool, tag = "5")]
    pub has_obstacle: bool,
    /// Robot → closest seen point, world frame (m).
    #[prost(message, optional, tag = "6")]
    pub d_ro: Option<Vector2>,
    /// Robot → goal, world frame (m).
    #[prost(message, optional, tag = "7")]
    pub d_rg: Option<Vector2>,
}

/// The scan's metadata that `foxglove.LaserScan` cannot hold exactly.
#[derive(Clone, Copy, PartialEq, prost::Message)]
pub struct ScanInfo {
    /// Scan time (s).
    #[prost(double, tag = "1")]
    pub stamp: f64,
    /// First beam's angle (rad).
    #[prost(double, tag = "2")]
    pub angle_min: f64,
    /// Last beam's angle (rad).
    #[prost(double, tag = "3")]
    pub angle_max: f64,
    /// Angle between beams (rad).
    #[prost(double, tag = "4")]
    pub angle_increment: f64,
    /// Minimum valid range (m).
    #[prost(double, tag = "5")]
    pub range_min: f64,
    /// Maximum valid range (m).
    #[prost(double, tag = "6")]
    pub range_max: f64,
    /// Number of beams.
    #[prost(uint32, tag = "7")]
    pub beam_count: u32,
}

/// `/state`: everything of one recorded frame except the scan's ranges, exactly.
#[derive(Clone, PartialEq, prost::Message)]
pub struct FrameState {
    /// Simulated time (s).
    #[prost(double, tag = "1")]
    pub t: f64,
    /// Ground-truth pose.
    #[prost(message, optional, tag = "2")]
    pub pose: Option<Pose2D>,
    /// Odometry pose.
    #[prost(message, optional, tag = "3")]
    pub odom_pose: Option<Pose2D>,
    /// Odometry twist.
    #[prost(message, optional, tag = "4")]
    pub odom_twist: Option<Twist2D>,
    /// Commanded twist.
    #[prost(message, optional, tag = "5")]
    pub cmd: Option<Twist2D>,
    /// Closest point seen, world frame; absent when nothing is in range.
    #[prost(message, optional, tag = "6")]
    pub closest_point: Option<Vector2>,
    /// Goal (m).
    #[prost(message, optional, tag = "7")]
    pub goal: Option<Vector2>,
    /// Contacts started since reset.
    #[prost(uint64, tag = "8")]
    pub contact_count: u64,
    /// Index of the `/scan` message (0-based, in file order) holding this frame's scan.
    #[prost(uint32, tag = "9")]
    pub scan_index: u32,
    /// The scan's exact metadata.
    #[prost(message, optional, tag = "10")]
    pub scan: Option<ScanInfo>,
}

/// Schema names of gmrnav's messages.
pub const SCHEMA_TWIST_STAMPED: &str = "gmrnav.Twist2DStamped";
/// Schema name of [`PaperVariablesMsg`].
pub const SCHEMA_PAPER: &str = "gmrnav.PaperVariables";
/// Schema name of [`FrameState`].
pub const SCHEMA_FRAME_STATE: &str = "gmrnav.FrameState";

// ---- a minimal subset of google/protobuf/descriptor.proto, enough to
// ---- describe flat proto3 messages (tags from descriptor.proto).

#[derive(Clone, PartialEq, prost::Message)]
pub(crate) struct FileDescriptorSet {
    #[prost(message, repeated, tag = "1")]
    pub file: Vec<FileDescriptorProto>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub(crate) struct FileDescriptorProto {
    #[prost(string, tag = "1")]
    pub name: String,
    #[prost(string, tag = "2")]
    pub package: String,
    #[prost(message, repeated, tag = "4")]
    pub message_type: Vec<DescriptorProto>,
    #[prost(string, tag = "12")]
    pub syntax: String,
}

#[derive(Clone, PartialEq, prost::Message)]
pub(crate) struct DescriptorProto {
    #[prost(string, tag = "1")]
    pub name: String,
    #[prost(message, repeated, tag = "2")]
    pub field: Vec<FieldDescriptorProto>,
}

#[derive(Clone, PartialEq, prost::Message)]
pub(crate) struct FieldDescriptorProto {
    #[prost(string, tag = "1")]
    pub name: String,
    #[prost(int32, tag = "3")]
    pub number: i32,
    /// 1 = optional, 3 = repeated.
    #[prost(int32, tag = "4")]
    pub label: i32,
    /// 1 = double, 4 = uint64, 8 = bool, 11 = message, 13 = uint32.
    #[prost(int32, tag = "5")]
    pub r#type: i32,
    #[prost(string, tag = "6")]
    pub type_name: String,
    #[prost(string, tag = "10")]
    pub json_name: String,
}

/// A field's type in the descriptor table.
#[derive(Clone, Copy)]
enum Kind {
    Double,
    Bool,
    Uint32,
    Uint64,
    Msg(&'static str),
}

/// A field: name, number, type.
type Field = (&'static str, i32, Kind);

/// The messages of `gmrnav/sim2d.proto`: (name, [(field, number, kind)]).
/// Must match the prost structs above field for field; the Python reader
/// test decodes every field through this descriptor and checks the values.
const MESSAGES: &[(&str, &[Field])] = &[
    ("Vector2", &[("x", 1, Kind::Double), ("y", 2, Kind::Double)]),
    (
        "Pose2D",
        &[
            ("x", 1, Kind::Double),
            ("y", 2, Kind::Double),
            ("theta", 3, Kind::Double),
        ],
    ),
    (
        "Twist2D",
        &[("v", 1, Kind::Double), ("omega", 2, Kind::Double)],
    ),
    (
        "Twist2DStamped",
        &[
            ("t", 1, Kind::Double),
            ("v", 2, Kind::Double),
            ("omega", 3, Kind::Double),
        ],
    ),
    (
        "PaperVariables",
        &[
            ("t", 1, Kind::Double),
            ("x", 2, Kind::Double),
            ("y", 3, Kind::Double),
            ("theta", 4, Kind::Double),
            ("has_obstacle", 5, Kind::Bool),
            ("d_ro", 6, Kind::Msg("Vector2")),
            ("d_rg", 7, Kind::Msg("Vector2")),
        ],
    ),
    (
        "ScanInfo",
        &[
            ("stamp", 1, Kind::Double),
            ("angle_min", 2, Kind::Double),
            ("angle_max", 3, Kind::Double),
            ("angle_increment", 4, Kind::Double),
            ("range_min", 5, Kind::Double),
            ("range_max", 6, Kind::Double),
            ("beam_count", 7, Kind::Uint32),
        ],
    ),
    (
        "FrameState",
        &[
            ("t", 1, Kind::Double),
            ("pose", 2, Kind::Msg("Pose2D")),
            ("odom_pose", 3, Kind::Msg("Pose2D")),
            ("odom_twist", 4, Kind::Msg("Twist2D")),
            ("cmd", 5, Kind::Msg("Twist2D")),
            ("closest_point", 6, Kind::Msg("Vector2")),
            ("goal", 7, Kind::Msg("Vector2")),
            ("contact_count", 8, Kind::Uint64),
            ("scan_index", 9, Kind::Uint32),
            ("scan", 10, Kind::Msg("ScanInfo")),
        ],
    ),
];

/// lowerCamelCase, as protoc fills `json_name`.
fn json_name(field: &str) -> String {
    let mut out = String::with_capacity(field.len());
    let mut upper = false;
    for c in field.chars() {
        if c == '_' {
            upper = true;
        } else if upper {
            out.extend(c.to_uppercase());
            upper = false;
        } else {
            out.push(c);
        }
    }
    out
}

/// The `FileDescriptorSet` of `gmrnav/sim2d.proto`, serialised: the schema
/// data of every gmrnav channel.
pub fn gmrnav_descriptor_set() -> Vec<u8> {
    let message_type = MESSAGES
        .iter()
        .map(|(name, fields)| DescriptorProto {
            name: (*name).to_string(),
            field: fields
                .iter()
                .map(|&(field, number, kind)| {
                    let (r#type, type_name) = match kind {
                        Kind::Double => (1, String::new()),
                        Kind::Uint64 => (4, String::new()),
                        Kind::Bool => (8, String::new()),
                        Kind::Uint32 => (13, String::new()),
                        Kind::Msg(m) => (11, format!(".gmrnav.{m}")),
                    };
                    FieldDescriptorProto {
                        name: field.to_string(),
                        number,
                        label: 1,
                        r#type,
                        type_name,
                        json_name: json_name(field),
                    }
                })
                .collect(),
        })
        .collect();
    FileDescriptorSet {
        file: vec![FileDescriptorProto {
            name: "gmrnav/sim2d.proto".to_string(),
            package: "gmrnav".to_string(),
            message_type,
            syntax: "proto3".to_string(),
        }],
    }
    .encode_to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Our descriptor subset reads Foxglove's own descriptor: the tags are right.
    #[test]
    fn descriptor_subset_reads_foxglove_laserscan() {
        let (name, encoding, data) = foxglove_schema::<foxglove::schemas::LaserScan>();
        assert_eq!(name, "foxglove.LaserScan");
        assert_eq!(encoding, "protobuf");
        let set = FileDescriptorSet::decode(data.as_slice()).unwrap();
        let file = set
            .file
            .iter()
            .find(|f| f.name == "foxglove/LaserScan.proto")
            .unwrap();
        assert_eq!(file.package, "foxglove");
        assert_eq!(file.syntax, "proto3");
        let msg = &file.message_type[0];
        assert_eq!(msg.name, "LaserScan");
        let ranges = msg.field.iter().find(|f| f.name == "ranges").unwrap();
        assert_eq!((ranges.number, ranges.label, ranges.r#type), (6, 3, 1));
        let pose = msg.field.iter().find(|f| f.name == "pose").unwrap();
        assert_eq!(
            (pose.r#type, pose.type_name.as_str()),
            (11, ".foxglove.Pose")
        );
        assert_eq!(ranges.json_name, "ranges");
    }

    #[test]
    fn own_descriptor_lists_every_message_once() {
        let set = FileDescriptorSet::decode(gmrnav_descriptor_set().as_slice()).unwrap();
        let names: Vec<_> = set.file[0]
            .message_type
            .iter()
            .map(|m| m.name.as_str())
            .collect();
        for schema in [SCHEMA_TWIST_STAMPED, SCHEMA_PAPER, SCHEMA_FRAME_STATE] {
            let short = schema.strip_prefix("gmrnav.").unwrap();
            assert_eq!(names.iter().filter(|n| **n == short).count(), 1);
        }
        assert_eq!(json_name("has_obstacle"), "hasObstacle");
    }
}
