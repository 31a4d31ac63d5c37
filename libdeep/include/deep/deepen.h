// Deepening a flat image (Nuke's DeepFromImage, OpenImageIO's deepen): one sample per pixel.
//
// Every channel of the flat image except the depth channels (`Z`, `ZBack` and the chosen depth
// channel) becomes a FLOAT deep channel of the same name, roles by OpenEXR naming (channel.h).
// A pixel becomes one point sample (ZBack = Z, or the flat `ZBack` channel when depth comes from
// `Z` and the image has one) holding the pixel's values, premultiplied by their alpha unless
// `premultiplied`. A pixel whose values are all 0 (alpha 0 and no colour: nothing to composite)
// gets no sample; a pixel with colour but alpha 0 keeps its sample (pure emission). A pixel whose
// depth is NaN gets no sample and is counted; an infinite depth is kept (a background at
// infinity), so that flattening the result gives back the flat image, Z included where alpha > 0.
//
// OpenImageIO 2.4.7's deepen (what oiiotool --deepen runs) keeps a pixel when any value other
// than Z is non-zero, or when Z is finite and non-zero: unlike this, it also makes a sample of an
// all-zero pixel at a finite depth (invisible) and of a pixel at a NaN depth; every other pixel
// gets the same sample (tests/deepen_oiio_test.cpp). Without a Z channel it fails ("deep images
// not supported"), where this uses the constant depth.
#pragma once

#include <deep/deep_image.h>
#include <deep/flat_image.h>

#include <cstddef>
#include <string>

namespace deep {

struct DeepenOptions {
    /// Depth channel; empty = `Z` when the image has one, else the constant `depth`. A named
    /// channel the image lacks is an Error.
    std::string zChannel;
    bool constantDepth = false; ///< always use `depth`, ignoring any depth channel
    float depth = 1.0f;         ///< scene units, larger is farther
    bool premultiplied = true;  ///< false: colour is multiplied by its alpha first
    bool fullMask = false;      ///< samples get the full mask instead of 0 (legacy)
    bool hardSurface = false;   ///< samples get the hard-surface flag (0x01)
    int threads = 0;            ///< 0 = all cores
};

struct DeepenStats {
    std::size_t samples = 0;     ///< pixels that became a sample
    std::size_t emptyPixels = 0; ///< all-zero pixels, no sample
    std::size_t nanDepths = 0;   ///< pixels dropped for a NaN depth
};

/// The deep image of `flat`: same data and display windows. Throws Error for a named depth
/// channel the image lacks or a non-finite constant depth.
DeepImage deepen(const FlatImage& flat, const DeepenOptions& options = {},
                 DeepenStats* stats = nullptr);

} // namespace deep
