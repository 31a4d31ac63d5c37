// deeptools_oiio_write_display: a display-referred PNG/TIFF/JPEG of a flat image.
#include "module_guard.h"

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <stdexcept>
#include <vector>

namespace {

void writeDisplay(const std::string& path, const DeeptoolsFlatView& image, bool linear, int bits) {
    const DeeptoolsBox& dw = image.dataWindow;
    const DeeptoolsBox& disp = image.displayWindow;
    const int width = dw.maxX - dw.minX + 1, height = dw.maxY - dw.minY + 1;
    const std::size_t nc = std::size_t(image.channels);
    OIIO::ImageSpec spec(width, height, image.channels, OIIO::TypeFloat);
    spec.x = dw.minX;
    spec.y = dw.minY;
    spec.full_x = disp.minX;
    spec.full_y = disp.minY;
    spec.full_width = disp.maxX - disp.minX + 1;
    spec.full_height = disp.maxY - disp.minY + 1;
    spec.alpha_channel = -1;
    for (std::size_t c = 0; c < nc; ++c) {
        spec.channelnames[c] = image.names[c];
        if (spec.channelnames[c] == "A") spec.alpha_channel = int(c);
    }
    const std::size_t pixels = std::size_t(width) * std::size_t(height);
    std::vector<float> interleaved(pixels * nc);
    for (std::size_t c = 0; c < nc; ++c)
        for (std::size_t p = 0; p < pixels; ++p) interleaved[p * nc + c] = image.planes[c][p];
    OIIO::ImageBuf buf(spec);
    if (!buf.set_pixels(buf.roi(), OIIO::TypeFloat, interleaved.data()))
        throw std::runtime_error(buf.geterror());
    // The whole display window, transparent black outside the data window.
    const OIIO::ROI full(disp.minX, disp.maxX + 1, disp.minY, disp.maxY + 1, 0, 1, 0,
                         image.channels);
    OIIO::ImageBuf framed = OIIO::ImageBufAlgo::crop(buf, full);
    if (!linear) {
        OIIO::ImageBuf srgb;
        if (!OIIO::ImageBufAlgo::colorconvert(srgb, framed, "linear", "sRGB", true))
            throw std::runtime_error("sRGB conversion failed: " + OIIO::geterror());
        framed = std::move(srgb);
    }
    framed.set_write_format(bits == 16 ? OIIO::TypeUInt16 : OIIO::TypeUInt8);
    if (!framed.write(path)) throw std::runtime_error(framed.geterror());
}

} // namespace

DEEPTOOLS_OIIO_EXPORT int deeptools_oiio_write_display(const char* path,
                                                       const DeeptoolsFlatView* image, int linear,
                                                       int bits, char* error, size_t errorSize) {
    return deeptools_oiio::guarded(path, error, errorSize,
                                   [&] { writeDisplay(path, *image, linear != 0, bits); });
}
