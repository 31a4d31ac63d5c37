#include "flat_input.h"

#include <deep/error.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <memory>

namespace deeptools {
namespace {

bool isExr(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    unsigned char magic[4] = {0, 0, 0, 0};
    f.read(reinterpret_cast<char*>(magic), 4);
    return f && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01;
}

// OpenImageIO reads a truncated or damaged EXR as far as it can, filling the rest: slow on
// hostile headers (a 779-byte file claiming 31 million pixels) and silently wrong. OpenEXR's own
// chunk table check refuses such files first.
// Likewise a header may claim far more pixels than the file could hold compressed: refused
// before anything is allocated (no EXR codec packs more than ~1000:1; 4096:1 leaves room).
void checkExr(const std::string& path) {
    bool complete = false;
    double raw = 0;
    try {
        Imf::MultiPartInputFile file(path.c_str());
        complete = file.parts() > 0 && file.partComplete(0);
        if (file.parts() > 0) {
            const Imf::Header& h = file.header(0);
            const Imath::Box2i& dw = h.dataWindow();
            const double w = double(dw.max.x) - dw.min.x + 1, hgt = double(dw.max.y) - dw.min.y + 1;
            for (auto it = h.channels().begin(); it != h.channels().end(); ++it) {
                const Imf::Channel& c = it.channel();
                raw += (c.type == Imf::HALF ? 2.0 : 4.0) * w / std::max(1, c.xSampling) * hgt /
                       std::max(1, c.ySampling);
            }
        }
    } catch (const std::exception& e) {
        throw deep::Error(path + ": " + e.what());
    }
    if (!complete) throw deep::Error(path + ": the file is incomplete or damaged (missing chunks)");
    const double size = double(std::filesystem::file_size(path));
    if (raw > 4096.0 * size + double(16 << 20))
        throw deep::Error(path + ": the header claims " + std::to_string(std::uint64_t(raw)) +
                          " bytes of pixels, more than a file of " +
                          std::to_string(std::uint64_t(size)) + " bytes can hold (damaged?)");
}

} // namespace

deep::FlatImage readFlatImage(const std::string& path) {
    if (!std::filesystem::exists(path)) throw deep::Error(path + ": no such file");
    if (isExr(path)) checkExr(path);
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw deep::Error(path + ": " + OIIO::geterror());
    const OIIO::ImageSpec spec = in->spec();
    if (spec.deep) throw deep::Error(path + ": is a deep image; a flat image is expected here");
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1)
        throw deep::Error(path + ": not a 2D image with channels");
    const std::uint64_t pixels = std::uint64_t(spec.width) * std::uint64_t(spec.height);
    if (pixels > (1ull << 30) || pixels * std::uint64_t(spec.nchannels) > (1ull << 32))
        throw deep::Error(path + ": image too large (" + std::to_string(spec.width) + " x " +
                          std::to_string(spec.height) + " x " + std::to_string(spec.nchannels) +
                          ")");
    const deep::Box2i data(Imath::V2i(spec.x, spec.y),
                           Imath::V2i(spec.x + spec.width - 1, spec.y + spec.height - 1));
    const deep::Box2i display(Imath::V2i(spec.full_x, spec.full_y),
                              Imath::V2i(spec.full_x + std::max(1, spec.full_width) - 1,
                                         spec.full_y + std::max(1, spec.full_height) - 1));
    std::vector<std::string> names = spec.channelnames;
    for (std::size_t c = 0; c < names.size(); ++c)
        if (names[c].empty()) names[c] = "channel" + std::to_string(c);
    std::vector<float> pixelsData;
    deep::FlatImage image;
    try {
        pixelsData.resize(std::size_t(pixels) * std::size_t(spec.nchannels));
        image = deep::FlatImage(data, display, names);
    } catch (const std::bad_alloc&) {
        throw deep::Error(path + ": not enough memory for a " + std::to_string(spec.width) + " x " +
                          std::to_string(spec.height) + " image of " +
                          std::to_string(spec.nchannels) + " channels");
    }
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeFloat, pixelsData.data()))
        throw deep::Error(path + ": " + in->geterror());
    const std::size_t nc = std::size_t(spec.nchannels);
    for (std::size_t c = 0; c < nc; ++c) {
        float* plane = image.plane(int(c));
        for (std::size_t p = 0; p < std::size_t(pixels); ++p) plane[p] = pixelsData[p * nc + c];
    }
    return image;
}

} // namespace deeptools
