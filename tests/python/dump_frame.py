"""Test helper of cli/PythonReader.*: reads frame FRAME of DATASET with python/aquatof_io.py and
writes what it read to OUT_DIR, for the C++ test to compare with core/image_io.h's ReadExr:
OUT_DIR/{exr,raw}/order.txt (the channel names in order, one a line) and NAME.f32 (the channel's
float32 values, row-major, native byte order). Checks on the way what README.md documents: the
channel names of each file, their shape (height, width of dataset.json) and dtype float32.

    /usr/bin/python3 tests/python/dump_frame.py SOURCE_TREE DATASET FRAME OUT_DIR
"""
import json
import os
import sys


def main():
    source, dataset, frame, out = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4]
    sys.path.insert(0, os.path.join(source, "python"))
    import aquatof_io
    import numpy as np

    with open(os.path.join(dataset, "dataset.json")) as f:
        sensor = json.load(f)["sensor"]
    shape = (sensor["height"], sensor["width"])
    exr, raw = aquatof_io.read_frame(dataset, frame)
    for kind, channels, documented in (("exr", exr, aquatof_io.EXR_CHANNELS),
                                       ("raw", raw, aquatof_io.RAW_CHANNELS)):
        if channels is None:
            sys.exit(f"{dataset}: frame {frame} has no {kind} file")
        # exr/'s last channel, depth_unfiltered, is written only with the device's filters on.
        allowed = (documented, documented[:-1]) if kind == "exr" else (documented,)
        if tuple(channels) not in allowed:
            sys.exit(f"{kind}: channels {tuple(channels)}, documented {documented}")
        os.makedirs(os.path.join(out, kind), exist_ok=True)
        with open(os.path.join(out, kind, "order.txt"), "w") as f:
            f.write("".join(name + "\n" for name in channels))
        for name, values in channels.items():
            if values.shape != shape or values.dtype != np.float32:
                sys.exit(f"{kind}/{name}: shape {values.shape} {values.dtype}, expected {shape}")
            values.tofile(os.path.join(out, kind, name + ".f32"))
    codes = np.unique(exr["invalid_reason"]).astype(int)
    if any(c < 0 or c >= len(aquatof_io.INVALID_REASONS) for c in codes):
        sys.exit(f"invalid_reason codes {codes} outside the documented list")


if __name__ == "__main__":
    main()
