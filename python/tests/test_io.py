"""read / write / list_parts / read_sample_counts: bit-exact round trips from numpy (NaN payloads
in masks included), parts by index and name, write options, read limits, path types."""

import pathlib

import numpy as np
import pytest

import libdeep
from conftest import bits, shared_file, small_image

# Mask words whose two 32-bit halves, as the float channels store them, are a quiet NaN with a
# payload, a signalling NaN, a denormal, -0, infinity: arithmetic or a float conversion on the
# way would change them.
HOSTILE_MASKS = np.array([
    0x7FC0_0001_7FA0_0001,  # quiet NaN / signalling NaN
    0xFFFF_FFFF_FFFF_FFFF,  # full mask: NaN with every payload bit
    0x0000_0001_0000_0001,  # denormals
    0x8000_0000_8000_0000,  # -0.0
    0x7F80_0000_FF80_0000,  # +inf / -inf
    0x7F80_0001_0040_0000,  # signalling NaN / denormal
    0x0F0F_0F0F_0F0F_0F0F,
    0,
], dtype=np.uint64)


def hostile_image():
    n = len(HOSTILE_MASKS)
    counts = np.array([[3, 0, 5]], dtype=np.uint32)
    z = np.linspace(1, 2, n).astype(np.float32)
    return libdeep.DeepImage.from_arrays(
        counts, z=z, zback=z + 0.25, masks=HOSTILE_MASKS,
        flags=np.array([1, 2, 3, 4, 0x101, 0xFF00, 0, 7], np.uint32),
        channels={"A": np.full(n, 0.75, np.float32),
                  "R": np.array([np.nan, -0.0, 1e-40, np.inf, 1, 2, 3, 4], np.float32),
                  "id": np.array([0, 1, 2**32 - 1, 5, 6, 7, 8, 9], np.uint32)},
        data_window=(-4, 7, -2, 7), display_window=(0, 0, 9, 9))


def assert_same_image(a, b):
    assert a.data_window == b.data_window
    assert a.display_window == b.display_window
    assert a.channel_names == b.channel_names
    assert [c.type for c in a.channels] == [c.type for c in b.channels]
    np.testing.assert_array_equal(a.counts, b.counts)
    np.testing.assert_array_equal(bits(a.z), bits(b.z))
    np.testing.assert_array_equal(bits(a.zback), bits(b.zback))
    np.testing.assert_array_equal(a.masks, b.masks)
    np.testing.assert_array_equal(a.flags, b.flags)
    for name in a.channel_names:
        if a[name].dtype == np.uint32:
            np.testing.assert_array_equal(a[name], b[name])
        else:
            np.testing.assert_array_equal(bits(a[name]), bits(b[name]))


@pytest.mark.parametrize("options", [
    dict(),
    dict(compression="none"),
    dict(compression="rle"),
    dict(tiled=True),
    dict(tiled=True, tile_width=2, tile_height=1, compression="none"),
    dict(tiled=True, tile_width=2, tile_height=2),
])
def test_numpy_write_read_is_bit_exact(tmp_path, options):
    image = hostile_image()
    path = tmp_path / "hostile.exr"
    libdeep.write(path, image, **options)
    back = libdeep.read(path)
    assert_same_image(image, back)
    assert back.has_masks and back.has_zback
    np.testing.assert_array_equal(back.masks, HOSTILE_MASKS)
    expected = {"compression": options.get("compression", "zips")}
    assert back.compression == expected["compression"]
    info = libdeep.list_parts(path)
    assert [p.type for p in info] == ["deeptile" if options.get("tiled") else "deepscanline"]


@pytest.mark.xfail(strict=True, raises=libdeep.Error,
                   reason="OpenEXRCore 3.1.5 cannot read back the ZIPS sample table of the last "
                          "2x1 tile of a 3x1 deep tiled image that OpenEXR's C++ writer wrote "
                          "(OpenImageIO reads it); seen only at this tile size")
def test_tiny_zips_edge_tile_round_trip(tmp_path):
    image = libdeep.DeepImage.from_arrays(np.ones((1, 3), np.uint32), z=[1.0, 2.0, 3.0])
    libdeep.write(tmp_path / "tiles.exr", image, tiled=True, tile_width=2, tile_height=1)
    np.testing.assert_array_equal(libdeep.read(tmp_path / "tiles.exr").z, image.z)


def test_real_file_round_trip(tmp_path):
    source = shared_file("opendcx/dcx_random.exr")
    image = libdeep.read(source)
    libdeep.write(tmp_path / "random.exr", image)
    assert_same_image(image, libdeep.read(tmp_path / "random.exr"))


def test_half_write_rounds_float_channels(tmp_path):
    image = hostile_image()
    libdeep.write(tmp_path / "half.exr", image, half=True)
    back = libdeep.read(tmp_path / "half.exr")
    types = {c.name: c.type for c in back.channels}
    assert types == {"A": "half", "R": "half", "id": "uint"}
    r = image["R"]
    np.testing.assert_array_equal(bits(back["R"][1:]), bits(r[1:].astype(np.float16)))
    assert np.isnan(back["R"][0])
    np.testing.assert_array_equal(back.masks, HOSTILE_MASKS)  # untouched
    np.testing.assert_array_equal(bits(back.z), bits(image.z))
    assert libdeep.read(tmp_path / "half.exr").channels[0].type == "half"
    assert image.channels[0].type == "float"  # the image itself is unchanged


def test_legacy_image_writes_masks_only_when_asked(tmp_path):
    image = libdeep.DeepImage.from_arrays(np.array([[1]]), z=[1.0],
                                          channels={"A": np.array([1.0], np.float32)})
    libdeep.write(tmp_path / "legacy.exr", image)
    assert not libdeep.read(tmp_path / "legacy.exr").has_masks
    libdeep.write(tmp_path / "masks.exr", image, write_masks=True)
    assert libdeep.read(tmp_path / "masks.exr").has_masks


def test_parts_by_index_and_name():
    path = shared_file("openexr-images/Stereo_Trunks.exr")
    parts = libdeep.list_parts(path)
    assert [(p.index, p.name, p.deep) for p in parts] == [(0, "rgba.left", True),
                                                          (1, "rgba.right", True)]
    right = libdeep.read(path, "rgba.right")
    assert right.width == libdeep.read(path, 1).width == 1883
    assert libdeep.read(path, part=0).width == 1920
    with pytest.raises(libdeep.Error, match="Stereo_Trunks.exr"):
        libdeep.read(path, "middle")
    with pytest.raises(libdeep.Error):
        libdeep.read(path, 2)
    with pytest.raises(ValueError, match="^part:"):
        libdeep.read(path, part=1.5)


def test_read_limits_refuse_before_allocating():
    path = shared_file("openexr-images/LowResLeftView_Balls.exr")
    with pytest.raises(libdeep.Error, match="LowResLeftView_Balls.exr"):
        libdeep.read(path, limits=libdeep.ReadLimits(max_total_samples=1000))
    with pytest.raises(libdeep.Error):
        libdeep.read(path, limits={"max_samples_per_pixel": 1})
    with pytest.raises(TypeError):
        libdeep.read(path, limits={"max_sample": 1})
    with pytest.raises(ValueError, match="^limits:"):
        libdeep.read(path, limits=5)
    assert libdeep.read(path, limits={"max_samples_per_pixel": 2}).sample_count == 162877


def test_read_sample_counts_matches_read():
    path = shared_file("oiio/testsuite_oiiotool-deep_src_deepalpha.exr")
    counts, data_window, display_window = libdeep.read_sample_counts(path)
    image = libdeep.read(path)
    np.testing.assert_array_equal(counts, image.counts)
    assert data_window == image.data_window and display_window == image.display_window


def test_paths_may_be_pathlib(tmp_path):
    image = small_image()
    libdeep.write(str(tmp_path / "a.exr"), image)
    assert libdeep.read(pathlib.Path(tmp_path) / "a.exr").sample_count == image.sample_count
    with pytest.raises(TypeError):
        libdeep.read(b"/tmp/a.exr")


def test_bad_write_options_name_the_argument(tmp_path):
    with pytest.raises(ValueError, match="^compression:"):
        libdeep.write(tmp_path / "x.exr", small_image(), compression="zip")
    with pytest.raises(ValueError, match="^tile_width:"):
        libdeep.write(tmp_path / "x.exr", small_image(), tiled=True, tile_width=0)


def test_missing_and_non_exr_files_raise_error(tmp_path):
    with pytest.raises(libdeep.Error, match="nothing.exr"):
        libdeep.read(tmp_path / "nothing.exr")
    (tmp_path / "text.exr").write_text("not an image")
    with pytest.raises(libdeep.Error, match="text.exr"):
        libdeep.read(tmp_path / "text.exr")
    with pytest.raises(libdeep.Error, match="is not a regular file|folder|directory"):
        libdeep.read(tmp_path)
    flat = shared_file("openexr-images/LowResLeftView_composited.exr")
    with pytest.raises(libdeep.Error, match="LowResLeftView_composited.exr"):
        libdeep.read(flat)
    assert issubclass(libdeep.Error, RuntimeError)
