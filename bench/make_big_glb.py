#!/usr/bin/env python3
"""A wavy 0.4 x 0.4 m surface of N x N vertices (2 (N-1)^2 triangles) as a binary glTF, for the
bounded-memory measurement of README "Reliability" (use it with `frame: camera`).

usage: /usr/bin/python3 bench/make_big_glb.py N OUT.glb   (N = 2237: 9 999 392 triangles)
"""
import json, struct, sys
import numpy as np
n = int(sys.argv[1])
u = np.linspace(-0.2, 0.2, n, dtype=np.float64)
x, y = np.meshgrid(u, u)
z = 0.01 * np.sin(40 * x) * np.cos(40 * y)
pos = np.stack([x, y, z], -1).reshape(-1, 3).astype(np.float32)
i = np.arange(n * n, dtype=np.uint32).reshape(n, n)
a, b, c, d = i[:-1, :-1], i[:-1, 1:], i[1:, :-1], i[1:, 1:]
idx = np.concatenate([np.stack([a, c, b], -1).reshape(-1, 3), np.stack([b, c, d], -1).reshape(-1, 3)]).astype(np.uint32).ravel()
bin_ = pos.tobytes() + idx.tobytes()
g = {"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
     "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
     "buffers": [{"byteLength": len(bin_)}],
     "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": pos.nbytes},
                     {"buffer": 0, "byteOffset": pos.nbytes, "byteLength": idx.nbytes}],
     "accessors": [{"bufferView": 0, "componentType": 5126, "count": int(pos.shape[0]), "type": "VEC3",
                    "min": pos.min(0).tolist(), "max": pos.max(0).tolist()},
                   {"bufferView": 1, "componentType": 5125, "count": int(idx.size), "type": "SCALAR"}]}
js = json.dumps(g).encode(); js += b" " * ((4 - len(js) % 4) % 4)
with open(sys.argv[2], "wb") as f:
    f.write(struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(js) + 8 + len(bin_)))
    f.write(struct.pack("<II", len(js), 0x4E4F534A)); f.write(js)
    f.write(struct.pack("<II", len(bin_), 0x004E4942)); f.write(bin_)
print(pos.shape[0], "vertices", idx.size // 3, "triangles")
