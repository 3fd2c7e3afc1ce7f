#!/usr/bin/env python3
"""Render what a viewer's 3-D panel holds after a seek, from a PNF log's
decoded messages alone (Python `mcap` + `mcap-protobuf-support`, no code
shared with the Rust writer), seen from the top (x-y plane).

The panel is rebuilt the way Foxglove and Lichtblick do after a seek: the
latest message of each `/scene/*` topic at or before the time, its
deletions first, then its entities by id. Cylinders and spheres are drawn
as discs, line primitives as lines, arrows as arrows, with the messages'
own colours and alpha.

Usage: render_scene.py LOG.mcap TIME_S OUT.png [TITLE]
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.patches import Circle, FancyArrow  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_protobuf.decoder import DecoderFactory  # noqa: E402


def panel_after_seek(path, time_ns):
    latest = {}
    factory = DecoderFactory()
    decoders = {}
    with open(path, "rb") as stream:
        reader = make_reader(stream)
        for schema, channel, message in reader.iter_messages():
            if not channel.topic.startswith("/scene/") or message.log_time > time_ns:
                continue
            if schema.id not in decoders:
                decoders[schema.id] = factory.decoder_for(channel.message_encoding, schema)
            previous = latest.get(channel.topic)
            if previous is None or previous[0] <= message.log_time:
                latest[channel.topic] = (message.log_time, decoders[schema.id](message.data))
    panel = {}
    for topic, (_, update) in sorted(latest.items(), key=lambda item: item[1][0]):
        for deletion in update.deletions:
            if deletion.type == 1:  # ALL
                panel = {k: v for k, v in panel.items() if k[0] != topic}
            else:
                panel.pop((topic, deletion.id), None)
        for entity in update.entities:
            panel[(topic, entity.id)] = entity
    return panel


def rgba(color):
    return (color.r, color.g, color.b, color.a)


def draw(panel, out, title):
    figure, axes = plt.subplots(figsize=(8, 8))
    # Filled shapes first (largest first), then lines, then arrows.
    fills = []
    for entity in panel.values():
        for shape in list(entity.cylinders) + list(entity.spheres):
            fills.append((shape.size.x / 2.0, shape.pose.position, rgba(shape.color)))
    for radius, position, color in sorted(fills, key=lambda f: -f[0]):
        axes.add_patch(Circle((position.x, position.y), radius, color=color, linewidth=0))
    for entity in panel.values():
        for line in entity.lines:
            xs = [p.x for p in line.points]
            ys = [p.y for p in line.points]
            if line.type == 1 and xs:  # LINE_LOOP
                xs.append(xs[0])
                ys.append(ys[0])
            axes.plot(xs, ys, color=rgba(line.color), linewidth=max(0.6, 4 * line.thickness))
        for text in entity.texts:
            axes.text(text.pose.position.x, text.pose.position.y, text.text,
                      color=rgba(text.color), fontsize=7, ha="center", va="bottom")
        for arrow in entity.arrows:
            q = arrow.pose.orientation
            # The +x axis rotated by q, projected on x-y.
            dx = 1 - 2 * (q.y * q.y + q.z * q.z)
            dy = 2 * (q.x * q.y + q.w * q.z)
            length = arrow.shaft_length + arrow.head_length
            axes.add_patch(
                FancyArrow(
                    arrow.pose.position.x,
                    arrow.pose.position.y,
                    dx * length,
                    dy * length,
                    width=arrow.shaft_diameter,
                    head_width=arrow.head_diameter,
                    head_length=arrow.head_length,
                    length_includes_head=True,
                    color=rgba(arrow.color),
                )
            )
    axes.set_aspect("equal")
    axes.autoscale_view()
    axes.set_xlabel("x")
    axes.set_ylabel("y")
    axes.set_title(title)
    figure.tight_layout()
    figure.savefig(out, dpi=110)


def main():
    path, seconds, out = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    title = sys.argv[4] if len(sys.argv) > 4 else f"{path} after a seek to t = {seconds} s"
    panel = panel_after_seek(path, int(seconds * 1e9))
    if not panel:
        sys.exit(f"{path}: no scene entity at t = {seconds} s")
    draw(panel, out, title)
    print(f"{out}: {len(panel)} entities")


if __name__ == "__main__":
    main()
