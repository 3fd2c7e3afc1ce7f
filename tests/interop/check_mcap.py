#!/usr/bin/env python3
"""Independent reader for PNF logs: Python's `mcap` + `mcap-protobuf-support`
(no code shared with the Rust writer). Decodes every message of every file
given, checks the channel list and schema names, and prints one result line
per file plus a closing `N passed, N failed` line.

Usage: check_mcap.py FILE.mcap [FILE.mcap ...]
Exit status: 0 if every file passed, 1 otherwise.
"""
import json
import sys

from mcap.reader import make_reader
from mcap_protobuf.decoder import DecoderFactory

EXPECTED_CHANNELS = {
    "/scene/static": "foxglove.SceneUpdate",
    "/scene/beliefs": "foxglove.SceneUpdate",
    "/scene/robot": "foxglove.SceneUpdate",
    "/scene/path": "foxglove.SceneUpdate",
    "/scene/contacts": "foxglove.SceneUpdate",
    "/scene/plan": "foxglove.SceneUpdate",
    "/scene/observations": "foxglove.SceneUpdate",
    "/tf": "foxglove.FrameTransforms",
    "/metrics": "pnf.StepMetrics",
    "/contacts": "pnf.ContactEvent",
    "/log": "foxglove.Log",
    "/observations/robot": "foxglove.PosesInFrame",
    "/observations/obstacles": "foxglove.PosesInFrame",
    "/truth/robot": "foxglove.PoseInFrame",
}
METRICS_KEYS = {"time", "phi", "gradient_norm", "collision_probability",
                "max_collision_probability", "threshold", "levels", "speed",
                "distance_to_target", "clearance"}


def check(path):
    factory = DecoderFactory()
    decoders = {}
    counts = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        channels = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        if channels != EXPECTED_CHANNELS:
            raise AssertionError(f"channels {channels} != expected {EXPECTED_CHANNELS}")
        metadata = {m.name: m.metadata for m in reader.iter_metadata()}
        for name in ("run", "outcome"):
            if name not in metadata:
                raise AssertionError(f"metadata record {name!r} missing")
        for key in ("scenario", "seed", "controller", "version"):
            if key not in metadata["run"]:
                raise AssertionError(f"run metadata lacks {key!r}")
        attachments = [a.name for a in reader.iter_attachments()]
        if not any(name.endswith(".toml") for name in attachments):
            raise AssertionError(f"no scenario attachment in {attachments}")
        last_time = -1
        for schema, channel, message in reader.iter_messages(log_time_order=False):
            if channel.message_encoding == "protobuf":
                if schema.id not in decoders:
                    decoders[schema.id] = factory.decoder_for(channel.message_encoding, schema)
                decoded = decoders[schema.id](message.data)
                if decoded is None:
                    raise AssertionError(f"{channel.topic}: undecodable message")
            elif channel.message_encoding == "json":
                decoded = json.loads(message.data)
                if channel.topic == "/metrics" and set(decoded) != METRICS_KEYS:
                    raise AssertionError(f"/metrics keys {sorted(decoded)}")
            else:
                raise AssertionError(f"unexpected encoding {channel.message_encoding}")
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
            last_time = max(last_time, message.log_time)
        if counts.get("/metrics", 0) == 0 or counts.get("/scene/static", 0) != 1 or counts.get("/scene/robot", 0) == 0:
            raise AssertionError(f"no metrics or scene messages: {counts}")
    total = sum(counts.values())
    return f"{total} messages decoded, sim time {last_time / 1e9:.3f} s, seed {metadata['run']['seed']}"


def main(paths):
    passed = failed = 0
    for path in paths:
        try:
            print(f"ok   {path}: {check(path)}")
            passed += 1
        except Exception as error:  # report every file, then fail
            print(f"FAIL {path}: {error}")
            failed += 1
    print(f"{passed} passed, {failed} failed")
    return 0 if failed == 0 and passed > 0 else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
