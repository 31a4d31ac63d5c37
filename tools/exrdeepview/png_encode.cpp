#include "png_encode.h"

#include <zlib.h>

#include <stdexcept>

namespace exrdeepview {

namespace {

void put32(std::string& out, std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out += char((v >> s) & 0xFF);
}

void chunk(std::string& out, const char type[4], const std::string& data) {
    put32(out, std::uint32_t(data.size()));
    const std::size_t start = out.size();
    out.append(type, 4);
    out += data;
    const auto crc =
        crc32(0L, reinterpret_cast<const Bytef*>(out.data() + start), uInt(out.size() - start));
    put32(out, std::uint32_t(crc));
}

} // namespace

std::string encodePng(const std::vector<std::uint8_t>& pixels, int width, int height,
                      int channels) {
    if (width <= 0 || height <= 0 || (channels != 3 && channels != 4) ||
        pixels.size() != std::size_t(width) * std::size_t(height) * std::size_t(channels))
        throw std::invalid_argument("encodePng: bad image size");
    // Each row is prefixed by its filter type; "up" (2) costs nothing and compresses flat
    // regions much better than none.
    const std::size_t row = std::size_t(width) * std::size_t(channels);
    std::string raw(std::size_t(height) * (row + 1), '\0');
    for (int y = 0; y < height; ++y) {
        char* dst = &raw[std::size_t(y) * (row + 1)];
        const std::uint8_t* cur = &pixels[std::size_t(y) * row];
        dst[0] = 2;
        for (std::size_t i = 0; i < row; ++i)
            dst[1 + i] = char(y == 0 ? cur[i] : std::uint8_t(cur[i] - cur[i - row]));
    }
    uLongf size = compressBound(uLong(raw.size()));
    std::string packed(size, '\0');
    if (compress2(reinterpret_cast<Bytef*>(&packed[0]), &size,
                  reinterpret_cast<const Bytef*>(raw.data()), uLong(raw.size()),
                  Z_BEST_SPEED) != Z_OK)
        throw std::runtime_error("encodePng: zlib failed");
    packed.resize(size);

    std::string out("\x89PNG\r\n\x1a\n", 8);
    std::string ihdr;
    put32(ihdr, std::uint32_t(width));
    put32(ihdr, std::uint32_t(height));
    ihdr += char(8);                     // bit depth
    ihdr += char(channels == 4 ? 6 : 2); // colour type: RGBA or RGB
    ihdr += std::string(3, '\0');        // deflate, adaptive filtering, no interlace
    chunk(out, "IHDR", ihdr);
    chunk(out, "IDAT", packed);
    chunk(out, "IEND", "");
    return out;
}

} // namespace exrdeepview
