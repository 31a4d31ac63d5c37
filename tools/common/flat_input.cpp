#include "flat_input.h"

#include "oiio_module.h"

#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flat_io.h>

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
        ctx.image = deep::allocateFlatImage(ctx.path, dw, disp,
                                            std::vector<std::string>(names, names + channels));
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

deep::FlatImage readFlatImage(const std::string& path) {
    if (!std::filesystem::exists(path)) throw deep::Error(path + ": no such file");
    deep::requireRegularFile(path);
    // EXR through OpenEXR directly; only other formats load OpenImageIO.
    if (deep::isExrFile(path)) return deep::readFlatImage(path);
    return readThroughModule(path);
}

} // namespace deeptools
