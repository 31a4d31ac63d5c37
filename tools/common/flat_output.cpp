#include "flat_output.h"

#include <deep/error.h>

#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace deeptools {
namespace {

std::string extension(const std::string& path) {
    std::string e = std::filesystem::path(path).extension().string();
    std::transform(e.begin(), e.end(), e.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return e;
}

OIIO::ImageBuf toImageBuf(const deep::FlatImage& image, const std::vector<int>& channels,
                          const std::vector<std::string>& names) {
    const deep::Box2i& dw = image.dataWindow();
    const deep::Box2i& disp = image.displayWindow();
    OIIO::ImageSpec spec(image.width(), image.height(), int(channels.size()), OIIO::TypeFloat);
    spec.x = dw.min.x;
    spec.y = dw.min.y;
    spec.full_x = disp.min.x;
    spec.full_y = disp.min.y;
    spec.full_width = disp.max.x - disp.min.x + 1;
    spec.full_height = disp.max.y - disp.min.y + 1;
    spec.channelnames = names;
    spec.alpha_channel = -1;
    spec.z_channel = -1;
    for (std::size_t i = 0; i < names.size(); ++i) {
        if (names[i] == "A") spec.alpha_channel = int(i);
        if (names[i] == "Z") spec.z_channel = int(i);
    }
    OIIO::ImageBuf buf(spec);
    std::vector<float> pixel(channels.size());
    for (int y = 0; y < image.height(); ++y)
        for (int x = 0; x < image.width(); ++x) {
            const std::size_t p = std::size_t(y) * std::size_t(image.width()) + std::size_t(x);
            for (std::size_t c = 0; c < channels.size(); ++c) pixel[c] = image.plane(channels[c])[p];
            buf.setpixel(dw.min.x + x, dw.min.y + y, pixel.data(), int(pixel.size()));
        }
    return buf;
}

} // namespace

bool isDisplayFormat(const std::string& path) {
    const std::string e = extension(path);
    return e == ".png" || e == ".tif" || e == ".tiff" || e == ".jpg" || e == ".jpeg";
}

void writeFlatImage(const std::string& path, const deep::FlatImage& image, const FlatOutputOptions& o) {
    const std::string ext = extension(path);
    if (ext == ".exr") {
        std::vector<int> channels(std::size_t(image.channelCount()));
        for (int c = 0; c < image.channelCount(); ++c) channels[std::size_t(c)] = c;
        OIIO::ImageBuf buf = toImageBuf(image, channels, image.channelNames());
        buf.set_write_format(o.half ? OIIO::TypeHalf : OIIO::TypeFloat);
        if (o.half && image.findChannel("Z") >= 0) {
            // Depth keeps float precision even in a half image.
            std::vector<OIIO::TypeDesc> formats(std::size_t(image.channelCount()), OIIO::TypeHalf);
            formats[std::size_t(image.findChannel("Z"))] = OIIO::TypeFloat;
            buf.specmod().channelformats = formats;
        }
        buf.specmod().attribute("compression", "zip");
        if (!buf.write(path)) throw deep::Error(path + ": " + buf.geterror());
        return;
    }
    if (!isDisplayFormat(path))
        throw deep::Error(path + ": unknown output format '" + ext + "' (use .exr, .png, .tif or .jpg)");
    std::vector<int> channels;
    std::vector<std::string> names;
    for (const char* n : {"R", "G", "B", "A"}) {
        const int c = image.findChannel(n);
        if (c >= 0 && !(ext == ".jpg" || ext == ".jpeg") ) {
            channels.push_back(c);
            names.push_back(n);
        } else if (c >= 0 && std::string(n) != "A") {
            channels.push_back(c);
            names.push_back(n);
        }
    }
    if (channels.empty()) throw deep::Error(path + ": the image has none of the channels R, G, B, A");
    OIIO::ImageBuf buf = toImageBuf(image, channels, names);
    // The whole display window, transparent black outside the data window.
    const deep::Box2i& disp = image.displayWindow();
    OIIO::ROI full(disp.min.x, disp.max.x + 1, disp.min.y, disp.max.y + 1, 0, 1, 0, int(channels.size()));
    OIIO::ImageBuf framed = OIIO::ImageBufAlgo::crop(buf, full);
    if (!o.linear) {
        OIIO::ImageBuf srgb;
        if (!OIIO::ImageBufAlgo::colorconvert(srgb, framed, "linear", "sRGB", true))
            throw deep::Error(path + ": sRGB conversion failed: " + OIIO::geterror());
        framed = std::move(srgb);
    }
    const bool tiff = ext == ".tif" || ext == ".tiff";
    const int bits = o.bits ? o.bits : (tiff ? 16 : 8);
    if (bits != 8 && bits != 16) throw deep::Error(path + ": bits must be 8 or 16");
    if (bits == 16 && (ext == ".jpg" || ext == ".jpeg")) throw deep::Error(path + ": JPEG holds 8 bits only");
    framed.set_write_format(bits == 16 ? OIIO::TypeUInt16 : OIIO::TypeUInt8);
    if (!framed.write(path)) throw deep::Error(path + ": " + framed.geterror());
}

} // namespace deeptools
