// Recolouring deep samples from a flat beauty image (Nuke's DeepRecolor): the usual way to bring
// a filtered, denoised or graded beauty pass onto the deep samples of the same render.
//
// Per pixel and per alpha group (A with the colour channels premultiplied by it, or AR/AG/AB...),
// each sample i has, in the exact flatten of the pixel (box filter over its 64 subpixels, with
// masks, overlaps and mattes; pixel_shares.h), an alpha contribution s_i (they sum to the
// flattened alpha F) and a colour transfer t_i (the flattened colour per unit of its own
// premultiplied colour). For each colour channel the beauty has (same name), with beauty value C:
// - Distribution::Alpha (default, DeepRecolor): the colour is shared by alpha contribution,
//   c_i = (C / F) * s_i / t_i. Composited "over", s_i / t_i is the sample's own alpha, so every
//   sample gets the beauty's unpremultiplied colour C / F premultiplied by its alpha. A sample that
//   is hidden (t_i = 0) gets (C / F) * a_i. Where F = 0 but samples emit (alpha-0 samples), the
//   colour is shared equally per unit of transfer; where no sample shows, the colour is lost
//   (counted).
// - Distribution::Color: each sample's colour is scaled by C / D, D the deep pixel's own flattened
//   colour, so relative colours between samples are kept; a channel where D already equals C (to
//   float rounding) is left untouched, and where D = 0 it falls back to Alpha.
// Either way, flattening the result gives the beauty's colour (to rounding, and exactly the
// beauty's colour wherever some sample shows). Recolouring with the image's own flatten changes
// no sample with Color, and none whose pixel has one colour with Alpha.
//
// targetAlpha: each alpha group whose alpha channel the beauty has is first rescaled so that the
// flattened alpha equals the beauty's (clamped to [0, 1]): every non-matte sample's alpha becomes
// a(t) = t a for t <= 1 (less alpha) or 1 - (1 - a)^t for t >= 1 (more: optical depth scaled by t,
// so alpha stays below 1), one t per pixel and group, found by safeguarded root finding on the
// exact flatten (to 1e-7). Colour channels that the beauty does not recolour keep their
// unpremultiplied colour (scaled by a'/a). A solved alpha that would round to 1 is stored just
// below 1 (a log sample of alpha 1 is a point at its front, not the limit of a thick volume). A
// target the samples cannot reach (uncovered subpixels, mattes in front, no alpha at all) is
// approached as far as possible; pixels ending more than 1e-6 from their target are counted.
//
// Channels: the deep image's channels, plus the beauty's colour channels it lacks (FLOAT, paired
// with their alpha by OpenEXR naming). Recoloured channels and rescaled alphas are stored as
// FLOAT (rebuilt values are not half values). Z, ZBack, the beauty's alpha channels (without
// targetAlpha) and beauty channels named like a deep UINT channel are not used. Pixels are matched
// by (x, y); outside the beauty's data window the beauty is transparent black. Masks, flags,
// depths, ids and sample order are kept; a sample's colour is changed only in the channels the
// beauty has. Multithreaded over pixels; identical bits for any thread count.
#pragma once

#include <deep/deep_image.h>
#include <deep/flat_image.h>
#include <deep/work_limits.h>

#include <cstddef>

namespace deep {

enum class RecolorDistribution { Alpha, Color };

struct RecolorOptions {
    bool targetAlpha = false;
    RecolorDistribution distribution = RecolorDistribution::Alpha;
    int threads = 0; ///< 0 = all cores
    /// Per-pixel bounds (work_limits.h): pieces = samples times subpixel groups, checked before
    /// compositing; steps = the kernel's steps over every flatten of the pixel (targetAlpha's
    /// solver flattens it up to ~100 times). A pixel over either makes recolor throw Error.
    WorkLimits limits;
};

struct RecolorStats {
    std::size_t lostPixels = 0;     ///< beauty colour where no deep sample shows (not placed)
    std::size_t unreachedAlpha = 0; ///< targetAlpha: pixels left more than 1e-6 from the target
};

/// Throws Error when a colour channel to recolour has no alpha channel in the deep image, or when
/// a pixel is over `limits` ("recolor: pixel (x, y): N samples overlap and ...").
DeepImage recolor(const DeepImage& deep, const FlatImage& beauty,
                  const RecolorOptions& options = {}, RecolorStats* stats = nullptr);

} // namespace deep
