// Flat image I/O against OpenImageIO: the library's flat EXR reader (deep/flat_io.h) must read
// exactly what OpenImageIO reads (channel order, windows, values bit for bit, UINT scaling) and
// its writer write what OpenImageIO reads back; the tools' flat I/O (tools/common flat_input.h,
// flat_output.h) hands EXR to the library and PNG and non-EXR input to the dlopen'ed
// deeptools_oiio module; refusals are one-line deep::Errors.
#include "test_data.h"

#include "flat_input.h"
#include "flat_output.h"

#include <deep/error.h>
#include <deep/flat_io.h>

#include <Imath/half.h>
#include <OpenEXR/ImfChannelList.h>
#include <OpenEXR/ImfFrameBuffer.h>
#include <OpenEXR/ImfHeader.h>
#include <OpenEXR/ImfOutputFile.h>
#include <OpenEXR/ImfTiledOutputFile.h>
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <iterator>

using deep::Box2i;
using deep::FlatImage;

namespace {

struct Channel {
    std::string name;
    Imf::PixelType type;
};

// A value for channel c at pixel p of every type: large and small floats, half-exact values,
// unsigned integers over the whole 32-bit range.
float floatValue(std::size_t p, std::size_t c) {
    return std::sin(0.37f * float(p) + float(c)) * std::pow(10.0f, float(int(c % 7)) - 3.0f);
}
std::uint32_t uintValue(std::size_t p, std::size_t c) {
    return std::uint32_t(p * 2654435761u + c * 97u);
}

// Writes a flat EXR with OpenEXR: scanline, or tiled 4x4 when `tiled`.
void writeExr(const std::string& path, const std::vector<Channel>& channels, const Box2i& data,
              const Box2i& display, bool tiled, Imf::LineOrder order = Imf::INCREASING_Y) {
    Imf::Header header(display, data);
    header.lineOrder() = order;
    const std::size_t w = std::size_t(data.max.x - data.min.x + 1);
    const std::size_t h = std::size_t(data.max.y - data.min.y + 1);
    std::vector<std::vector<char>> buffers;
    Imf::FrameBuffer fb;
    for (std::size_t c = 0; c < channels.size(); ++c) {
        const Imf::PixelType t = channels[c].type;
        header.channels().insert(channels[c].name, Imf::Channel(t));
        const std::size_t size = t == Imf::HALF ? 2 : 4;
        buffers.emplace_back(w * h * size);
        char* b = buffers.back().data();
        for (std::size_t p = 0; p < w * h; ++p) {
            if (t == Imf::HALF) {
                const Imath::half v(floatValue(p, c));
                std::memcpy(b + 2 * p, &v, 2);
            } else if (t == Imf::FLOAT) {
                const float v = floatValue(p, c);
                std::memcpy(b + 4 * p, &v, 4);
            } else {
                const std::uint32_t v = uintValue(p, c);
                std::memcpy(b + 4 * p, &v, 4);
            }
        }
        fb.insert(channels[c].name, Imf::Slice::Make(t, b, data, size, size * w));
    }
    if (tiled) {
        header.setTileDescription(Imf::TileDescription(4, 4, Imf::ONE_LEVEL));
        Imf::TiledOutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writeTiles(0, out.numXTiles() - 1, 0, out.numYTiles() - 1);
    } else {
        Imf::OutputFile out(path.c_str(), header);
        out.setFrameBuffer(fb);
        out.writePixels(int(h));
    }
}

// What OpenImageIO reads: names, windows and float planes.
struct OiioImage {
    std::vector<std::string> names;
    std::vector<OIIO::TypeDesc> formats;
    Box2i data, display;
    std::vector<std::vector<float>> planes;
};

OiioImage readWithOiio(const std::string& path) {
    auto in = OIIO::ImageInput::open(path);
    EXPECT_TRUE(in) << OIIO::geterror();
    OiioImage r;
    if (!in) return r;
    const OIIO::ImageSpec& s = in->spec();
    r.names = s.channelnames;
    for (int c = 0; c < s.nchannels; ++c) r.formats.push_back(s.channelformat(c));
    r.data = Box2i(Imath::V2i(s.x, s.y), Imath::V2i(s.x + s.width - 1, s.y + s.height - 1));
    r.display = Box2i(Imath::V2i(s.full_x, s.full_y),
                      Imath::V2i(s.full_x + s.full_width - 1, s.full_y + s.full_height - 1));
    const std::size_t nc = std::size_t(s.nchannels), n = std::size_t(s.width) * s.height;
    std::vector<float> px(n * nc);
    EXPECT_TRUE(in->read_image(0, 0, 0, s.nchannels, OIIO::TypeFloat, px.data())) << in->geterror();
    r.planes.assign(nc, std::vector<float>(n));
    for (std::size_t c = 0; c < nc; ++c)
        for (std::size_t p = 0; p < n; ++p) r.planes[c][p] = px[p * nc + c];
    return r;
}

std::uint32_t bits(float f) {
    std::uint32_t b;
    std::memcpy(&b, &f, 4);
    return b;
}

// `mine`, read from `path`, is exactly what OpenImageIO reads.
void expectSameAsOiio(const std::string& path, const FlatImage& mine) {
    const OiioImage theirs = readWithOiio(path);
    ASSERT_EQ(mine.channelNames(), theirs.names) << path;
    EXPECT_EQ(mine.dataWindow(), theirs.data) << path;
    EXPECT_EQ(mine.displayWindow(), theirs.display) << path;
    std::size_t differing = 0;
    std::string first;
    for (int c = 0; c < mine.channelCount(); ++c)
        for (std::size_t p = 0; p < mine.pixelCount(); ++p) {
            const float a = mine.plane(c)[p], b = theirs.planes[std::size_t(c)][p];
            if (bits(a) == bits(b)) continue;
            if (!differing++)
                first = mine.channelNames()[std::size_t(c)] + " pixel " + std::to_string(p) + ": " +
                        std::to_string(a) + " vs " + std::to_string(b);
        }
    EXPECT_EQ(differing, 0u) << path << ", first " << first;
}

// A function that must throw deep::Error with a one-line message containing `part`.
template <typename F>
void expectError(F&& f, const std::string& part) {
    try {
        f();
        ADD_FAILURE() << "no error; expected one containing '" << part << "'";
    } catch (const deep::Error& e) {
        const std::string m = e.what();
        EXPECT_NE(m.find(part), std::string::npos) << m;
        EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
}

FlatImage sampleImage(const std::vector<std::string>& names) {
    const Box2i data(Imath::V2i(-3, 5), Imath::V2i(12, 14));
    const Box2i display(Imath::V2i(0, 0), Imath::V2i(19, 11));
    FlatImage f(data, display, names);
    for (int c = 0; c < f.channelCount(); ++c)
        for (std::size_t p = 0; p < f.pixelCount(); ++p)
            f.plane(c)[p] = names[std::size_t(c)] == "A"   ? float(p % 5) / 4.0f
                            : names[std::size_t(c)] == "Z" ? 1.0f + 0.0001234567f * float(p)
                                                           : floatValue(p, std::size_t(c));
    return f;
}

const std::vector<Channel> kMixed = {
    {"Z", Imf::FLOAT},           {"zeta", Imf::HALF},         {"B", Imf::HALF}, {"A", Imf::HALF},
    {"diffuse.G", Imf::FLOAT},   {"diffuse.R", Imf::HALF},    {"G", Imf::HALF}, {"R", Imf::FLOAT},
    {"id", Imf::UINT},           {"spec.Alpha", Imf::FLOAT},  {"a", Imf::HALF}, {"Y", Imf::HALF},
    {"depth.Zback", Imf::FLOAT}, {"depth.Depth", Imf::FLOAT}, {"RA", Imf::HALF}};

TEST(FlatIo, ExrReadMatchesOpenImageIO) {
    const std::string dir = deeptest::scratchDir("FlatIoRead");
    const Box2i data(Imath::V2i(-3, 5), Imath::V2i(9, 11));
    const Box2i display(Imath::V2i(0, 0), Imath::V2i(15, 9));
    writeExr(dir + "/scan.exr", kMixed, data, display, false);
    writeExr(dir + "/tiled.exr", kMixed, data, display, true);
    writeExr(dir + "/decreasing.exr", {{"R", Imf::HALF}, {"G", Imf::HALF}}, data, display, false,
             Imf::DECREASING_Y);
    for (const std::string& path :
         {dir + "/scan.exr", dir + "/tiled.exr", dir + "/decreasing.exr",
          deeptest::sharedData("openexr-images/LowResLeftView_composited.exr")}) {
        expectSameAsOiio(path, deep::readFlatImage(path));
        // The tools' reader hands EXR to the library.
        expectSameAsOiio(path, deeptools::readFlatImage(path));
    }
}

TEST(FlatIo, ExrReadScalesUintLikeOpenImageIO) {
    const std::string dir = deeptest::scratchDir("FlatIoUint");
    const Box2i box(Imath::V2i(0, 0), Imath::V2i(1, 0));
    writeExr(dir + "/id.exr", {{"id", Imf::UINT}}, box, box, false);
    const FlatImage f = deep::readFlatImage(dir + "/id.exr");
    ASSERT_EQ(f.channelCount(), 1);
    // Pixel 1 holds 2654435761 + 0: 2654435761 / (2^32 - 1).
    EXPECT_FLOAT_EQ(f.plane(0)[1], float(2654435761.0 / 4294967295.0));
    EXPECT_EQ(f.plane(0)[0], 0.0f);
}

TEST(FlatIo, ExrWriteKeepsWindowsValuesAndFloatZ) {
    const std::string dir = deeptest::scratchDir("FlatIoWrite");
    const FlatImage f = sampleImage({"R", "G", "B", "A", "Z", "extra.X"});
    deep::writeFlatImage(dir + "/float.exr", f);
    deep::FlatWriteOptions half;
    half.half = true;
    deep::writeFlatImage(dir + "/half.exr", f, half);
    for (const bool isHalf : {false, true}) {
        const OiioImage r = readWithOiio(dir + (isHalf ? "/half.exr" : "/float.exr"));
        EXPECT_EQ(r.data, f.dataWindow());
        EXPECT_EQ(r.display, f.displayWindow());
        ASSERT_EQ(r.names.size(), 6u);
        for (int c = 0; c < f.channelCount(); ++c) {
            const std::string& name = f.channelNames()[std::size_t(c)];
            const auto at = std::find(r.names.begin(), r.names.end(), name);
            ASSERT_NE(at, r.names.end()) << name;
            const std::size_t rc = std::size_t(at - r.names.begin());
            const bool storedHalf = isHalf && name != "Z";
            EXPECT_EQ(r.formats[rc], storedHalf ? OIIO::TypeHalf : OIIO::TypeFloat) << name;
            std::size_t differing = 0;
            for (std::size_t p = 0; p < f.pixelCount(); ++p) {
                const float want = storedHalf ? float(Imath::half(f.plane(c)[p])) : f.plane(c)[p];
                differing += bits(r.planes[rc][p]) != bits(want);
            }
            EXPECT_EQ(differing, 0u) << name << (isHalf ? " (half)" : " (float)");
        }
    }
    // And our own reader reads back the float file exactly.
    const FlatImage back = deep::readFlatImage(dir + "/float.exr");
    const int z = back.findChannel("Z");
    ASSERT_GE(z, 0);
    EXPECT_EQ(std::memcmp(back.plane(z), f.plane(f.findChannel("Z")), f.pixelCount() * 4), 0);
}

std::string fileBytes(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

// The tools write EXR through the library: ZIP compression, float or half, byte for byte.
TEST(FlatIo, ToolsExrOutputIsTheLibrarys) {
    const std::string dir = deeptest::scratchDir("FlatIoToolsExr");
    const FlatImage f = sampleImage({"R", "G", "B", "A", "Z"});
    for (const bool half : {false, true}) {
        deeptools::FlatOutputOptions tools;
        tools.half = half;
        deeptools::writeFlatImage(dir + "/tools.exr", f, tools);
        deep::FlatWriteOptions library;
        library.half = half;
        library.compression = deep::FlatCompression::Zip;
        deep::writeFlatImage(dir + "/library.exr", f, library);
        const std::string a = fileBytes(dir + "/tools.exr"), b = fileBytes(dir + "/library.exr");
        EXPECT_GT(a.size(), 400u);
        EXPECT_TRUE(a == b) << (half ? "half" : "float");
    }
}

// The 8-bit values of a PNG as stored (alpha not associated), channel-interleaved.
std::vector<unsigned char> pngValues(const std::string& path, int& width, int& height) {
    OIIO::ImageSpec config;
    config.attribute("oiio:UnassociatedAlpha", 1);
    auto in = OIIO::ImageInput::open(path, &config);
    EXPECT_TRUE(in) << OIIO::geterror();
    if (!in) return {};
    width = in->spec().width;
    height = in->spec().height;
    EXPECT_EQ(in->spec().nchannels, 4);
    std::vector<unsigned char> v(std::size_t(width) * std::size_t(height) * 4);
    EXPECT_TRUE(in->read_image(0, 0, 0, 4, OIIO::TypeUInt8, v.data())) << in->geterror();
    return v;
}

TEST(FlatIo, PngThroughTheModule) {
    const std::string dir = deeptest::scratchDir("FlatIoPng");
    const FlatImage f = sampleImage({"R", "G", "B", "A"});
    deeptools::writeFlatImage(dir + "/out.png", f);
    // The display window, transparent black outside the data window, 8-bit sRGB of the
    // unpremultiplied colour (within a level or so: OpenColorIO's sRGB against the formula here).
    int width = 0, height = 0;
    const std::vector<unsigned char> v = pngValues(dir + "/out.png", width, height);
    ASSERT_EQ(width, f.displayWindow().max.x + 1);
    ASSERT_EQ(height, f.displayWindow().max.y + 1);
    const auto srgb = [](float x) {
        x = std::min(1.0f, std::max(0.0f, x));
        return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
    };
    int checked = 0;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const unsigned char* px =
                &v[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * 4];
            const bool inside = x >= f.dataWindow().min.x && x <= f.dataWindow().max.x &&
                                y >= f.dataWindow().min.y && y <= f.dataWindow().max.y;
            const float a = inside ? f.at(3, x, y) : 0.0f;
            EXPECT_NEAR(px[3], a * 255, 0.51) << x << "," << y;
            for (int c = 0; c < 3; ++c) {
                const float value = inside ? f.at(c, x, y) : 0.0f;
                if (a <= 0 || value < 0 || value > a) continue; // in range: the formula holds
                // OpenImageIO quantises the premultiplied value, then divides by alpha.
                EXPECT_NEAR(px[c], srgb(value / a) * 255, 1.0 + 0.5 / a)
                    << x << "," << y << " ch " << c;
                ++checked;
            }
        }
    EXPECT_GT(checked, 30);
    // Bit for bit what OpenImageIO's own pipeline (as the tools ran it before the module: crop
    // to the display window, colorconvert with unpremultiply, 8-bit PNG) writes, out of range
    // values included.
    OIIO::ImageSpec spec(f.width(), f.height(), 4, OIIO::TypeFloat);
    spec.x = f.dataWindow().min.x;
    spec.y = f.dataWindow().min.y;
    spec.channelnames = {"R", "G", "B", "A"};
    spec.alpha_channel = 3;
    OIIO::ImageBuf buf(spec);
    for (int y = f.dataWindow().min.y; y <= f.dataWindow().max.y; ++y)
        for (int x = f.dataWindow().min.x; x <= f.dataWindow().max.x; ++x) {
            const float px[4] = {f.at(0, x, y), f.at(1, x, y), f.at(2, x, y), f.at(3, x, y)};
            buf.setpixel(x, y, px, 4);
        }
    OIIO::ImageBuf framed =
        OIIO::ImageBufAlgo::crop(buf, OIIO::ROI(0, width, 0, height, 0, 1, 0, 4));
    OIIO::ImageBuf converted;
    ASSERT_TRUE(OIIO::ImageBufAlgo::colorconvert(converted, framed, "linear", "sRGB", true));
    converted.set_write_format(OIIO::TypeUInt8);
    ASSERT_TRUE(converted.write(dir + "/reference.png"));
    int rw = 0, rh = 0;
    EXPECT_EQ(pngValues(dir + "/reference.png", rw, rh), v);
    // Non-EXR input goes through the module too: the same values as OpenImageIO reads.
    expectSameAsOiio(dir + "/out.png", deeptools::readFlatImage(dir + "/out.png"));
}

TEST(FlatIo, RefusalsAreOneLineErrors) {
    const std::string dir = deeptest::scratchDir("FlatIoRefusals");
    expectError([&] { deeptools::readFlatImage(dir + "/nope.exr"); }, "nope.exr: no such file");
    expectError(
        [&] {
            deeptools::readFlatImage(
                deeptest::sharedData("openexr-images/LowResLeftView_Balls.exr"));
        },
        "is a deep image");
    // Sub-sampled channels (luminance/chroma images) are refused, as OpenImageIO refuses them.
    {
        Imf::Header h(4, 4);
        h.channels().insert("Y", Imf::Channel(Imf::HALF));
        h.channels().insert("BY", Imf::Channel(Imf::HALF, 2, 2));
        std::vector<Imath::half> y(16, Imath::half(0.5f)), by(4, Imath::half(0.1f));
        Imf::FrameBuffer fb;
        fb.insert("Y", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(y.data()), 2, 8));
        fb.insert("BY", Imf::Slice(Imf::HALF, reinterpret_cast<char*>(by.data()), 2, 4, 2, 2));
        Imf::OutputFile out((dir + "/yc.exr").c_str(), h);
        out.setFrameBuffer(fb);
        out.writePixels(4);
    }
    expectError([&] { deeptools::readFlatImage(dir + "/yc.exr"); }, "channel BY is sub-sampled");
    // A file that is no image at all: OpenImageIO's error, through the module, as a deep::Error.
    std::ofstream(dir + "/text.png") << "not an image\n";
    expectError([&] { deeptools::readFlatImage(dir + "/text.png"); }, "text.png");
    const FlatImage f = sampleImage({"R", "G", "B", "A"});
    deeptools::FlatOutputOptions o;
    o.bits = 16;
    expectError([&] { deeptools::writeFlatImage(dir + "/x.jpg", f, o); }, "JPEG holds 8 bits only");
    expectError([&] { deeptools::writeFlatImage(dir + "/x.xyz", f); }, "unknown output format");
    // An error inside the module (a folder that does not exist) comes back with its message.
    expectError([&] { deeptools::writeFlatImage(dir + "/no/such/x.png", f); }, "x.png");
    expectError([&] { deeptools::writeFlatImage(dir + "/no/such/x.exr", f); }, "x.exr");
}

} // namespace
