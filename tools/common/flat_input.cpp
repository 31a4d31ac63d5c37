#include "flat_input.h"

#include "flat_exr.h"
#include "oiio_module.h"

#include <deep/error.h>
#include <deep/exr_io.h>

#include <cstdint>
#include <exception>
#include <filesystem>

namespace deeptools {
namespace {

// What deeptools_oiio_read_flat's allocate callback fills in; nothing may throw through it.
struct ReadContext {
    std::string path;
    deep::FlatImage image;
    std::exception_ptr failure;
};

int allocate(void* context, const DeeptoolsBox* data, const DeeptoolsBox* display, int channels,
             const char* const* names, float** planes) {
    auto& ctx = *static_cast<ReadContext*>(context);
    try {
        const deep::Box2i dw(Imath::V2i(data->minX, data->minY),
                             Imath::V2i(data->maxX, data->maxY));
        const deep::Box2i disp(Imath::V2i(display->minX, display->minY),
                               Imath::V2i(display->maxX, display->maxY));
        ctx.image =
            newFlatImage(ctx.path, dw, disp, std::vector<std::string>(names, names + channels));
        for (int c = 0; c < channels; ++c) planes[c] = ctx.image.plane(c);
        return 0;
    } catch (...) {
        ctx.failure = std::current_exception();
        return 1;
    }
}

deep::FlatImage readThroughModule(const std::string& path) {
    const OiioModule& module = oiioModule(path);
    ReadContext ctx{path, {}, nullptr};
    char error[2048] = "";
    const int rc = module.readFlat(path.c_str(), allocate, &ctx, error, sizeof error);
    if (rc == DEEPTOOLS_OIIO_ABORTED && ctx.failure) std::rethrow_exception(ctx.failure);
    if (rc != DEEPTOOLS_OIIO_OK) throw deep::Error(error[0] ? error : path + ": cannot be read");
    return std::move(ctx.image);
}

} // namespace

deep::FlatImage newFlatImage(const std::string& path, const deep::Box2i& dataWindow,
                             const deep::Box2i& displayWindow, std::vector<std::string> names) {
    const std::int64_t w = std::int64_t(dataWindow.max.x) - dataWindow.min.x + 1;
    const std::int64_t h = std::int64_t(dataWindow.max.y) - dataWindow.min.y + 1;
    const std::uint64_t pixels = std::uint64_t(w) * std::uint64_t(h), channels = names.size();
    if (pixels > (1ull << 30) || pixels * channels > (1ull << 32))
        throw deep::Error(path + ": image too large (" + std::to_string(w) + " x " +
                          std::to_string(h) + " x " + std::to_string(channels) + ")");
    try {
        return deep::FlatImage(dataWindow, displayWindow, std::move(names));
    } catch (const std::bad_alloc&) {
        throw deep::Error(path + ": not enough memory for a " + std::to_string(w) + " x " +
                          std::to_string(h) + " image of " + std::to_string(channels) +
                          " channels");
    }
}

deep::FlatImage readFlatImage(const std::string& path) {
    if (!std::filesystem::exists(path)) throw deep::Error(path + ": no such file");
    deep::requireRegularFile(path);
    // EXR through OpenEXR directly; only other formats load OpenImageIO.
    if (isExrFile(path)) return readFlatExr(path);
    return readThroughModule(path);
}

} // namespace deeptools
