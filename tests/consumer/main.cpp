// A program outside the project that builds against the installed libdeep package: it writes a
// deep file, reads it back, flattens it, saves the flat result and checks what it reads back.
//   consumer DIR   (the files go into DIR)
#include <deep/error.h>
#include <deep/exr_io.h>
#include <deep/flat_io.h>
#include <deep/flatten.h>
#include <deep/mask.h>
#include <deep/version.h>

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace {

int failures = 0;

void expect(bool ok, const char* what) {
    if (!ok) {
        std::fprintf(stderr, "consumer: %s\n", what);
        ++failures;
    }
}

} // namespace

int main(int argc, char** argv) {
    if (argc != 2) {
        std::fprintf(stderr, "usage: consumer DIR\n");
        return 2;
    }
    const std::string dir = argv[1];
    try {
        // Pixel (0, 0): R 0.25, A 0.5 over the left half of the subpixels at Z 2; pixel (1, 0):
        // R 0.75, A 1 over the whole pixel at Z 3.
        deep::DeepImage image(deep::Box2i({0, 0}, {1, 0}), deep::Box2i({0, 0}, {2, 1}),
                              {{"R", deep::ChannelType::Half}, {"A", deep::ChannelType::Half}});
        const std::uint32_t counts[2] = {1, 1};
        image.setSampleCounts(counts);
        image.setHasMasks(true);
        const int r = image.findChannel("R"), a = image.findChannel("A");
        image.masks()[0] = deep::kMaskLeftHalf;
        image.masks()[1] = deep::kMaskFull;
        image.channelData(r)[0] = 0.25f;
        image.channelData(a)[0] = 0.5f;
        image.channelData(r)[1] = 0.75f;
        image.channelData(a)[1] = 1.0f;
        image.zFront()[0] = image.zBack()[0] = 2.0f;
        image.zFront()[1] = image.zBack()[1] = 3.0f;
        expect(deep::coverage(image.masks()[0]) == 0.5f, "coverage of the left half is not 0.5");
        deep::writeDeepImage(dir + "/deep.exr", image);

        const deep::FlatImage flat = deep::flatten(deep::readDeepImage(dir + "/deep.exr"));
        deep::FlatWriteOptions half;
        half.half = true;
        deep::writeFlatImage(dir + "/flat.exr", flat, half);

        const deep::FlatImage back = deep::readFlatImage(dir + "/flat.exr");
        expect(back.channelNames() == std::vector<std::string>{"R", "A", "Z"},
               "the flat file's channels are not R, A, Z");
        expect(back.dataWindow() == deep::Box2i({0, 0}, {1, 0}), "wrong data window");
        expect(back.displayWindow() == deep::Box2i({0, 0}, {2, 1}), "wrong display window");
        if (back.channelCount() == 3) {
            expect(back.at(0, 0, 0) == 0.125f && back.at(1, 0, 0) == 0.25f,
                   "pixel (0, 0) is not R 0.125, A 0.25");
            expect(back.at(0, 1, 0) == 0.75f && back.at(1, 1, 0) == 1.0f,
                   "pixel (1, 0) is not R 0.75, A 1");
            expect(back.at(2, 0, 0) == 2.0f && back.at(2, 1, 0) == 3.0f,
                   "the depths are not 2 and 3");
            std::printf("libdeep %s: flat.exr R %.3f %.3f, A %.3f %.3f, Z %.1f %.1f\n",
                        deep::versionString(), back.at(0, 0, 0), back.at(0, 1, 0), back.at(1, 0, 0),
                        back.at(1, 1, 0), back.at(2, 0, 0), back.at(2, 1, 0));
        }
    } catch (const deep::Error& e) {
        std::fprintf(stderr, "consumer: %s\n", e.what());
        return 1;
    }
    return failures ? 1 : 0;
}
