// Coverage premultiplication (Nuke's DeepPremult as the subpixel-mask paper uses it).
//
// With subpixel masks a sample carries its coverage separately from its alpha: the mask says which
// of the 64 subpixels it covers, and alpha (like the flatten of deep-semantics.md section 4) is
// its opacity *within those subpixels*. A sample covering half the pixel with alpha 1 is opaque
// over half the pixel. A reader that ignores masks (OpenEXR 2.0, Nuke without the extension,
// oiiotool) would instead see it opaque over the whole pixel. Premultiplying by coverage turns
// each sample into what such a reader should see: alpha and colour scaled by the covered fraction
// (0.5 here), the pixel-average contribution. Unpremultiplying turns it back.
//
// The masks and flags are not changed, so a coverage-premultiplied image that keeps its masks is
// counted twice by a mask-aware flatten (alpha a*k/64 inside the k covered subpixels): premultiply
// when handing an image to a legacy tool, unpremultiply what comes back before compositing with
// masks. Coverage is popcount(mask)/64; mask 0 (legacy) counts as 1, so legacy samples are left
// unchanged, and coverage is never 0. The partial-coverage count in the flags is not applied.
//
// Every HALF/FLOAT channel (colour, alpha and any other float channel) is scaled; UINT id
// channels are not. Results in HALF channels are rounded to half, as the file stores them. A
// premultiply/unpremultiply round trip is exact for FLOAT values when the coverage is a power of
// two (k = 1, 2, 4, ..., 64) and within an ulp of the channel's type otherwise (for half values
// scaled into half's denormal range, within that range's spacing). Multithreaded over samples.
#pragma once

#include <deep/deep_image.h>
#include <deep/run_options.h>

namespace deep {

/// Multiplies every colour and alpha value of each sample by its mask coverage.
void premultiplyCoverage(DeepImage& image, const RunOptions& options = {});

/// Divides every colour and alpha value of each sample by its mask coverage.
void unpremultiplyCoverage(DeepImage& image, const RunOptions& options = {});

} // namespace deep
