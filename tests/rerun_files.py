"""Reading rerun recordings back in tests: rerun's own reader and its own verifier."""

import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr

NS = 1e9  # rerun stores durations in nanoseconds


def verify(path):
    """`rerun rrd verify`: the viewer's own loader reads and interprets every chunk."""
    cli = Path(sys.executable).with_name("rerun")
    assert cli.exists(), f"rerun CLI (installed by rerun-sdk) missing at {cli}"
    done = subprocess.run([str(cli), "rrd", "verify", str(path)], capture_output=True, timeout=120)
    assert done.returncode == 0, done.stderr.decode()


def read_recording(path):
    """Entity path -> (times in s or None for static, record batch of all its rows)."""
    chunks = {}
    for chunk in rr.chunk.RrdReader(path).stream():
        chunks.setdefault(chunk.entity_path, []).append(chunk.to_record_batch())
    out = {}
    for entity, batches in chunks.items():
        table = pa.concat_tables(
            [pa.Table.from_batches([b]) for b in batches], promote_options="default"
        )
        if "t" in table.column_names:
            order = np.argsort(table.column("t").cast(pa.int64()).to_numpy(), kind="stable")
            table = table.take(order)
            times = table.column("t").cast(pa.int64()).to_numpy() / NS
        else:
            times = None
        out[entity] = (times, table)
    return out


def scalars(table):
    return np.array([v[0] for v in table.column("Scalars:scalars").to_pylist()])


def blueprint_views(path):
    """The views of the file's blueprint: (view class, space origin, display name) per view."""
    reader = rr.chunk.RrdReader(path)
    (store,) = reader.blueprints()
    views = []
    for chunk in reader.stream(store=store):
        batch = chunk.to_record_batch()
        if "ViewBlueprint:class_identifier" not in batch.schema.names:
            continue
        for name in ("class_identifier", "space_origin", "display_name"):
            assert len(batch.column(f"ViewBlueprint:{name}")) == 1
        views.append(
            tuple(
                batch.column(f"ViewBlueprint:{n}").to_pylist()[0][0]
                for n in ("class_identifier", "space_origin", "display_name")
            )
        )
    return views
