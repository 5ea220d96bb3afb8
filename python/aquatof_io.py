"""Reads the float images of an aquatof dataset (README.md, "Reading the EXR files") into numpy.

    import sys; sys.path.insert(0, "SOURCE_TREE/python")
    import aquatof_io
    exr, raw = aquatof_io.read_frame("DIR", 0)   # raw is None unless rendered with --raw
    z = exr["depth"]                              # (424, 512) float32, reported Z in m, 0 invalid

OpenCV and Open3D read only colour-named EXR channels (R, G, B, A, Y); aquatof's have their own
names, so this reads them through OpenImageIO (Debian 12: python3-openimageio), which reads any
channel. Values come back bit for bit as written (32-bit float).
"""
import json
import os

import numpy as np
import OpenImageIO as oiio

# The channels of exr/NNNNNN.exr and raw/NNNNNN.exr, in the order aquatof writes them.
# depth_unfiltered (the decode before the device's filters) is written only when they are on.
EXR_CHANNELS = ("depth", "amplitude", "true_x", "true_y", "true_z", "invalid_reason",
                "depth_unfiltered")
RAW_CHANNELS = tuple(f"c{f}_{k}" for f in ("80", "16", "120") for k in range(3))
# invalid_reason codes (also in dataset.json, "invalid_reason_codes").
INVALID_REASONS = ("valid", "no_return", "low_amplitude", "inconsistent", "too_near",
                   "too_far", "saturated", "housing", "total_internal_reflection", "edge_filter")


def read_exr(path):
    """Every channel of an EXR file as a dict name -> float32 array (height, width).

    The order is the one aquatof wrote (its "aquatof_channel_order" attribute: EXR itself sorts
    channels by name), else alphabetical, as core/image_io.h's ReadExr. Raises OSError when the
    file cannot be read or that attribute does not list the file's channels."""
    image = oiio.ImageInput.open(str(path))
    if image is None:
        raise OSError(f"{path}: {oiio.geterror()}")
    try:
        spec = image.spec()
        pixels = image.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        if pixels is None:
            raise OSError(f"{path}: {image.geterror()}")
        names = list(spec.channelnames)
        order = spec.getattribute("aquatof_channel_order")
    finally:
        image.close()
    pixels = np.asarray(pixels, dtype=np.float32).reshape(spec.height, spec.width, spec.nchannels)
    if order is None:
        order = sorted(names)
    order = [order] if isinstance(order, str) else list(order)
    if sorted(order) != sorted(names):
        raise OSError(f"{path}: aquatof_channel_order does not list the same channels as the file")
    return {name: np.ascontiguousarray(pixels[:, :, names.index(name)]) for name in order}


def read_frame(dataset, index):
    """Frame `index` of a dataset directory: (exr, raw), each a dict as read_exr returns; raw is
    None when the dataset was rendered without --raw."""
    with open(os.path.join(dataset, "dataset.json")) as f:
        frame = json.load(f)["frames"][index]
    exr = read_exr(os.path.join(dataset, frame["exr"]))
    raw = read_exr(os.path.join(dataset, frame["raw"])) if "raw" in frame else None
    return exr, raw
