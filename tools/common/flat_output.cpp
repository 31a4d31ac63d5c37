#include "flat_output.h"

#include "oiio_module.h"

#include <deep/error.h>
#include <deep/flat_io.h>

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace deeptools {
namespace {

std::string extension(const std::string& path) {
    std::string e = std::filesystem::path(path).extension().string();
    std::transform(e.begin(), e.end(), e.begin(),
                   [](unsigned char c) { return char(std::tolower(c)); });
    return e;
}

DeeptoolsBox box(const deep::Box2i& b) {
    return {b.min.x, b.min.y, b.max.x, b.max.y};
}

// PNG/TIFF/JPEG: the options are checked here, the pixels written by the OpenImageIO module.
void writeDisplay(const std::string& path, const std::string& ext, const deep::FlatImage& image,
                  const FlatOutputOptions& o) {
    const bool jpeg = ext == ".jpg" || ext == ".jpeg";
    std::vector<const char*> names;
    std::vector<const float*> planes;
    for (const char* n : {"R", "G", "B", "A"}) {
        const int c = image.findChannel(n);
        if (c < 0 || (jpeg && std::string(n) == "A")) continue; // JPEG has no alpha
        names.push_back(n);
        planes.push_back(image.plane(c));
    }
    if (names.empty()) throw deep::Error(path + ": the image has none of the channels R, G, B, A");
    const bool tiff = ext == ".tif" || ext == ".tiff";
    const int bits = o.bits ? o.bits : (tiff ? 16 : 8);
    if (bits != 8 && bits != 16) throw deep::Error(path + ": bits must be 8 or 16");
    if (bits == 16 && jpeg) throw deep::Error(path + ": JPEG holds 8 bits only");
    const DeeptoolsFlatView view{box(image.dataWindow()), box(image.displayWindow()),
                                 int(names.size()), names.data(), planes.data()};
    const OiioModule& module = oiioModule(path);
    char error[2048] = "";
    if (module.writeDisplay(path.c_str(), &view, o.linear ? 1 : 0, bits, error, sizeof error) !=
        DEEPTOOLS_OIIO_OK)
        throw deep::Error(error[0] ? error : path + ": cannot be written");
}

} // namespace

bool isDisplayFormat(const std::string& path) {
    const std::string e = extension(path);
    return e == ".png" || e == ".tif" || e == ".tiff" || e == ".jpg" || e == ".jpeg";
}

bool isExrOutput(const std::string& path) {
    return extension(path) == ".exr";
}

deep::FlatWriteOptions exrWriteOptions(const FlatOutputOptions& o) {
    deep::FlatWriteOptions exr;
    exr.half = o.half;
    exr.threads = o.threads;
    return exr;
}

void writeFlatImage(const std::string& path, const deep::FlatImage& image,
                    const FlatOutputOptions& o) {
    const std::string ext = extension(path);
    if (ext == ".exr") return deep::writeFlatImage(path, image, exrWriteOptions(o));
    if (!isDisplayFormat(path))
        throw deep::Error(path + ": unknown output format '" + ext +
                          "' (use .exr, .png, .tif or .jpg)");
    writeDisplay(path, ext, image, o);
}

} // namespace deeptools
