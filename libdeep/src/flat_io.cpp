// Flat EXR input and output through OpenEXR: part 0, every channel as float, OpenImageIO's
// channel order on input; float or half channels (Z stays float) on output.
#include <deep/flat_io.h>

#include <deep/error.h>
#include <deep/exr_io.h>

#include "checked_stream.h"
#include "exr_plan.h"
#include "flat_row_writer.h"
#include "op_support.h"

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfCompression.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfPartType.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <strings.h>

namespace deep {
namespace {

// OpenImageIO presents EXR channels sorted by layer (the name up to its last dot), then these
// names first in this order (case-insensitively), then by name; kept so that the planes come in
// the order they did when OpenImageIO read these files.
int specialIndex(const std::string& suffix) {
    static const char* const special[] = {"R",    "Red",  "G",  "Green", "B",     "Blue", "Y",
                                          "real", "imag", "A",  "Alpha", "AR",    "RA",   "AG",
                                          "GA",   "AB",   "BA", "Z",     "Depth", "Zback"};
    for (int i = 0; i < int(sizeof special / sizeof *special); ++i)
        if (::strcasecmp(suffix.c_str(), special[i]) == 0) return i;
    return 10000;
}

struct ChannelKey {
    std::string name, layer, suffix;
    int special;
    Imf::PixelType type;
};

std::vector<ChannelKey> channelsInOrder(const std::string& path, const Imf::ChannelList& list) {
    std::vector<ChannelKey> keys;
    for (auto it = list.begin(); it != list.end(); ++it) {
        const Imf::Channel& c = it.channel();
        if (c.xSampling != 1 || c.ySampling != 1)
            throw Error(path + ": channel " + it.name() + " is sub-sampled (" +
                        std::to_string(c.xSampling) + " x " + std::to_string(c.ySampling) +
                        "); sub-sampled channels are not supported");
        const std::string name = it.name();
        const std::size_t dot = name.rfind('.');
        ChannelKey k{name, dot == std::string::npos ? "" : name.substr(0, dot + 1),
                     dot == std::string::npos ? name : name.substr(dot + 1), 0, c.type};
        k.special = specialIndex(k.suffix);
        keys.push_back(std::move(k));
    }
    std::sort(keys.begin(), keys.end(), [](const ChannelKey& a, const ChannelKey& b) {
        if (a.layer != b.layer) return a.layer < b.layer;
        if (a.special != b.special) return a.special < b.special;
        return a.suffix < b.suffix;
    });
    return keys;
}

// A truncated or damaged EXR is refused before anything is read: OpenEXR's chunk table check
// catches missing chunks (which a reader may otherwise fill in, slowly and silently wrong), and a
// header may claim far more pixels than the file could hold compressed (no EXR codec packs more
// than ~1000:1; 4096:1 leaves room), refused before anything is allocated.
void checkExr(const std::string& path, const Imf::MultiPartInputFile& file) {
    if (file.parts() <= 0 || !file.partComplete(0))
        throw Error(path + ": the file is incomplete or damaged (missing chunks)");
    const Imf::Header& h = file.header(0);
    const Imath::Box2i& dw = h.dataWindow();
    const double w = double(dw.max.x) - dw.min.x + 1, hgt = double(dw.max.y) - dw.min.y + 1;
    double raw = 0;
    for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
        const Imf::Channel& c = it.channel();
        raw += (c.type == Imf::HALF ? 2.0 : 4.0) * w / std::max(1, c.xSampling) * hgt /
               std::max(1, c.ySampling);
    }
    const double size = double(std::filesystem::file_size(path));
    if (raw > 4096.0 * size + double(16 << 20))
        throw Error(path + ": the header claims " + std::to_string(std::uint64_t(raw)) +
                    " bytes of pixels, more than a file of " + std::to_string(std::uint64_t(size)) +
                    " bytes can hold (damaged?)");
}

FlatImage read(const std::string& path, const FlatReadOptions& options) {
    if (!std::filesystem::exists(path)) throw Error(path + ": no such file");
    requireRegularFile(path);
    if (!isExrFile(path)) throw Error(path + ": not an OpenEXR file");
    Imf::MultiPartInputFile file(path.c_str());
    checkExr(path, file);
    const Imf::Header& h = file.header(0);
    if (h.hasType() && Imf::isDeepData(h.type()))
        throw Error(path + ": is a deep image; a flat image is expected here");
    const std::vector<ChannelKey> keys = channelsInOrder(path, h.channels());
    if (keys.empty()) throw Error(path + ": not a 2D image with channels");
    std::vector<std::string> names;
    for (const ChannelKey& k : keys) names.push_back(k.name);
    const Imath::Box2i dw = h.dataWindow();
    FlatImage image = allocateFlatImage(path, dw, h.displayWindow(), names, options.limits);
    // Every channel straight into its plane: OpenEXR converts half and UINT to float.
    const std::size_t row = std::size_t(image.width()) * sizeof(float);
    Imf::FrameBuffer fb;
    for (std::size_t c = 0; c < keys.size(); ++c)
        fb.insert(keys[c].name,
                  Imf::Slice::Make(Imf::FLOAT, image.plane(int(c)), dw, sizeof(float), row));
    Imf::InputPart part(file, 0);
    part.setFrameBuffer(fb);
    part.readPixels(dw.min.y, dw.max.y);
    // As OpenImageIO converts unsigned integers to float: scaled so that 2^32 - 1 is 1 (in
    // float arithmetic, to give its values bit for bit).
    for (std::size_t c = 0; c < keys.size(); ++c) {
        if (keys[c].type != Imf::UINT) continue;
        float* plane = image.plane(int(c));
        for (std::size_t p = 0; p < image.pixelCount(); ++p) plane[p] *= 1.0f / 4294967295.0f;
    }
    return image;
}

Imf::Compression exrCompression(const std::string& path, FlatCompression c) {
    switch (c) {
    case FlatCompression::None:
        return Imf::NO_COMPRESSION;
    case FlatCompression::Rle:
        return Imf::RLE_COMPRESSION;
    case FlatCompression::Zips:
        return Imf::ZIPS_COMPRESSION;
    case FlatCompression::Zip:
        return Imf::ZIP_COMPRESSION;
    case FlatCompression::Piz:
        return Imf::PIZ_COMPRESSION;
    case FlatCompression::Pxr24:
        return Imf::PXR24_COMPRESSION;
    case FlatCompression::B44:
        return Imf::B44_COMPRESSION;
    case FlatCompression::B44a:
        return Imf::B44A_COMPRESSION;
    case FlatCompression::Dwaa:
        return Imf::DWAA_COMPRESSION;
    case FlatCompression::Dwab:
        return Imf::DWAB_COMPRESSION;
    }
    throw Error(path + ": unknown compression " + std::to_string(int(c)));
}

} // namespace

bool isExrFile(const std::string& path) {
    std::error_code ec;
    if (!std::filesystem::is_regular_file(path, ec)) return false; // never open a pipe
    std::ifstream f(path, std::ios::binary);
    unsigned char magic[4] = {0, 0, 0, 0};
    f.read(reinterpret_cast<char*>(magic), 4);
    return f && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01;
}

FlatImage allocateFlatImage(const std::string& path, const Box2i& dataWindow,
                            const Box2i& displayWindow, std::vector<std::string> channelNames,
                            const FlatReadLimits& limits) {
    const std::int64_t w = std::int64_t(dataWindow.max.x) - dataWindow.min.x + 1;
    const std::int64_t h = std::int64_t(dataWindow.max.y) - dataWindow.min.y + 1;
    const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h);
    const std::uint64_t channels = channelNames.size();
    if (pixels > limits.maxPixels || (channels && pixels > limits.maxValues / channels))
        throw Error(path + ": image too large (" + std::to_string(w) + " x " + std::to_string(h) +
                    " x " + std::to_string(channels) + ")");
    try {
        return FlatImage(dataWindow, displayWindow, std::move(channelNames));
    } catch (const std::bad_alloc&) {
        throw Error(path + ": not enough memory for a " + std::to_string(w) + " x " +
                    std::to_string(h) + " image of " + std::to_string(channels) + " channels");
    }
}

FlatImage readFlatImage(const std::string& path, const FlatReadOptions& options) {
    return detail::failuresAsError(path + ": ", "", [&] { return read(path, options); });
}

namespace detail {

struct FlatRowWriter::File {
    std::vector<std::string> names;
    std::vector<bool> half; // per channel
    // OpenEXR converts types on input only: half channels are converted here first.
    std::vector<std::vector<Imath::half>> halves;
    CheckedStream stream;
    std::unique_ptr<Imf::OutputFile> out;
    int nextRow, lastRow;

    File(const std::string& path, const Box2i& dataWindow, const Box2i& displayWindow,
         const std::vector<std::string>& channelNames, const FlatWriteOptions& options)
        : names(channelNames), half(channelNames.size()), halves(channelNames.size()), stream(path),
          nextRow(dataWindow.min.y), lastRow(dataWindow.max.y) {
        Imf::Header header(displayWindow, dataWindow);
        header.compression() = deep::exrCompression(path, options.compression);
        for (std::size_t c = 0; c < names.size(); ++c) {
            // Depth keeps float precision even in a half image.
            half[c] = options.half && names[c] != "Z";
            header.channels().insert(names[c], Imf::Channel(half[c] ? Imf::HALF : Imf::FLOAT));
        }
        const int threads = resolveThreads(options.threads);
        if (threads > 1) useExrThreads(threads);
        out = std::make_unique<Imf::OutputFile>(stream, header, threads > 1 ? threads : 0);
    }

    void writeRows(const FlatImage& rows) {
        const Box2i& dw = rows.dataWindow();
        if (rows.height() <= 0) return;
        if (dw.min.y != nextRow || dw.max.y > lastRow || rows.channelNames() != names)
            throw Error("flat rows out of order or of other channels");
        Imf::FrameBuffer fb;
        const std::size_t width = std::size_t(rows.width());
        for (std::size_t c = 0; c < names.size(); ++c) {
            const float* plane = rows.plane(int(c));
            if (half[c]) {
                std::vector<Imath::half>& h = halves[c];
                h.assign(plane, plane + rows.pixelCount());
                fb.insert(names[c], Imf::Slice::Make(Imf::HALF, h.data(), dw, sizeof(Imath::half),
                                                     width * sizeof(Imath::half)));
            } else {
                fb.insert(names[c], Imf::Slice::Make(Imf::FLOAT, plane, dw, sizeof(float),
                                                     width * sizeof(float)));
            }
        }
        out->setFrameBuffer(fb);
        out->writePixels(rows.height());
        nextRow = dw.max.y + 1;
    }

    void finish() {
        if (nextRow <= lastRow)
            throw Error("rows " + std::to_string(nextRow) + " and below not written");
        out.reset(); // writes the offset table
        stream.close();
    }
};

FlatRowWriter::FlatRowWriter(const std::string& path, const Box2i& dataWindow,
                             const Box2i& displayWindow,
                             const std::vector<std::string>& channelNames,
                             const FlatWriteOptions& options)
    : path_(path) {
    failuresAsError(path + ": ", " while writing", [&] {
        file_ = std::make_unique<File>(path, dataWindow, displayWindow, channelNames, options);
    });
}

FlatRowWriter::~FlatRowWriter() = default;

void FlatRowWriter::writeRows(const FlatImage& rows) {
    failuresAsError(path_ + ": ", " while writing", [&] { file_->writeRows(rows); });
}

void FlatRowWriter::finish() {
    failuresAsError(path_ + ": ", " while writing", [&] { file_->finish(); });
}

} // namespace detail

void writeFlatImage(const std::string& path, const FlatImage& image,
                    const FlatWriteOptions& options) {
    detail::FlatRowWriter writer(path, image.dataWindow(), image.displayWindow(),
                                 image.channelNames(), options);
    writer.writeRows(image);
    writer.finish();
}

} // namespace deep
