// Flat EXR input through OpenEXR: part 0, every channel as float, OpenImageIO's channel order.
#include "flat_exr.h"

#include <deep/error.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfInputPart.h>
#include <OpenEXR/ImfMultiPartInputFile.h>
#include <OpenEXR/ImfPartType.h>

#include <algorithm>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <strings.h>

namespace deeptools {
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
            throw deep::Error(path + ": channel " + it.name() + " is sub-sampled (" +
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
        throw deep::Error(path + ": the file is incomplete or damaged (missing chunks)");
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
        throw deep::Error(path + ": the header claims " + std::to_string(std::uint64_t(raw)) +
                          " bytes of pixels, more than a file of " +
                          std::to_string(std::uint64_t(size)) + " bytes can hold (damaged?)");
}

deep::FlatImage read(const std::string& path) {
    Imf::MultiPartInputFile file(path.c_str());
    checkExr(path, file);
    const Imf::Header& h = file.header(0);
    if (h.hasType() && Imf::isDeepData(h.type()))
        throw deep::Error(path + ": is a deep image; a flat image is expected here");
    const std::vector<ChannelKey> keys = channelsInOrder(path, h.channels());
    if (keys.empty()) throw deep::Error(path + ": not a 2D image with channels");
    std::vector<std::string> names;
    for (const ChannelKey& k : keys) names.push_back(k.name);
    const Imath::Box2i dw = h.dataWindow();
    deep::FlatImage image = newFlatImage(path, dw, h.displayWindow(), names);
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

} // namespace

bool isExrFile(const std::string& path) {
    std::ifstream f(path, std::ios::binary);
    unsigned char magic[4] = {0, 0, 0, 0};
    f.read(reinterpret_cast<char*>(magic), 4);
    return f && magic[0] == 0x76 && magic[1] == 0x2f && magic[2] == 0x31 && magic[3] == 0x01;
}

deep::FlatImage readFlatExr(const std::string& path) {
    try {
        return read(path);
    } catch (const deep::Error&) {
        throw;
    } catch (const std::bad_alloc&) {
        throw deep::Error(path + ": out of memory");
    } catch (const std::exception& e) {
        throw deep::Error(path + ": " + e.what());
    }
}

} // namespace deeptools
