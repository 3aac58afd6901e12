"""Reads an EXR with the independent OpenEXR package and prints its channels,
size, one pixel and its `skytables:` header attributes as JSON.
Usage: read_exr.py FILE X Y"""
import json
import sys

import OpenEXR

path, x, y = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
with OpenEXR.File(path) as f:
    header = f.header()
    win = header["dataWindow"]
    width = int(win[1][0] - win[0][0] + 1)
    height = int(win[1][1] - win[0][1] + 1)
    channels = f.channels()
    names = sorted(channels.keys())
    pixel = {}
    for name in names:
        pix = channels[name].pixels
        pixel[name] = float(pix[y][x]) if pix.ndim == 2 else float(pix[y][x][0])
    attributes = {}
    for key, value in header.items():
        if key.startswith("skytables:"):
            if hasattr(value, "tolist"):  # numpy scalars and arrays
                value = value.tolist()
            if isinstance(value, list) and len(value) == 1:
                value = value[0]
            attributes[key] = value if isinstance(value, (int, float, str)) else str(value)
print(json.dumps({"width": width, "height": height, "channels": names, "pixel": pixel,
                  "attributes": attributes}))
