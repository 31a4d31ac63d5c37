// deeptools_oiio_read_flat: a flat image in any format OpenImageIO reads, as float planes.
#include "module_guard.h"

#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace {

void readFlat(const std::string& path, DeeptoolsAllocate allocate, void* context) {
    auto in = OIIO::ImageInput::open(path);
    if (!in) throw std::runtime_error(OIIO::geterror());
    const OIIO::ImageSpec spec = in->spec();
    if (spec.deep) throw std::runtime_error("is a deep image; a flat image is expected here");
    if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 || spec.depth != 1)
        throw std::runtime_error("not a 2D image with channels");
    const DeeptoolsBox data{spec.x, spec.y, spec.x + spec.width - 1, spec.y + spec.height - 1};
    const DeeptoolsBox display{spec.full_x, spec.full_y,
                               spec.full_x + std::max(1, spec.full_width) - 1,
                               spec.full_y + std::max(1, spec.full_height) - 1};
    const std::size_t nc = std::size_t(spec.nchannels);
    std::vector<std::string> names = spec.channelnames;
    names.resize(nc);
    std::vector<const char*> cnames(nc);
    for (std::size_t c = 0; c < nc; ++c) {
        if (names[c].empty()) names[c] = "channel" + std::to_string(c);
        cnames[c] = names[c].c_str();
    }
    // The caller checks the size limits and allocates the planes.
    std::vector<float*> planes(nc, nullptr);
    if (allocate(context, &data, &display, spec.nchannels, cnames.data(), planes.data()) != 0)
        throw deeptools_oiio::Aborted{};
    const std::size_t pixels = std::size_t(spec.width) * std::size_t(spec.height);
    std::vector<float> interleaved;
    try {
        interleaved.resize(pixels * nc);
    } catch (const std::bad_alloc&) {
        throw std::runtime_error("not enough memory for a " + std::to_string(spec.width) + " x " +
                                 std::to_string(spec.height) + " image of " +
                                 std::to_string(spec.nchannels) + " channels");
    }
    if (!in->read_image(0, 0, 0, spec.nchannels, OIIO::TypeFloat, interleaved.data()))
        throw std::runtime_error(in->geterror());
    for (std::size_t c = 0; c < nc; ++c)
        for (std::size_t p = 0; p < pixels; ++p) planes[c][p] = interleaved[p * nc + c];
}

} // namespace

DEEPTOOLS_OIIO_EXPORT int deeptools_oiio_abi(void) {
    return DEEPTOOLS_OIIO_ABI;
}

DEEPTOOLS_OIIO_EXPORT int deeptools_oiio_read_flat(const char* path, DeeptoolsAllocate allocate,
                                                   void* context, char* error, size_t errorSize) {
    return deeptools_oiio::guarded(path, error, errorSize,
                                   [&] { readFlat(path, allocate, context); });
}
