#!/usr/bin/env python3
"""Independent reader check: every MCAP given is read with the reference Python `mcap` package
(summary, every message, metadata), and the contract topics and fields are present."""
import json
import sys

from mcap.reader import make_reader

REQUIRED = {"/particles", "/diagnostics", "/scene/geometry", "/checkpoint"}

for path in sys.argv[1:]:
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        assert summary is not None, f"{path}: no summary"
        topics = {ch.topic for ch in summary.channels.values()}
        missing = REQUIRED - topics
        assert not missing, f"{path}: missing topics {missing}"
        count = 0
        for schema, channel, message in reader.iter_messages():
            count += 1
            if channel.message_encoding == "json":
                record = json.loads(message.data)
                assert "time_s" in record, f"{path}: {channel.topic} lacks time_s"
        assert count == summary.statistics.message_count, f"{path}: {count} messages read"
        names = {m.name for m in reader.iter_metadata()}
        assert {"soilbin", "scene"} <= names, f"{path}: metadata {names}"
    print(f"{path}: {count} messages, {len(topics)} topics, read by the Python mcap package")
