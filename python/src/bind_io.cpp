// Reading and writing deep EXR files: read, read_sample_counts, write, list_parts. File work
// runs with the GIL released.
#include "bindings.h"

#include <deep/error.h>
#include <deep/exr_io.h>

#include <Imath/half.h>
#include <pybind11/stl.h>

#include <cstring>

namespace pydeep {

namespace {

deep::ReadOptions readOptions(py::handle part, py::handle limits, int threads) {
    deep::ReadOptions o;
    if (py::isinstance<py::bool_>(part))
        argError("part", "expected a part index (int) or name (str)");
    if (py::isinstance<py::int_>(part)) {
        o.part = part.cast<int>();
        if (o.part < 0) argError("part", "a part index is >= 0");
    } else if (py::isinstance<py::str>(part)) {
        o.partName = part.cast<std::string>();
    } else if (!part.is_none()) {
        argError("part", "expected a part index (int) or name (str), got " +
                             py::repr(part).cast<std::string>());
    }
    o.limits = toOptions<deep::ReadLimits>(limits, "limits");
    o.threads = threads;
    return o;
}

/// `image` with its float channels stored as half (values rounded as the file will hold them);
/// depth, uint channels, masks and flags unchanged.
deep::DeepImage halfCopy(const deep::DeepImage& image) {
    std::vector<deep::Channel> channels = image.channels();
    for (deep::Channel& c : channels)
        if (c.type == deep::ChannelType::Float) c.type = deep::ChannelType::Half;
    deep::DeepImage out(image.dataWindow(), image.displayWindow(), channels);
    out.header() = image.header();
    out.setHasZ(image.hasZ());
    out.setHasZBack(image.hasZBack());
    out.setDepthType(image.depthType());
    out.setHasMasks(image.hasMasks());
    out.setState(image.state());
    out.setSampleCounts(image.sampleCounts());
    const std::size_t n = image.sampleCount();
    if (n == 0) return out;
    std::memcpy(out.zFront(), image.zFront(), n * 4);
    std::memcpy(out.zBack(), image.zBack(), n * 4);
    std::memcpy(out.masks(), image.masks(), n * 8);
    std::memcpy(out.flags(), image.flags(), n * 4);
    for (int c = 0; c < image.channelCount(); ++c) {
        if (channels[std::size_t(c)].type == deep::ChannelType::Uint) {
            std::memcpy(out.uintData(c), image.uintData(c), n * 4);
            continue;
        }
        const float* src = image.channelData(c);
        float* dst = out.channelData(c);
        for (std::size_t i = 0; i < n; ++i) dst[i] = float(Imath::half(src[i]));
    }
    return out;
}

} // namespace

void bindIo(py::module_& m) {
    m.def(
        "read",
        [](py::object path, py::object part, py::object limits, int threads) {
            const std::string p = pathArg(path);
            const deep::ReadOptions o = readOptions(part, limits, threads);
            py::gil_scoped_release release;
            return std::make_shared<deep::DeepImage>(deep::readDeepImage(p, o));
        },
        py::arg("path"), py::arg("part") = 0, py::kw_only(), py::arg("limits") = py::none(),
        py::arg("threads") = 0,
        "Reads one deep part of an OpenEXR file (scanline or tiled) as a DeepImage.\n\n"
        "part: index (int) or name (str, the part's `name` attribute). limits: a ReadLimits (or "
        "a dict of its fields) refusing hostile files before anything is allocated. threads: "
        "decoding threads, 0 = all cores. Raises Error naming the file on any failure (not an "
        "EXR, not deep, damaged, over a limit).");

    m.def(
        "read_sample_counts",
        [](py::object path, py::object part, py::object limits, int threads) {
            const std::string p = pathArg(path);
            const deep::ReadOptions o = readOptions(part, limits, threads);
            deep::DeepCounts c;
            {
                py::gil_scoped_release release;
                c = deep::readSampleCounts(p, o);
            }
            const int w = c.dataWindow.isEmpty() ? 0 : c.dataWindow.max.x - c.dataWindow.min.x + 1;
            const int h = c.dataWindow.isEmpty() ? 0 : c.dataWindow.max.y - c.dataWindow.min.y + 1;
            py::array_t<std::uint32_t> counts({py::ssize_t(h), py::ssize_t(w)});
            if (!c.counts.empty())
                std::memcpy(counts.mutable_data(), c.counts.data(), c.counts.size() * 4);
            return py::make_tuple(counts, c.dataWindow, c.displayWindow);
        },
        py::arg("path"), py::arg("part") = 0, py::kw_only(), py::arg("limits") = py::none(),
        py::arg("threads") = 0,
        "Only the sample counts of a part, cheaply (no sample data is decoded): (counts as a "
        "(height, width) uint32 array, data_window, display_window).");

    m.def(
        "write",
        [](py::object path, const ImagePtr& image, const std::string& compression,
           bool keepCompression, bool tiled, int tileWidth, int tileHeight, bool writeMasks,
           bool half, int threads) {
            const std::string p = pathArg(path);
            deep::WriteOptions o;
            try {
                o.compression = deep::parseCompression(compression);
            } catch (const deep::Error& e) {
                argError("compression", e.what());
            }
            o.keepCompression = keepCompression;
            o.tiled = tiled;
            if (tileWidth < 1 || tileHeight < 1) argError("tile_width", "tiles are at least 1x1");
            o.tileWidth = tileWidth;
            o.tileHeight = tileHeight;
            o.writeMasks = writeMasks;
            o.threads = threads;
            py::gil_scoped_release release;
            if (half)
                deep::writeDeepImage(p, halfCopy(*image), o);
            else
                deep::writeDeepImage(p, *image, o);
        },
        py::arg("path"), py::arg("image"), py::kw_only(), py::arg("compression") = "zips",
        py::arg("keep_compression") = false, py::arg("tiled") = false, py::arg("tile_width") = 64,
        py::arg("tile_height") = 64, py::arg("write_masks") = false, py::arg("half") = false,
        py::arg("threads") = 0,
        "Writes the image as a single-part deep OpenEXR file (overwriting `path`).\n\n"
        "compression: 'none', 'rle' or 'zips' (the compressions deep parts allow); "
        "keep_compression: reuse the one in the image's header. tiled: deep tiled (tile_width x "
        "tile_height) instead of deep scanline. write_masks: write mask and flag channels even "
        "for a legacy image. half: float channels written as half (depth, ids, masks and flags "
        "unchanged). The deepImageState written is the measured one. Raises Error naming the "
        "file.");

    m.def(
        "list_parts",
        [](py::object path) {
            const std::string p = pathArg(path);
            py::gil_scoped_release release;
            return deep::listParts(p);
        },
        py::arg("path"), "The parts of an OpenEXR file as PartInfo (index, name, type, deep).");
}

} // namespace pydeep
