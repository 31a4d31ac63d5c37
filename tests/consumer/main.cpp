// A program outside the project that builds against the installed libdeep package.
#include <deep/exr_io.h>
#include <deep/mask.h>
#include <deep/version.h>

#include <cstdio>

int main() {
    deep::DeepImage image(deep::Box2i({0, 0}, {1, 0}), {{"A", deep::ChannelType::Half}});
    std::uint32_t counts[2] = {1, 0};
    image.setSampleCounts(counts);
    image.masks()[0] = deep::kMaskLeftHalf;
    std::printf("libdeep %s: %zu sample(s), coverage %.2f\n", deep::versionString(),
                image.sampleCount(), deep::coverage(image.masks()[0]));
    return image.sampleCount() == 1 && deep::coverage(image.masks()[0]) == 0.5f ? 0 : 1;
}
