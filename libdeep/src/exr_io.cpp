// Deep OpenEXR files: the parts of a file, their counts, and whole images read and written as
// one block of rows of DeepRowReader and DeepRowWriter (deep_stream.h), which do the work.
#include "exr_core_reader.h"
#include "exr_plan.h"
#include "exr_prescan.h"
#include "op_support.h"

#include <deep/deep_state.h>
#include <deep/deep_stream.h>
#include <deep/error.h>
#include <deep/exr_io.h>

#include <Imath/half.h>
#include <OpenEXR/IexBaseExc.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompressionAttribute.h>
#include <OpenEXR/ImfDeepFrameBuffer.h>
#include <OpenEXR/ImfDeepImageStateAttribute.h>
#include <OpenEXR/ImfDeepScanLineOutputFile.h>
#include <OpenEXR/ImfDeepTiledOutputFile.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfPartType.h>
#include <OpenEXR/ImfThreading.h>
#include <OpenEXR/ImfTileDescriptionAttribute.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <mutex>
#include <thread>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace deep {

void requireRegularFile(const std::string& path) {
    // A folder, a pipe or a device is not a file OpenEXR can read (it seeks), and opening a pipe
    // would wait for a writer for ever.
    std::error_code ec;
    const std::filesystem::file_status st = std::filesystem::status(path, ec);
    if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
        throw Error(path + ": not a regular file (" +
                    (std::filesystem::is_directory(st) ? "a folder" : "a pipe, socket or device") +
                    ")");
}

using namespace detail;

const char* toString(Compression c) {
    switch (c) {
    case Compression::None:
        return "none";
    case Compression::Rle:
        return "rle";
    case Compression::Zips:
        return "zips";
    }
    return "?";
}

Compression parseCompression(const std::string& name) {
    if (name == "none") return Compression::None;
    if (name == "rle") return Compression::Rle;
    if (name == "zips") return Compression::Zips;
    throw Error("unknown deep compression '" + name + "' (deep files allow none, rle, zips)");
}

std::vector<PartInfo> listParts(const std::string& path) {
    try {
        useExrThreads(0);
        detail::prescanExrFile(path);
        Imf::MultiPartInputFile file(path.c_str());
        std::vector<PartInfo> parts;
        for (int i = 0; i < file.parts(); ++i) {
            const Imf::Header& h = file.header(i);
            PartInfo p;
            p.index = i;
            p.name = h.hasName() ? h.name() : std::string();
            p.type = h.hasType() ? h.type()
                                 : std::string(h.hasTileDescription() ? Imf::TILEDIMAGE
                                                                      : Imf::SCANLINEIMAGE);
            p.deep = Imf::isDeepData(p.type);
            parts.push_back(p);
        }
        return parts;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        throw Error(path + ": " + e.what());
    }
}

DeepCounts readSampleCounts(const std::string& path, const ReadOptions& options) {
    int partIndex = options.part;
    try {
        detail::prescanExrFile(path);
        Imf::MultiPartInputFile file(path.c_str(), 0);
        OpenPart part = selectPart(file, path, options);
        partIndex = part.index;
        const std::string label = partLabel(path, part.index);
        DeepCounts out;
        out.header = part.header;
        out.dataWindow = part.header.dataWindow();
        out.displayWindow = part.header.displayWindow();
        checkWindow(out.dataWindow, options.limits, label);
        detail::CoreDeepPart core(path, part.index, out.dataWindow, label);
        const Box2i& dw = out.dataWindow;
        out.counts.assign(std::size_t(std::int64_t(dw.max.x) - dw.min.x + 1) *
                              std::size_t(std::int64_t(dw.max.y) - dw.min.y + 1),
                          0);
        core.readCounts(out.counts.data(), resolveThreads(options.threads));
        return out;
    } catch (const Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw Error(partLabel(path, partIndex) + "out of memory");
    } catch (const std::exception& e) {
        throw Error(partLabel(path, partIndex) + e.what());
    }
}

DeepImage readDeepImage(const std::string& path, const ReadOptions& options) {
    DeepRowReader reader(path, options);
    DeepImage image;
    reader.readRows(reader.dataWindow().min.y, reader.dataWindow().max.y, image);
    if (const std::size_t bad = reader.repairedFlags())
        logWarning(partLabel(path, reader.partIndex()) + std::to_string(bad) +
                   " sample(s) had a flags value that is not "
                   "an integer in [0, 65535]; set to 0 (legacy volumetric)");
    return image;
}

void writeDeepImage(const std::string& path, const DeepImage& image, const WriteOptions& options) {
    DeepRowWriter writer(path, image.dataWindow(), image.displayWindow(), options);
    writer.writeRows(image);
    writer.finish();
}

const char* fileChannelRole(const DeepImage& image, const std::string& name) {
    const int i = image.findChannel(name);
    if (i >= 0) return toString(image.channels()[std::size_t(i)].role);
    if (name == "Z") return "depth";
    if (name == "ZBack") return "depth-back";
    if (name == kMaskNew1 || name == kMaskOld1) return "mask-low";
    if (name == kMaskNew2 || name == kMaskOld2) return "mask-high";
    return "flags";
}

} // namespace deep
