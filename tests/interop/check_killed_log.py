#!/usr/bin/env python3
"""The log a `pnf run` killed with SIGKILL leaves, read by Python's `mcap`
with default options only (no code shared with the Rust writer).

Checks that the file is a sequence of whole records from the start magic to
a footer and the end magic (walked here by hand), that the footer has no
summary (the run was killed), that `make_reader(f).iter_messages()` and
`NonSeekingReader(f).iter_messages()` both yield every message, that every
message decodes (protobuf via mcap-protobuf-support, JSON via json), and
that the count, overall and per topic, equals what `pnf inspect --json`
reported for the same file.

Usage: check_killed_log.py FILE.mcap INSPECT.json
Exit status: 0 if every check passed, 1 otherwise.
"""
import json
import struct
import sys

from mcap.reader import NonSeekingReader, make_reader
from mcap_protobuf.decoder import DecoderFactory

MAGIC = b"\x89MCAP0\r\n"
OP_FOOTER = 0x02
OP_CHUNK = 0x06


def walk_records(data):
    """Opcodes of the top-level records; fails unless the bytes are the
    magic, whole records, a footer and the magic, with nothing after."""
    if data[:8] != MAGIC:
        raise AssertionError("no start magic")
    at, opcodes = 8, []
    while True:
        if at + 9 > len(data):
            raise AssertionError(f"file ends inside a record header at {at}")
        opcode, length = struct.unpack_from("<BQ", data, at)
        end = at + 9 + length
        if end > len(data):
            raise AssertionError(f"record 0x{opcode:02x} at {at} (length {length}) runs past the end")
        opcodes.append(opcode)
        if opcode == OP_FOOTER:
            summary_start = struct.unpack_from("<Q", data, at + 9)[0]
            if data[end:] != MAGIC:
                raise AssertionError("footer not followed by exactly the end magic")
            return opcodes, summary_start
        at = end


def decode_all(reader):
    """Counts per topic; every message decoded."""
    factory, decoders, counts = DecoderFactory(), {}, {}
    for schema, channel, message in reader.iter_messages():
        if channel.message_encoding == "protobuf":
            if schema.id not in decoders:
                decoders[schema.id] = factory.decoder_for(channel.message_encoding, schema)
            if decoders[schema.id](message.data) is None:
                raise AssertionError(f"{channel.topic}: undecodable message")
        elif channel.message_encoding == "json":
            json.loads(message.data)
        else:
            raise AssertionError(f"unexpected encoding {channel.message_encoding}")
        counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def main(path, inspect_path):
    with open(path, "rb") as stream:
        data = stream.read()
    opcodes, summary_start = walk_records(data)
    if summary_start != 0:
        raise AssertionError("the footer points to a summary: this run was not killed")
    with open(path, "rb") as stream:
        seeking = decode_all(make_reader(stream))
    with open(path, "rb") as stream:
        linear = decode_all(NonSeekingReader(stream))
    with open(path, "rb") as stream:
        metadata = {m.name for m in make_reader(stream).iter_metadata()}
    with open(inspect_path) as stream:
        inspection = json.load(stream)
    total = sum(seeking.values())
    if total == 0:
        raise AssertionError("no messages")
    if seeking != linear:
        raise AssertionError(f"make_reader {seeking} != NonSeekingReader {linear}")
    expected = {c["topic"]: c["messages"] for c in inspection["channels"] if c["messages"]}
    if seeking != expected or total != inspection["messages"]:
        raise AssertionError(f"python {total} {seeking} != pnf inspect {inspection['messages']} {expected}")
    if inspection["truncated"] or inspection["summary"]:
        raise AssertionError("pnf inspect should see a footer and no summary")
    if "run" not in metadata or "outcome" in metadata:
        raise AssertionError(f"metadata records {sorted(metadata)}")
    print(f"ok   {path}: {total} messages decoded by make_reader and NonSeekingReader "
          f"(= pnf inspect), {opcodes.count(OP_CHUNK)} chunks, sim time up to "
          f"{inspection['end_time']:.3f} s, no summary")


if __name__ == "__main__":
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    try:
        main(sys.argv[1], sys.argv[2])
    except Exception as error:
        print(f"FAIL {sys.argv[1]}: {error}")
        sys.exit(1)
