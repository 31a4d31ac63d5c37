"""read_flat / write_flat (deep/flat_io.h): a flat image round trips exactly, half keeps Z float,
what they read equals OpenImageIO's reading, and bad arguments and files are refused by name."""

import numpy as np
import pytest

import libdeep
from conftest import bits, shared_file

OpenImageIO = pytest.importorskip("OpenImageIO")


def flat_image():
    rng = np.random.default_rng(3)
    values = rng.uniform(-2, 2, (5, 7, 4)).astype(np.float32)
    values[0, 0, 0] = np.inf
    values[1, 1, 1] = 1e-40
    return libdeep.FlatImage.from_array(values, ["R", "G", "A", "Z"], data_window=(3, -2, 9, 2),
                                        display_window=(0, -4, 15, 7))


@pytest.mark.parametrize("compression", ["none", "zip", "zips", "piz", "rle"])
def test_round_trip_is_exact(tmp_path, compression):
    image = flat_image()
    libdeep.write_flat(tmp_path / "f.exr", image, compression=compression)
    back = libdeep.read_flat(tmp_path / "f.exr")
    assert back.data_window == image.data_window
    assert back.display_window == image.display_window
    assert sorted(back.channel_names) == sorted(image.channel_names)
    for name in image.channel_names:
        np.testing.assert_array_equal(bits(back[name]), bits(image[name]), err_msg=name)


def test_half_keeps_z_float(tmp_path):
    image = flat_image()
    libdeep.write_flat(tmp_path / "h.exr", image, half=True)
    spec = OpenImageIO.ImageInput.open(str(tmp_path / "h.exr")).spec()
    types = {spec.channelnames[c]: str(spec.channelformat(c)) for c in range(spec.nchannels)}
    assert types == {"R": "half", "G": "half", "A": "half", "Z": "float"}
    back = libdeep.read_flat(tmp_path / "h.exr")
    np.testing.assert_array_equal(back["R"], image["R"].astype(np.float16).astype(np.float32))
    np.testing.assert_array_equal(bits(back["Z"]), bits(image["Z"]))


def test_read_flat_equals_openimageio():
    path = shared_file("openexr-images/LowResLeftView_composited.exr")
    ours = libdeep.read_flat(path)
    buf = OpenImageIO.ImageBuf(str(path))
    spec = buf.spec()
    pixels = buf.get_pixels(OpenImageIO.FLOAT)
    assert ours.channel_names == list(spec.channelnames)
    assert tuple(ours.data_window) == (spec.x, spec.y, spec.x + spec.width - 1,
                                       spec.y + spec.height - 1)
    np.testing.assert_array_equal(bits(ours.to_array()), bits(pixels))


def test_flatten_written_by_write_flat_is_what_the_flatten_holds(tmp_path, balls):
    flat = libdeep.flatten(balls, filter="gaussian")
    libdeep.write_flat(tmp_path / "balls.exr", flat)
    back = libdeep.read_flat(tmp_path / "balls.exr")
    for name in flat.channel_names:
        np.testing.assert_array_equal(bits(back[name]), bits(flat[name]))


def test_refusals(tmp_path):
    with pytest.raises(ValueError, match="^compression:"):
        libdeep.write_flat(tmp_path / "x.exr", flat_image(), compression="zipped")
    with pytest.raises(libdeep.Error, match="LowResLeftView_Balls.exr"):
        libdeep.read_flat(shared_file("openexr-images/LowResLeftView_Balls.exr"))  # deep
    with pytest.raises(libdeep.Error, match="nothing.exr"):
        libdeep.read_flat(tmp_path / "nothing.exr")
    path = shared_file("openexr-images/LowResLeftView_composited.exr")
    with pytest.raises(libdeep.Error, match="composited"):
        libdeep.read_flat(path, limits={"max_pixels": 1000})
    with pytest.raises(libdeep.Error):
        libdeep.write_flat(tmp_path / "no" / "such" / "folder.exr", flat_image())
