#!/usr/bin/env python3
"""Independent live-view client for `pnf run --live`: plain `websockets`
speaking the Foxglove WebSocket protocol (subprotocol `foxglove.sdk.v1`),
protobuf decoded by `mcap-protobuf-support`, no code shared with the Rust
server.

For each scenario given it starts `PNF run SCENARIO --live --live-port 0
--rate RATE --log LOG --force` on 127.0.0.1, reads the port from the run's
stderr, connects, subscribes to every advertised channel, decodes every
message until the run closes the connection, then compares with the MCAP
file the same run wrote:

* every channel advertised is one of the file's channels, with the same
  schema name and encoding;
* every channel with messages in the file delivered at least one decodable
  message live;
* `/metrics` delivered live exactly the file's messages (same count, same
  log times): the run waits for the viewer's subscriptions before its first
  step, so nothing is missed;
* the latched scene topics reached the client (the static scene is sent
  at subscription, not only at t = 0).

Across all scenarios every one of the log's 14 channels must have been
decoded live at least once (pick scenarios with contacts and with
observations). Everything is bounded in time (TIMEOUT per scenario).

Usage: check_live.py PNF_BINARY OUT_DIR SCENARIO [SCENARIO ...]
Exit status 0 if every check passed, 1 otherwise.
"""
import asyncio
import base64
import json
import os
import re
import struct
import subprocess
import sys

import websockets
from mcap.reader import make_reader
from mcap.records import Schema
from mcap_protobuf.decoder import DecoderFactory

RATE = "25"
TIMEOUT = 120.0
ALL_CHANNELS = 14


def file_summary(path):
    """Per topic: (schema name, encoding, [log times]) from the MCAP file."""
    topics = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        summary = reader.get_summary()
        for channel in summary.channels.values():
            schema = summary.schemas.get(channel.schema_id)
            topics[channel.topic] = (schema.name if schema else "", channel.message_encoding, [])
        for _schema, channel, message in reader.iter_messages(log_time_order=False):
            topics[channel.topic][2].append(message.log_time)
    return topics


async def read_port(process):
    """The port from the run's `live view: ws://127.0.0.1:PORT` line."""
    while True:
        line = await process.stderr.readline()
        if not line:
            raise AssertionError("the run ended before announcing its live view")
        text = line.decode(errors="replace")
        sys.stderr.write("  run: " + text)
        match = re.search(r"ws://127\.0\.0\.1:(\d+)", text)
        if match:
            return int(match.group(1))


async def drain(stream):
    while await stream.readline():
        pass


async def watch(binary, scenario, log):
    process = await asyncio.create_subprocess_exec(
        binary, "run", scenario, "--live", "--live-port", "0", "--rate", RATE,
        "--log", log, "--force",
        stdout=subprocess.PIPE, stderr=subprocess.PIPE,
    )
    port = await read_port(process)
    stderr_task = asyncio.create_task(drain(process.stderr))
    channels = {}
    received = {}
    factory = DecoderFactory()
    decoders = {}
    async with websockets.connect(f"ws://127.0.0.1:{port}",
                                  subprotocols=["foxglove.sdk.v1"],
                                  max_size=None) as socket:
        if socket.subprotocol != "foxglove.sdk.v1":
            raise AssertionError(f"negotiated {socket.subprotocol!r}")
        subscription_of = {}
        try:
            async for frame in socket:
                if isinstance(frame, str):
                    message = json.loads(frame)
                    if message["op"] == "advertise":
                        new = []
                        for channel in message["channels"]:
                            channels[channel["id"]] = channel
                            sid = len(subscription_of) + 1
                            subscription_of[sid] = channel["id"]
                            new.append({"id": sid, "channelId": channel["id"]})
                        await socket.send(json.dumps({"op": "subscribe", "subscriptions": new}))
                    continue
                opcode = frame[0]
                if opcode != 1:  # 2 = time; others are not data
                    continue
                sid, log_time = struct.unpack_from("<IQ", frame, 1)
                payload = frame[13:]
                channel = channels[subscription_of[sid]]
                topic = channel["topic"]
                if channel["encoding"] == "protobuf":
                    key = channel["id"]
                    if key not in decoders:
                        schema = Schema(id=key, name=channel["schemaName"], encoding="protobuf",
                                        data=base64.b64decode(channel["schema"]))
                        decoders[key] = factory.decoder_for("protobuf", schema)
                    decoders[key](payload)
                elif channel["encoding"] == "json":
                    json.loads(payload)
                else:
                    raise AssertionError(f"{topic}: unexpected encoding {channel['encoding']}")
                received.setdefault(topic, []).append(log_time)
        except websockets.ConnectionClosed:
            pass
    code = await process.wait()
    await stderr_task
    if code != 0:
        raise AssertionError(f"the run exited {code}")
    return channels, received


def check(binary, scenario, log):
    channels, received = asyncio.run(asyncio.wait_for(watch(binary, scenario, log), TIMEOUT))
    in_file = file_summary(log)
    for channel in channels.values():
        topic = channel["topic"]
        if topic not in in_file:
            raise AssertionError(f"live channel {topic} is not in the log")
        name, encoding, _ = in_file[topic]
        if (channel["schemaName"], channel["encoding"]) != (name, encoding):
            raise AssertionError(f"{topic}: live {channel['schemaName']}/{channel['encoding']}"
                                 f" != log {name}/{encoding}")
    for topic, (_name, _encoding, times) in in_file.items():
        if times and not received.get(topic):
            raise AssertionError(f"{topic}: {len(times)} messages in the log, none live")
    live_metrics = received.get("/metrics", [])
    file_metrics = in_file["/metrics"][2]
    if live_metrics != file_metrics:
        raise AssertionError(f"/metrics: {len(live_metrics)} live messages, {len(file_metrics)}"
                             " in the log (or different log times)")
    if not received.get("/scene/static"):
        raise AssertionError("/scene/static never reached the viewer")
    counts = ", ".join(f"{topic} {len(times)}" for topic, times in sorted(received.items()))
    print(f"ok   {scenario}: {len(channels)} channels, live messages: {counts}")
    return set(received)


def main():
    if len(sys.argv) < 4:
        print(__doc__)
        return 2
    binary, out_dir, scenarios = sys.argv[1], sys.argv[2], sys.argv[3:]
    os.makedirs(out_dir, exist_ok=True)
    seen = set()
    failed = 0
    for scenario in scenarios:
        log = os.path.join(out_dir, os.path.basename(scenario).replace(".toml", "-live.mcap"))
        try:
            seen |= check(binary, scenario, log)
        except Exception as error:  # report every scenario, then fail
            failed += 1
            print(f"FAIL {scenario}: {type(error).__name__}: {error}")
    if not failed and len(seen) != ALL_CHANNELS:
        failed += 1
        print(f"FAIL only {len(seen)} of {ALL_CHANNELS} channels decoded live: {sorted(seen)}")
    print(f"{len(scenarios) - failed if failed <= len(scenarios) else 0} passed, {failed} failed")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
