// Every deep part of every third-party file reads in libdeep with the same sample counts and the
// same values as OpenImageIO's own deep reader gives, channel by channel; mask words bit for bit.
#include "test_data.h"

#include <deep/exr_io.h>

#include <OpenEXR/ImfChannelList.h>
#include <OpenImageIO/deepdata.h>
#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>

using namespace deep;

namespace {

using Case = deeptest::DeepPart;

std::uint32_t bitsOf(float v) {
    std::uint32_t b;
    std::memcpy(&b, &v, sizeof b);
    return b;
}

// Where libdeep keeps the values of the file channel `name`.
enum class Kind { Z, ZBack, MaskLow, MaskHigh, Flags, Float, Uint, Missing };

Kind kindOf(const DeepImage& image, const std::string& name, int& channel) {
    channel = image.findChannel(name);
    if (channel >= 0)
        return image.channels()[std::size_t(channel)].type == ChannelType::Uint ? Kind::Uint
                                                                                : Kind::Float;
    if (name == "Z") return Kind::Z;
    if (name == "ZBack") return Kind::ZBack;
    if (name == "deepabuf.sp1" || name == "spmask.1") return Kind::MaskLow;
    if (name == "deepabuf.sp2" || name == "spmask.2") return Kind::MaskHigh;
    if (name == "deepmeta.flags" || name == "spmask.3" || name == "spmask.flags")
        return Kind::Flags;
    return Kind::Missing;
}

class OiioCrossCheck : public ::testing::TestWithParam<Case> {};

TEST_P(OiioCrossCheck, SameCountsAndValuesAsOpenImageIO) {
    const Case& c = GetParam();
    ReadOptions ro;
    ro.part = c.part;
    const DeepImage image = readDeepImage(c.file, ro);

    auto in = OIIO::ImageInput::open(c.file);
    ASSERT_TRUE(in) << OIIO::geterror();
    ASSERT_TRUE(in->seek_subimage(c.part, 0)) << in->geterror();
    const OIIO::ImageSpec spec = in->spec();
    ASSERT_TRUE(spec.deep);
    OIIO::DeepData dd;
    ASSERT_TRUE(in->read_native_deep_image(c.part, 0, dd)) << in->geterror();

    // OIIO's x, y are EXR's data window coordinates.
    ASSERT_EQ(spec.x, image.dataWindow().min.x);
    ASSERT_EQ(spec.y, image.dataWindow().min.y);
    ASSERT_EQ(spec.width, image.width());
    ASSERT_EQ(spec.height, image.height());
    ASSERT_EQ(std::size_t(dd.pixels()), image.pixelCount());

    std::size_t oiioTotal = 0;
    for (std::size_t p = 0; p < image.pixelCount(); ++p) {
        oiioTotal += std::size_t(dd.samples(std::int64_t(p)));
        ASSERT_EQ(std::uint32_t(dd.samples(std::int64_t(p))), image.sampleCount(p))
            << "pixel " << p;
    }
    EXPECT_EQ(oiioTotal, image.sampleCount());

    // Every libdeep channel is one of OIIO's, plus depth and the three mask channels.
    const int expectedChannels = image.channelCount() + (image.hasZ() ? 1 : 0) +
                                 (image.header().channels().findChannel("ZBack") ? 1 : 0) +
                                 (image.hasMasks() ? 3 : 0);
    EXPECT_EQ(dd.channels(), expectedChannels);

    for (int oc = 0; oc < dd.channels(); ++oc) {
        const std::string name = spec.channelnames[std::size_t(oc)];
        int lc = -1;
        const Kind kind = kindOf(image, name, lc);
        ASSERT_NE(kind, Kind::Missing) << "libdeep lost channel " << name;
        const OIIO::TypeDesc type = dd.channeltype(oc);
        std::size_t mismatches = 0, compared = 0;
        for (std::size_t p = 0; p < image.pixelCount(); ++p) {
            const SampleRange r = image.samples(p);
            for (std::uint32_t s = 0; s < r.count; ++s) {
                const std::size_t i = r.begin + s;
                const std::int64_t op = std::int64_t(p);
                // OIIO's value of this sample as raw 32 bits (FLOAT read without conversion).
                std::uint32_t oiio;
                if (type == OIIO::TypeDesc::UINT)
                    oiio = dd.deep_value_uint(op, oc, int(s));
                else if (type == OIIO::TypeDesc::FLOAT)
                    std::memcpy(&oiio, dd.data_ptr(op, oc, int(s)), sizeof oiio);
                else
                    oiio = bitsOf(dd.deep_value(op, oc, int(s)));
                std::uint32_t mine = 0;
                switch (kind) {
                case Kind::Z:
                    mine = bitsOf(image.zFront()[i]);
                    break;
                case Kind::ZBack:
                    mine = bitsOf(image.zBack()[i]);
                    break;
                case Kind::MaskLow:
                    mine = std::uint32_t(image.masks()[i]);
                    break;
                case Kind::MaskHigh:
                    mine = std::uint32_t(image.masks()[i] >> 32);
                    break;
                case Kind::Flags: {
                    // Flags are integer-valued floats, read with floor.
                    oiio = std::uint32_t(std::floor(dd.deep_value(op, oc, int(s))));
                    mine = image.flags()[i];
                    break;
                }
                case Kind::Float:
                    mine = bitsOf(image.channelData(lc)[i]);
                    break;
                case Kind::Uint:
                    mine = image.uintData(lc)[i];
                    break;
                case Kind::Missing:
                    break;
                }
                ++compared;
                if (mine != oiio && mismatches++ < 5)
                    ADD_FAILURE() << name << " pixel " << p << " sample " << s << ": libdeep 0x"
                                  << std::hex << mine << ", OIIO 0x" << oiio << std::dec;
            }
        }
        EXPECT_EQ(mismatches, 0u) << name;
        EXPECT_EQ(compared, image.sampleCount());
    }
}

INSTANTIATE_TEST_SUITE_P(SharedData, OiioCrossCheck, ::testing::ValuesIn(deeptest::goodDeepParts()),
                         [](const ::testing::TestParamInfo<Case>& info) {
                             return deeptest::deepPartName(info.param);
                         });

} // namespace
