"""DeepImage: zero-copy views, lifetimes, pixels, masks, from_arrays and its argument checks."""

import gc
import weakref

import numpy as np
import pytest

import libdeep
from conftest import shared_file, small_image


def address(array):
    return array.__array_interface__["data"][0]


def test_columns_are_views_of_the_image_memory(balls):
    for column in ("z", "zback", "masks", "flags"):
        view = getattr(balls, column)
        assert address(view) == balls._address(column), column
        assert address(getattr(balls, column)) == address(view)  # no copy on a second access
        assert len(view) == balls.sample_count
    for name in balls.channel_names:
        assert address(balls.channel(name)) == balls._address(name)
        assert address(balls[name]) == balls._address(name)
    assert address(balls.offsets) == balls._address("offsets")


def test_dtypes_and_shapes(balls):
    n = balls.sample_count
    assert balls.z.dtype == np.float32 and balls.z.shape == (n,)
    assert balls.zback.dtype == np.float32
    assert balls.masks.dtype == np.uint64
    assert balls.flags.dtype == np.uint32
    assert balls.offsets.dtype == np.uint64
    assert balls.offsets.shape == (balls.pixel_count + 1,)
    assert balls.counts.shape == (balls.height, balls.width)
    assert balls.counts.dtype == np.uint32
    assert balls.counts.sum() == n
    np.testing.assert_array_equal(np.diff(balls.offsets.astype(np.int64)), balls.counts.ravel())
    image = small_image()
    assert image.channel("id").dtype == np.uint32
    assert image.channel("R").dtype == np.float32


def test_writing_through_a_view_changes_the_image():
    image = small_image()
    image.z[0] = 42.0
    assert image.pixel(11, 20).z[0] == 42.0
    image.flags[:] = libdeep.FLAG_MATTE
    assert libdeep.stats(image).matte == image.sample_count
    image.channel("R")[:] = 0.25
    assert np.all(image["R"] == 0.25)


def test_offsets_are_read_only(balls):
    with pytest.raises(ValueError):
        balls.offsets[1] = 7
    counts = balls.counts
    before = int(counts[0, 0])
    counts[0, 0] = before + 99  # a copy: the image does not change
    assert balls.counts[0, 0] == before


def test_a_view_outlives_its_python_image():
    image = libdeep.read(shared_file("openexr-images/LowResLeftView_Balls.exr"))
    path_values = image.z.copy()
    z = image.z
    r = image.channel("R")
    pixel = image.pixel(500, 400)
    ref = weakref.ref(image)
    del image
    gc.collect()
    assert ref() is None  # the Python object is gone ...
    assert z.base is not None  # ... and the view holds the C++ image
    np.testing.assert_array_equal(z, path_values)  # memory still valid
    z[0] += 1.0  # still writable
    assert z[0] == path_values[0] + 1.0
    assert np.all(np.isfinite(r))
    assert len(pixel.z) == len(pixel) and pixel.z.base is not None


def test_views_keep_results_of_operations_alive(balls):
    z = libdeep.tidy(balls).z  # the tidy image exists only through the view
    gc.collect()
    junk = [np.ones(100000) for _ in range(20)]  # reuse freed memory if it were freed
    assert np.all(np.isfinite(z)) and z.min() > 0
    del junk


def test_empty_image_gives_empty_views():
    image = libdeep.DeepImage()
    assert image.sample_count == 0 and image.width == 0
    assert image.z.shape == (0,) and image.masks.shape == (0,)
    assert image.counts.shape == (0, 0)
    assert list(image.offsets) == [0]


def test_pixel_views_and_records():
    image = small_image()
    p = image.pixel(10, 21)  # row 1, column 0: 3 samples
    assert len(p) == 3 and p.x == 10 and p.y == 21 and p.begin == 3
    np.testing.assert_array_equal(p.z, [4, 5, 6])
    np.testing.assert_array_equal(p.zback, [4.5, 5.5, 6.5])
    np.testing.assert_array_equal(p.masks, np.array([2**64 - 1, 0xFFFF, 1 << 63], np.uint64))
    np.testing.assert_array_equal(p.flags, [3, 0x100, 1])
    np.testing.assert_array_equal(p["id"], [103, 104, 105])
    assert address(p.z) == image._address("z") + 4 * 3
    p.z[1] = -1.0  # a view of the image
    assert image.z[4] == -1.0
    rec = p.records()
    assert rec.dtype.names == ("z", "zback", "mask", "flags", "R", "A", "id")
    assert rec["mask"][0] == 2**64 - 1 and rec["mask"].dtype == np.uint64
    np.testing.assert_array_equal(rec["id"], [103, 104, 105])
    np.testing.assert_array_equal(rec["z"], [4, -1, 6])
    assert len(image.pixel(11, 21)) == 0
    assert image.pixel(11, 21).records().shape == (0,)


def test_records_of_a_channel_named_like_a_fixed_field():
    image = libdeep.DeepImage.from_arrays(np.array([[1]]), z=[2.0],
                                          channels={"z": np.array([7.0], np.float32)})
    rec = image.pixel(0, 0).records()
    assert rec.dtype.names == ("z", "zback", "mask", "flags", "channel:z")
    assert rec["z"][0] == 2.0 and rec["channel:z"][0] == 7.0


def test_pixel_outside_the_data_window():
    image = small_image()
    with pytest.raises(IndexError, match=r"pixel \(9, 20\) is outside the data window"):
        image.pixel(9, 20)
    with pytest.raises(IndexError):
        image.pixel(10, 22)


def test_missing_channel_is_a_key_error():
    with pytest.raises(KeyError, match="no channel 'G'.*R, A, id"):
        small_image().channel("G")


def test_mask_to_grid_follows_the_format_row_order():
    # Bit sy * 8 + sx, sy from the bottom: bit 0 lower-left, bit 7 lower-right, bit 56 upper-left.
    grid = libdeep.mask_to_grid(1)
    assert grid.shape == (8, 8) and grid.dtype == bool
    assert grid[0, 0] and grid.sum() == 1
    assert libdeep.mask_to_grid(1 << 7)[0, 7]
    assert libdeep.mask_to_grid(1 << 56)[7, 0]
    left = libdeep.mask_to_grid(0x0F0F0F0F0F0F0F0F)
    assert left[:, :4].all() and not left[:, 4:].any()
    bottom = libdeep.mask_to_grid(0x00000000FFFFFFFF)
    assert bottom[:4].all() and not bottom[4:].any()
    assert not libdeep.mask_to_grid(0).any()
    assert libdeep.mask_to_grid(2**64 - 1).all()
    masks = np.array([[1, 2], [1 << 63, 0]], dtype=np.uint64)
    grids = libdeep.mask_to_grid(masks)
    assert grids.shape == (2, 2, 8, 8)
    assert grids[1, 0, 7, 7] and grids[0, 1, 0, 1]
    for m in (0, 1, 0x8000000000000001, 0x0123456789ABCDEF, 2**64 - 1):
        assert libdeep.grid_to_mask(libdeep.mask_to_grid(m)) == m
    np.testing.assert_array_equal(libdeep.grid_to_mask(grids), masks)
    with pytest.raises(ValueError, match="mask"):
        libdeep.mask_to_grid(np.zeros(3, np.float64))
    with pytest.raises(ValueError, match="grid"):
        libdeep.grid_to_mask(np.zeros((8, 7), bool))


def test_from_arrays_round_trips_every_column():
    image = small_image()
    assert image.data_window == (10, 20, 12, 21)
    assert image.display_window == image.data_window
    assert image.sample_count == 7
    np.testing.assert_array_equal(image.counts, [[0, 1, 2], [3, 0, 1]])
    np.testing.assert_array_equal(image.z, np.arange(1, 8))
    np.testing.assert_array_equal(image.zback, np.arange(1, 8) + 0.5)
    np.testing.assert_array_equal(image["id"], np.arange(100, 107))
    assert image.masks[3] == 2**64 - 1 and image.flags[4] == 0x100
    assert image.has_masks and image.has_z and image.has_zback
    by_name = {c.name: c for c in image.channels}
    assert by_name["A"].role == "alpha" and by_name["A"].type == "float"
    assert by_name["R"].role == "color" and image.channels[by_name["R"].alpha].name == "A"
    assert by_name["id"].role == "id" and by_name["id"].type == "uint"


def test_from_arrays_types_and_defaults():
    counts = np.array([[1, 1]])
    image = libdeep.DeepImage.from_arrays(
        counts, z=[1.0, 2.0], channels={"A": np.array([0.5, 1 / 3], np.float16),
                                        "R": (np.array([0.1, 1 / 3], np.float32), "half")})
    assert [c.type for c in image.channels] == ["half", "half"]
    assert image["R"][1] == np.float32(np.float16(1 / 3))  # rounded as the file will hold it
    assert not image.has_masks and not image.has_zback
    np.testing.assert_array_equal(image.zback, image.z)
    assert image.data_window == (0, 0, 1, 0)
    flags_only = libdeep.DeepImage.from_arrays(np.array([[3]]), z=[1, 2, 3.0],
                                               flags=np.array([1, 2, 3], np.uint8))
    assert flags_only.has_masks
    np.testing.assert_array_equal(flags_only.masks, [0, 0, 0])
    np.testing.assert_array_equal(flags_only.flags, [1, 2, 3])
    no_z = libdeep.DeepImage.from_arrays(np.zeros((2, 2), np.int64))
    assert not no_z.has_z and no_z.sample_count == 0


@pytest.mark.parametrize("kwargs, argument", [
    (dict(counts=np.zeros(4, np.uint32)), "counts"),
    (dict(counts=np.zeros((2, 2), np.float32)), "counts"),
    (dict(counts=np.array([[1, -1]])), "counts"),
    (dict(counts=np.array([[2**33]])), "counts"),
    (dict(counts=np.ones((2, 2)), data_window=(0, 0, 2, 1)), "counts"),
    (dict(counts=np.ones((1, 2), np.uint32), z=np.zeros(3, np.float32)), "z"),
    (dict(counts=np.ones((1, 2), np.uint32), z=np.zeros((2, 1), np.float32)), "z"),
    (dict(counts=np.ones((1, 2), np.uint32), z=np.zeros(2, np.int32)), "z"),
    (dict(counts=np.ones((1, 2), np.uint32), z=np.zeros(2), zback=np.zeros(1)), "zback"),
    (dict(counts=np.ones((1, 2), np.uint32), masks=np.zeros(2, np.int64)), "masks"),
    (dict(counts=np.ones((1, 2), np.uint32), masks=np.zeros(2, np.float64)), "masks"),
    (dict(counts=np.ones((1, 2), np.uint32), flags=np.array([1, -2])), "flags"),
    (dict(counts=np.ones((1, 2), np.uint32), flags=np.zeros(2, np.float32)), "flags"),
    (dict(counts=np.ones((1, 2), np.uint32), channels={"R": np.zeros(3, np.float32)}),
     r"channels\['R'\]"),
    (dict(counts=np.ones((1, 2), np.uint32), channels={"R": np.zeros(2, np.int16)}),
     r"channels\['R'\]"),
    (dict(counts=np.ones((1, 2), np.uint32), channels={"Z": np.zeros(2, np.float32)}),
     r"channels\['Z'\]"),
    (dict(counts=np.ones((1, 2), np.uint32), channels={"id": (np.zeros(2), "uint")}),
     r"channels\['id'\]"),
    (dict(counts=np.ones((1, 2), np.uint32), channels={"R": (np.zeros(2), "double")}),
     r"channels\['R'\]"),
    (dict(counts=np.ones((1, 2), np.uint32), channels=[np.zeros(2)]), "channels"),
    (dict(counts=np.ones((1, 2), np.uint32), data_window=(0, 0, 1)), "data_window"),
    (dict(counts=np.ones((1, 2), np.uint32), state="neat"), "state"),
])
def test_from_arrays_rejects_bad_arguments_by_name(kwargs, argument):
    counts = kwargs.pop("counts")
    with pytest.raises(ValueError, match="^" + argument + ":"):
        libdeep.DeepImage.from_arrays(counts, **kwargs)


def test_from_arrays_copies_its_inputs():
    z = np.array([1.0, 2.0], np.float32)
    image = libdeep.DeepImage.from_arrays(np.array([[2]]), z=z)
    z[0] = 9.0
    assert image.z[0] == 1.0


def test_non_contiguous_inputs_are_accepted():
    z = np.arange(8, dtype=np.float32)[::2]
    image = libdeep.DeepImage.from_arrays(np.array([[4]]), z=z)
    np.testing.assert_array_equal(image.z, [0, 2, 4, 6])


def test_copy_is_deep():
    image = small_image()
    twin = image.copy()
    twin.z[:] = 0
    assert image.z[0] == 1.0
    assert twin._address("z") != image._address("z")


def test_box_behaves_like_a_tuple():
    box = libdeep.Box(1, 2, 3, 5)
    assert tuple(box) == (1, 2, 3, 5)
    assert box.width == 3 and box.height == 4 and not box.is_empty
    assert box == (1, 2, 3, 5) and box != (0, 0, 0, 0)
    x0, y0, x1, y1 = box
    assert (x0, y1) == (1, 5)
    assert repr(box) == "Box(1, 2, 3, 5)"


def test_display_window_can_be_set():
    image = small_image()
    image.display_window = (0, 0, 99, 49)
    assert image.display_window == libdeep.Box(0, 0, 99, 49)
    with pytest.raises(ValueError, match="display_window"):
        image.display_window = (1, 2)
