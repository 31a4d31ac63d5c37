"""Zero copy, measured: viewing every column of a 1 GB image (and slicing a pixel of each) does
not grow the resident set by more than a few MB."""

import gc
import os

import numpy as np

import libdeep

PAGE = os.sysconf("SC_PAGE_SIZE")


def resident_bytes():
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * PAGE


def test_views_of_a_1gb_image_cost_no_memory():
    n = 45_000_000  # z, zback, masks, flags and one float channel: 24 bytes a sample, 1.08 GB
    counts = np.full((100, 1000), 450, np.uint32)
    image = libdeep.DeepImage.from_arrays(counts, channels={"A": (np.zeros(n, np.float32))})
    assert image.sample_count == n and image.memory_bytes >= 1_000_000_000
    gc.collect()
    before = resident_bytes()
    views = [image.z, image.zback, image.masks, image.flags, image.offsets, image.channel("A")]
    pixels = [image.pixel(x, 0) for x in range(100)]
    views += [p.z for p in pixels] + [p.masks for p in pixels] + [p.channel("A") for p in pixels]
    total = sum(v.nbytes for v in views[:6])
    grown = resident_bytes() - before
    assert total > 1_000_000_000
    assert grown < 4 * 2**20, f"resident set grew by {grown / 2**20:.1f} MB"
    assert views[0].base is not None
