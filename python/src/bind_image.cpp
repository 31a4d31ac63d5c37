// DeepImage in Python: windows, channels, counts and offsets, and every per-sample column as a
// numpy array over the image's own memory; Pixel (one pixel's samples); mask <-> 8x8 grid.
//
// Lifetime rule: Python never resizes an image (no sample counts or channels can be changed on a
// DeepImage from Python; operations that change the shape return a new image), so a view stays
// valid, and its base holds the image, for as long as the view lives. Values may be written
// through the views of the columns (z, zback, masks, flags, channels); offsets are read-only.
#include "bindings.h"
#include "numpy_views.h"

#include <deep/deep_image.h>
#include <deep/mask.h>

#include <pybind11/stl.h>

#include <cstdint>
#include <cstring>
#include <sstream>

namespace pydeep {

namespace {

/// One pixel's samples: a small object over the image (views of its slice of every column).
struct Pixel {
    ImagePtr image;
    int x = 0, y = 0;
    std::size_t begin = 0;
    std::uint32_t count = 0;
};

py::ssize_t sampleCount(const ImagePtr& im) {
    return py::ssize_t(im->sampleCount());
}

py::array channelView(const ImagePtr& im, int c, std::size_t begin, std::size_t n) {
    const py::ssize_t len = py::ssize_t(n);
    if (im->channels()[std::size_t(c)].type == deep::ChannelType::Uint)
        return view(im, im->uintData(c) + begin, {len});
    return view(im, im->channelData(c) + begin, {len});
}

/// Address of a column's first value, for tests of zero copy.
std::uintptr_t columnAddress(const ImagePtr& im, const std::string& column) {
    if (column == "z") return std::uintptr_t(im->zFront());
    if (column == "zback") return std::uintptr_t(im->zBack());
    if (column == "masks") return std::uintptr_t(im->masks());
    if (column == "flags") return std::uintptr_t(im->flags());
    if (column == "offsets") return std::uintptr_t(im->offsets().data());
    const int c = requireChannel(*im, column);
    return im->channels()[std::size_t(c)].type == deep::ChannelType::Uint
               ? std::uintptr_t(im->uintData(c))
               : std::uintptr_t(im->channelData(c));
}

Pixel pixelAt(const ImagePtr& im, int x, int y) {
    if (!im->contains(x, y)) {
        const deep::Box2i& w = im->dataWindow();
        std::ostringstream s;
        s << "pixel (" << x << ", " << y << ") is outside the data window (" << w.min.x << ", "
          << w.min.y << ") - (" << w.max.x << ", " << w.max.y << ")";
        throw py::index_error(s.str());
    }
    const deep::SampleRange r = im->samples(x, y);
    return Pixel{im, x, y, r.begin, r.count};
}

/// The pixel's samples as a structured numpy array (a copy): z, zback, mask, flags, then one
/// field a channel (under "channel:<name>" for a channel named like one of the four).
py::array pixelRecords(const Pixel& p) {
    const deep::DeepImage& im = *p.image;
    py::list fields;
    fields.append(py::make_tuple("z", "<f4"));
    fields.append(py::make_tuple("zback", "<f4"));
    fields.append(py::make_tuple("mask", "<u8"));
    fields.append(py::make_tuple("flags", "<u4"));
    for (const deep::Channel& c : im.channels()) {
        // A channel named like a fixed field ("z", "mask", ...) keeps its values under
        // "channel:<name>".
        const bool taken =
            c.name == "z" || c.name == "zback" || c.name == "mask" || c.name == "flags";
        fields.append(py::make_tuple(taken ? "channel:" + c.name : c.name,
                                     c.type == deep::ChannelType::Uint ? "<u4" : "<f4"));
    }
    py::dtype dt = py::dtype::from_args(fields);
    py::array out(dt, std::vector<py::ssize_t>{py::ssize_t(p.count)});
    if (p.count == 0) return out;
    auto* base = static_cast<char*>(out.mutable_data());
    const std::size_t stride = std::size_t(dt.itemsize());
    for (std::uint32_t i = 0; i < p.count; ++i) {
        char* rec = base + i * stride;
        const std::size_t s = p.begin + i;
        std::memcpy(rec, im.zFront() + s, 4);
        std::memcpy(rec + 4, im.zBack() + s, 4);
        std::memcpy(rec + 8, im.masks() + s, 8);
        std::memcpy(rec + 16, im.flags() + s, 4);
        std::size_t at = 20;
        for (int c = 0; c < im.channelCount(); ++c, at += 4) {
            if (im.channels()[std::size_t(c)].type == deep::ChannelType::Uint)
                std::memcpy(rec + at, im.uintData(c) + s, 4);
            else
                std::memcpy(rec + at, im.channelData(c) + s, 4);
        }
    }
    return out;
}

std::string imageRepr(const deep::DeepImage& im) {
    std::ostringstream s;
    const deep::Box2i& w = im.dataWindow();
    s << "<libdeep.DeepImage " << im.width() << "x" << im.height() << " at (" << w.min.x << ", "
      << w.min.y << "), " << im.sampleCount() << " samples, channels";
    if (im.channels().empty()) s << " none";
    for (const deep::Channel& c : im.channels()) s << " " << c.name;
    s << (im.hasMasks() ? ", masks" : ", legacy") << ">";
    return s.str();
}

/// 8x8 bool grid of one mask: grid[sy, sx] = bit sy * 8 + sx (row 0 is the bottom row of
/// subpixels, docs/format.md), written at `out`.
void maskGrid(deep::Mask m, bool* out) {
    for (int bit = 0; bit < deep::kSubpixelCount; ++bit) out[bit] = (m >> bit) & 1u;
}

py::object maskToGrid(py::object masks) {
    if (py::isinstance<py::int_>(masks)) {
        py::array_t<bool> grid({8, 8});
        maskGrid(masks.cast<std::uint64_t>(), grid.mutable_data());
        return std::move(grid);
    }
    py::array a = py::array::ensure(masks);
    if (!a || a.dtype().kind() != 'u' || a.dtype().itemsize() != 8)
        argError("mask", "expected an int or a uint64 array (masks), got " +
                             py::repr(a ? py::object(a.dtype()) : masks).cast<std::string>());
    const py::array_t<std::uint64_t, py::array::c_style | py::array::forcecast> c(a);
    std::vector<py::ssize_t> shape(c.shape(), c.shape() + c.ndim());
    shape.push_back(8);
    shape.push_back(8);
    py::array_t<bool> grid(shape);
    bool* out = grid.mutable_data();
    for (py::ssize_t i = 0; i < c.size(); ++i) maskGrid(c.data()[i], out + 64 * i);
    return std::move(grid);
}

py::object gridToMask(py::object grids) {
    py::array a = py::array::ensure(grids);
    if (!a || a.ndim() < 2 || a.shape(a.ndim() - 1) != 8 || a.shape(a.ndim() - 2) != 8)
        argError("grid", "expected an array of shape (..., 8, 8)");
    if (a.dtype().kind() != 'b' && a.dtype().kind() != 'u' && a.dtype().kind() != 'i')
        argError("grid", "expected a bool (or integer 0/1) array");
    const py::array_t<bool, py::array::c_style | py::array::forcecast> c(a);
    const py::ssize_t n = c.size() / 64;
    std::vector<py::ssize_t> shape(c.shape(), c.shape() + c.ndim() - 2);
    py::array_t<std::uint64_t> out(shape);
    std::uint64_t* o = out.mutable_data();
    for (py::ssize_t i = 0; i < n; ++i) {
        deep::Mask m = 0;
        for (int bit = 0; bit < 64; ++bit)
            if (c.data()[64 * i + bit]) m |= deep::Mask(1) << bit;
        o[i] = m;
    }
    if (c.ndim() == 2) return py::int_(o[0]);
    return std::move(out);
}

} // namespace

void bindImage(py::module_& m) {
    py::class_<deep::DeepImage, ImagePtr> image(
        m, "DeepImage",
        "A deep image in structure-of-arrays form (C++ deep::DeepImage).\n\n"
        "Samples of a pixel are contiguous: the samples of the pixel at index p (row by row over "
        "the data window) are offsets[p]:offsets[p+1] of every per-sample column. Columns (z, "
        "zback, masks, flags, channel(name)) are numpy views of the image's memory, no copy; "
        "each keeps the image alive. An image never changes shape from Python (operations that "
        "change it return a new image), so views stay valid; values may be written through them.");
    image.def(py::init<>(), "An empty image (0 x 0, no channels).")
        .def(
            "copy", [](const deep::DeepImage& im) { return std::make_shared<deep::DeepImage>(im); },
            "A deep copy (new memory).")
        .def("__copy__",
             [](const deep::DeepImage& im) { return std::make_shared<deep::DeepImage>(im); })
        .def("__deepcopy__", [](const deep::DeepImage& im,
                                py::dict) { return std::make_shared<deep::DeepImage>(im); })
        .def_property_readonly("data_window", &deep::DeepImage::dataWindow)
        .def_property("display_window", &deep::DeepImage::displayWindow,
                      [](deep::DeepImage& im, py::object w) {
                          im.setDisplayWindow(toBox(w, "display_window"));
                      })
        .def_property_readonly("width", &deep::DeepImage::width)
        .def_property_readonly("height", &deep::DeepImage::height)
        .def_property_readonly("pixel_count", &deep::DeepImage::pixelCount)
        .def_property_readonly("sample_count",
                               py::overload_cast<>(&deep::DeepImage::sampleCount, py::const_),
                               "Samples in the whole image.")
        .def_property_readonly("channels", &deep::DeepImage::channels,
                               "The channels (not Z, ZBack, masks or flags: those are fixed "
                               "columns of every image).")
        .def_property_readonly("channel_names",
                               [](const deep::DeepImage& im) {
                                   std::vector<std::string> names;
                                   for (const deep::Channel& c : im.channels())
                                       names.push_back(c.name);
                                   return names;
                               })
        .def("__contains__", [](const deep::DeepImage& im,
                                const std::string& name) { return im.findChannel(name) >= 0; })
        .def(
            "channel",
            [](const ImagePtr& im, const std::string& name) {
                return channelView(im, requireChannel(*im, name), 0, im->sampleCount());
            },
            py::arg("name"),
            "The channel's values, one a sample: float32 for half and float channels (half "
            "values held exactly as floats), uint32 for uint channels. A view; KeyError for a "
            "channel the image lacks.")
        .def("__getitem__",
             [](const ImagePtr& im, const std::string& name) {
                 return channelView(im, requireChannel(*im, name), 0, im->sampleCount());
             })
        .def_property_readonly(
            "z", [](const ImagePtr& im) { return view(im, im->zFront(), {sampleCount(im)}); },
            "Front depth of every sample (float32 view).")
        .def_property_readonly(
            "zback", [](const ImagePtr& im) { return view(im, im->zBack(), {sampleCount(im)}); },
            "Back depth of every sample (float32 view; equal to z for point samples).")
        .def_property_readonly(
            "masks", [](const ImagePtr& im) { return view(im, im->masks(), {sampleCount(im)}); },
            "The 8x8 subpixel mask of every sample as uint64 bits (bit sy * 8 + sx, sy from the "
            "bottom; 0 = whole pixel, legacy). A view.")
        .def_property_readonly(
            "flags", [](const ImagePtr& im) { return view(im, im->flags(), {sampleCount(im)}); },
            "Flag bits of every sample (uint32 view): 0x01 hard surface, 0x02 matte, 0x04 "
            "additive, 0xFF00 partial-coverage count.")
        .def_property_readonly(
            "offsets",
            [](const ImagePtr& im) {
                return view(im, im->offsets().data(), {py::ssize_t(im->offsets().size())}, false);
            },
            "pixel_count + 1 prefix sums of the sample counts (uint64, a read-only view): the "
            "samples of pixel index p are offsets[p]:offsets[p+1].")
        .def_property_readonly(
            "counts",
            [](const deep::DeepImage& im) {
                py::array_t<std::uint32_t> out({py::ssize_t(im.height()), py::ssize_t(im.width())});
                const std::vector<std::uint32_t> c = im.sampleCounts();
                if (!c.empty()) std::memcpy(out.mutable_data(), c.data(), c.size() * 4);
                return out;
            },
            "Samples a pixel as a (height, width) uint32 array (a copy: counts are stored as "
            "offsets).")
        .def_property("has_z", &deep::DeepImage::hasZ, &deep::DeepImage::setHasZ,
                      "The image has a Z channel (written when true).")
        .def_property("has_zback", &deep::DeepImage::hasZBack, &deep::DeepImage::setHasZBack,
                      "ZBack is written (also when any sample has zback != z).")
        .def_property("has_masks", &deep::DeepImage::hasMasks, &deep::DeepImage::setHasMasks,
                      "Mask and flag channels are written (a legacy image has none).")
        .def_property(
            "depth_type", [](const deep::DeepImage& im) { return deep::toString(im.depthType()); },
            [](deep::DeepImage& im, const std::string& t) {
                if (t == "float")
                    im.setDepthType(deep::ChannelType::Float);
                else if (t == "half")
                    im.setDepthType(deep::ChannelType::Half);
                else
                    argError("depth_type", "expected 'float' or 'half', got '" + t + "'");
            },
            "Type Z and ZBack are written as: 'float' or 'half'.")
        .def_property(
            "state", [](const deep::DeepImage& im) { return deep::toString(im.state()); },
            [](deep::DeepImage& im, const std::string& s) {
                for (deep::DeepState st : {deep::DeepState::Messy, deep::DeepState::Sorted,
                                           deep::DeepState::NonOverlapping, deep::DeepState::Tidy})
                    if (s == deep::toString(st)) return im.setState(st);
                argError("state", "expected 'messy', 'sorted', 'non-overlapping' or 'tidy', got '" +
                                      s + "'");
            },
            "What the image claims about its sample order (deepImageState): 'messy', 'sorted', "
            "'non-overlapping' or 'tidy'. Writing measures and writes the true state.")
        .def_property_readonly(
            "compression",
            [](const deep::DeepImage& im) -> std::string {
                static const char* names[] = {"none",  "rle", "zips", "zip",  "piz",
                                              "pxr24", "b44", "b44a", "dwaa", "dwab"};
                const int c = int(im.header().compression());
                return c >= 0 && c < 10 ? names[c] : "unknown";
            },
            "The compression recorded in the header of the part it was read from.")
        .def_property_readonly("memory_bytes", &deep::DeepImage::memoryBytes,
                               "Heap bytes held by the sample data.")
        .def(
            "pixel_index",
            [](const deep::DeepImage& im, int x, int y) {
                if (!im.contains(x, y)) throw py::index_error("pixel outside the data window");
                return im.pixelIndex(x, y);
            },
            py::arg("x"), py::arg("y"), "Index of pixel (x, y) (absolute coordinates).")
        .def("pixel", &pixelAt, py::arg("x"), py::arg("y"),
             "The samples of pixel (x, y) (absolute coordinates in the data window): a Pixel "
             "whose columns are views. IndexError outside the data window.")
        .def("_address", &columnAddress, py::arg("column"),
             "Address of a column's first value ('z', 'zback', 'masks', 'flags', 'offsets' or a "
             "channel name): for tests of zero copy.")
        .def("__repr__", &imageRepr);

    py::class_<Pixel>(m, "Pixel",
                      "The samples of one pixel: columns as views of the image's memory "
                      "(len(pixel) samples each); records() gives a structured copy.")
        .def_readonly("x", &Pixel::x)
        .def_readonly("y", &Pixel::y)
        .def_readonly("begin", &Pixel::begin, "Index of the first sample in the image's columns.")
        .def("__len__", [](const Pixel& p) { return p.count; })
        .def_property_readonly("z",
                               [](const Pixel& p) {
                                   return view(p.image, p.image->zFront() + p.begin,
                                               {py::ssize_t(p.count)});
                               })
        .def_property_readonly("zback",
                               [](const Pixel& p) {
                                   return view(p.image, p.image->zBack() + p.begin,
                                               {py::ssize_t(p.count)});
                               })
        .def_property_readonly("masks",
                               [](const Pixel& p) {
                                   return view(p.image, p.image->masks() + p.begin,
                                               {py::ssize_t(p.count)});
                               })
        .def_property_readonly("flags",
                               [](const Pixel& p) {
                                   return view(p.image, p.image->flags() + p.begin,
                                               {py::ssize_t(p.count)});
                               })
        .def(
            "channel",
            [](const Pixel& p, const std::string& name) {
                return channelView(p.image, requireChannel(*p.image, name), p.begin, p.count);
            },
            py::arg("name"))
        .def("__getitem__",
             [](const Pixel& p, const std::string& name) {
                 return channelView(p.image, requireChannel(*p.image, name), p.begin, p.count);
             })
        .def("records", &pixelRecords,
             "The samples as a structured numpy array (a copy): fields z, zback, mask, flags and "
             "one a channel.")
        .def("__repr__", [](const Pixel& p) {
            return "<libdeep.Pixel (" + std::to_string(p.x) + ", " + std::to_string(p.y) + "), " +
                   std::to_string(p.count) + " samples>";
        });

    m.def("mask_to_grid", &maskToGrid, py::arg("mask"),
          "The 8x8 subpixel grid of a mask as bools: grid[sy, sx] is bit sy * 8 + sx, sx left to "
          "right and sy bottom to top (row 0 is the bottom row, docs/format.md; np.flipud(grid) "
          "shows it as on screen). An int gives one (8, 8) grid; a uint64 array of shape S gives "
          "shape S + (8, 8). Mask 0 (legacy: whole pixel) gives an all-False grid.");
    m.def("grid_to_mask", &gridToMask, py::arg("grid"),
          "The inverse of mask_to_grid: an (8, 8) grid gives an int, (..., 8, 8) a uint64 array.");
}

} // namespace pydeep
