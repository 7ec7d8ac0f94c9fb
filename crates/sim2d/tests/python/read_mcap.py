"""Independent reader of a gmrnav sim2d recording.

Reads the MCAP file with the official Python `mcap` package and decodes its
protobuf messages with `mcap-protobuf-support`, from the schemas stored in
the file alone (no gmrnav code). Prints one JSON object on stdout: channels
with schema names, encodings and message counts, the metadata records, the
scans' +inf counts and every decoded /state and /paper message. Floats are
printed as repr() strings so the caller can compare them bit for bit.

Usage: python read_mcap.py FILE.mcap
Needs: pip install mcap mcap-protobuf-support
"""

import json
import math
import sys

try:
    from mcap.reader import make_reader
    from mcap_protobuf.decoder import DecoderFactory
except ImportError as exc:  # pragma: no cover - reported to the Rust test
    sys.stderr.write(
        f"missing Python module ({exc}); run: pip install mcap mcap-protobuf-support\n"
    )
    sys.exit(3)


def f(x):
    """A float as its repr (exact; 'inf' for +infinity)."""
    return repr(float(x))


def vec(msg, field):
    if not msg.HasField(field):
        return None
    v = getattr(msg, field)
    return [f(v.x), f(v.y)]


def main(path):
    out = {"channels": {}, "metadata": {}, "scan": {}, "state": [], "paper": []}
    with open(path, "rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        summary = reader.get_summary()
        counts = summary.statistics.channel_message_counts
        for cid, ch in summary.channels.items():
            schema = summary.schemas[ch.schema_id]
            out["channels"][ch.topic] = {
                "schema": schema.name,
                "schema_encoding": schema.encoding,
                "message_encoding": ch.message_encoding,
                "count": counts.get(cid, 0),
            }
        for record in reader.iter_metadata():
            out["metadata"][record.name] = dict(record.metadata)

        scans = {"messages": 0, "posinf": 0, "nan": 0, "beams": [], "start_angle": [],
                 "end_angle": [], "frame_id": None}
        entities = 0
        for _schema, channel, message, proto in reader.iter_decoded_messages():
            topic = channel.topic
            if topic == "/scan":
                scans["messages"] += 1
                scans["posinf"] += sum(1 for r in proto.ranges if r == math.inf)
                scans["nan"] += sum(1 for r in proto.ranges if math.isnan(r))
                scans["beams"].append(len(proto.ranges))
                scans["start_angle"].append(f(proto.start_angle))
                scans["end_angle"].append(f(proto.end_angle))
                scans["frame_id"] = proto.frame_id
            elif topic == "/state":
                out["state"].append({
                    "log_time": message.log_time,
                    "t": f(proto.t),
                    "pose": [f(proto.pose.x), f(proto.pose.y), f(proto.pose.theta)],
                    "odom_pose": [f(proto.odom_pose.x), f(proto.odom_pose.y),
                                  f(proto.odom_pose.theta)],
                    "odom_twist": [f(proto.odom_twist.v), f(proto.odom_twist.omega)],
                    "cmd": [f(proto.cmd.v), f(proto.cmd.omega)],
                    "closest_point": vec(proto, "closest_point"),
                    "goal": vec(proto, "goal"),
                    "contact_count": proto.contact_count,
                    "scan_index": proto.scan_index,
                    "scan_stamp": f(proto.scan.stamp),
                    "scan_angle_increment": f(proto.scan.angle_increment),
                    "scan_range_max": f(proto.scan.range_max),
                    "scan_beam_count": proto.scan.beam_count,
                })
            elif topic == "/paper":
                out["paper"].append({
                    "t": f(proto.t),
                    "x": f(proto.x),
                    "y": f(proto.y),
                    "theta": f(proto.theta),
                    "has_obstacle": proto.has_obstacle,
                    "d_ro": vec(proto, "d_ro"),
                    "d_rg": vec(proto, "d_rg"),
                })
            elif topic == "/map":
                entities += len(proto.entities)
        out["scan"] = scans
        out["map_entities"] = entities
    json.dump(out, sys.stdout)
    sys.stdout.write("\n")


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.stderr.write("usage: read_mcap.py FILE.mcap\n")
        sys.exit(2)
    main(sys.argv[1])
