"""A minimal reader of uncompressed 16-bit grey TIFF stacks (what `splashlab convert` writes), so
that the frames can be checked against a decoder that is not the library's."""

from __future__ import annotations

import struct
from pathlib import Path
from typing import List

import numpy as np

_TYPES = {3: ("H", 2), 4: ("I", 4), 16: ("Q", 8)}


def read_stack(path: Path) -> List[np.ndarray]:
    data = Path(path).read_bytes()
    order = {b"II": "<", b"MM": ">"}[data[:2]]
    magic = struct.unpack(order + "H", data[2:4])[0]
    big = magic == 43
    if big:
        offset = struct.unpack(order + "Q", data[8:16])[0]
    else:
        assert magic == 42, f"not a TIFF: {magic}"
        offset = struct.unpack(order + "I", data[4:8])[0]
    pages = []
    while offset:
        if big:
            (n,) = struct.unpack(order + "Q", data[offset : offset + 8])
            entry, start, size = 20, offset + 8, 8
        else:
            (n,) = struct.unpack(order + "H", data[offset : offset + 2])
            entry, start, size = 12, offset + 2, 4
        tags = {}
        for k in range(n):
            e = data[start + k * entry : start + (k + 1) * entry]
            tag, typ = struct.unpack(order + "HH", e[:4])
            count = struct.unpack(order + ("Q" if big else "I"), e[4 : 4 + size])[0]
            value = e[4 + size :]
            if typ not in _TYPES:
                continue
            fmt, width = _TYPES[typ]
            if count * width > size:
                ptr = struct.unpack(order + ("Q" if big else "I"), value)[0]
                raw = data[ptr : ptr + count * width]
            else:
                raw = value[: count * width]
            tags[tag] = list(struct.unpack(order + fmt * count, raw))
        width, height = tags[256][0], tags[257][0]
        assert tags[258][0] == 16, "expected 16 bits per sample"
        assert tags.get(259, [1])[0] == 1, "expected no compression"
        strips = b"".join(data[o : o + c] for o, c in zip(tags[273], tags[279]))
        pages.append(np.frombuffer(strips, dtype=order + "u2").reshape(height, width).astype(np.uint16))
        next_at = start + n * entry
        offset = struct.unpack(order + ("Q" if big else "I"), data[next_at : next_at + size])[0]
    return pages
