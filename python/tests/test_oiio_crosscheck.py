"""Every deep part of every third-party file reads through libdeep with the counts, channel
values, masks and flags that OpenImageIO's Python module reads from the same file.

Counts are compared for every pixel. Values are compared for every sample of files up to 40,000
samples and for every pixel of a fixed stride (about 4,000 pixels) of larger ones: OpenImageIO's
Python API hands out one value a call (the C++ cross-check, tests/oiio_crosscheck_test.cpp, does
every sample). Mask words are compared bit for bit, except that the quiet bit of a word that is a
signalling NaN is set on OpenImageIO's side: its deep_value returns a Python float, and the
float -> double conversion quietens signalling NaNs (libdeep keeps the bits)."""

import math

import numpy as np
import pytest

import libdeep
from conftest import deep_parts

OpenImageIO = pytest.importorskip("OpenImageIO")

PARTS = deep_parts()
MASK_NAMES = {"deepabuf.sp1": 0, "spmask.1": 0, "deepabuf.sp2": 1, "spmask.2": 1}
FLAG_NAMES = {"deepmeta.flags", "spmask.3", "spmask.flags"}


def oiio_deep(path, part):
    inp = OpenImageIO.ImageInput.open(str(path))
    assert inp, OpenImageIO.geterror()
    assert inp.seek_subimage(part, 0)
    spec = inp.spec()
    data = inp.read_native_deep_image(part, 0)
    inp.close()
    return spec, data


def float_bits(value):
    return int(np.array([value], np.float32).view(np.uint32)[0])


def quieten(word):
    """A float's bits with the quiet bit set when it is a signalling NaN."""
    exponent, mantissa = (word >> 23) & 0xFF, word & 0x7FFFFF
    return word | 0x400000 if exponent == 0xFF and mantissa and not word & 0x400000 else word


@pytest.mark.skipif(not PARTS, reason="no shared test data")
@pytest.mark.parametrize("path, part", PARTS, ids=[f"{p.name}:{i}" for p, i in PARTS])
def test_same_counts_values_and_masks_as_openimageio(path, part):
    image = libdeep.read(path, part)
    spec, data = oiio_deep(path, part)
    assert (spec.x, spec.y, spec.width, spec.height) == (
        image.data_window.x_min, image.data_window.y_min, image.width, image.height)
    assert data.pixels == image.pixel_count

    counts = image.counts.ravel()
    oiio_counts = np.array([data.samples(p) for p in range(data.pixels)], np.uint32)
    np.testing.assert_array_equal(oiio_counts, counts)

    names = [data.channelname(c) for c in range(data.channels)]
    expected = set(image.channel_names) | ({"Z"} if image.has_z else set())
    assert set(names) - {"ZBack"} - set(MASK_NAMES) - FLAG_NAMES == expected
    if image.has_masks:
        assert {n for n in names if n in MASK_NAMES} and {n for n in names if n in FLAG_NAMES}

    offsets = image.offsets
    stride = 1 if image.sample_count <= 40000 else max(1, data.pixels // 4000)
    compared = 0
    for p in range(0, data.pixels, stride):
        begin = int(offsets[p])
        for s in range(int(counts[p])):
            i = begin + s
            for c, name in enumerate(names):
                if name in MASK_NAMES:
                    word = int(image.masks[i]) >> (32 * MASK_NAMES[name]) & 0xFFFFFFFF
                    assert float_bits(data.deep_value(p, c, s)) == quieten(word), (p, s, name)
                elif name in FLAG_NAMES:
                    v = data.deep_value(p, c, s)
                    if math.isfinite(v) and 0 <= v <= 65535:
                        assert int(image.flags[i]) == math.floor(v), (p, s, name)
                elif name == "Z":
                    assert float_bits(data.deep_value(p, c, s)) == float_bits(image.z[i])
                elif name == "ZBack":
                    assert float_bits(data.deep_value(p, c, s)) == float_bits(image.zback[i])
                elif str(data.channeltype(c)) == "uint":
                    assert data.deep_value_uint(p, c, s) == int(image[name][i]), (p, s, name)
                else:
                    ours = image[name][i]
                    theirs = data.deep_value(p, c, s)
                    assert float_bits(theirs) == float_bits(ours) or (
                        math.isnan(theirs) and np.isnan(ours)), (p, s, name)
            compared += 1
    assert compared >= min(image.sample_count, 1)
