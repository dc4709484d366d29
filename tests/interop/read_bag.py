"""Reads a rosbag2 MCAP recording the way ROS 2 tools do, with nothing of evoswarm: the MCAP
reader of the `mcap` package and the ROS 2 CDR decoder of `mcap-ros2-support`, which decodes
each message by the `ros2msg` schema stored with it. Every message must decode; prints one JSON
line with the counts by topic and a few decoded fields, which the Rust test checks.

usage: read_bag.py BAG_FOLDER
"""
import json
import pathlib
import sys

import yaml  # PyYAML, a dependency of neither; only to read metadata.yaml
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory


def main(folder):
    folder = pathlib.Path(folder)
    meta = yaml.safe_load((folder / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap", meta
    files = meta["relative_file_paths"]
    counts, types, decoded, last = {}, {}, 0, {}
    with open(folder / files[0], "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        header = reader.get_header()
        assert header.profile == "ros2", header
        for schema, channel, message, ros_msg in reader.iter_decoded_messages():
            assert schema.encoding == "ros2msg" and channel.message_encoding == "cdr"
            assert "offered_qos_profiles" in channel.metadata
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            types[channel.topic] = schema.name
            decoded += 1
            last[channel.topic] = ros_msg
    want = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert want == counts, f"metadata.yaml says {want}, the file holds {counts}"
    assert meta["message_count"] == decoded, (meta["message_count"], decoded)
    sample = {}
    for topic, m in last.items():
        if topic == "/clock":
            sample[topic] = {"sec": m.clock.sec, "nanosec": m.clock.nanosec}
        elif topic.endswith("/status"):
            sample[topic] = {"robot": m.robot, "cycle": m.cycle, "fitness": m.fitness,
                             "behaviour": m.behaviour, "adopted_from": m.adopted_from}
        elif topic.endswith("/perception"):
            sample[topic] = {"cycle": m.cycle, "ir": list(m.ir)}
        elif topic == "/arena/poses":
            sample[topic] = {"poses": len(m.poses)}
        elif topic == "/genome_offers":
            sample[topic] = {"robot": m.robot, "genes": len(m.behaviour_gene)}
        elif topic == "/diagnostics":
            sample[topic] = {kv.key: kv.value for kv in m.status[0].values}
    print(json.dumps({"decoded": decoded, "counts": counts, "types": types, "last": sample}))


if __name__ == "__main__":
    main(sys.argv[1])
