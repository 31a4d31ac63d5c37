// The first step of defocus(): samples of one pixel whose circles of confusion are nearly the
// same move together through the lens, so the nearer keeps hiding the farther (a card's back face
// stays behind its front face); scattered apart, the back face would come out as an independent
// layer and add alpha behind the front's blurred edge. Such stacks are composited front to back
// per subpixel into single samples before scattering. Internal to the library.
#pragma once

#include <deep/defocus.h>

#include <cstdint>
#include <string>
#include <vector>

namespace deep::detail {

/// Replaces every run of samples of a pixel that are strictly behind one another in depth where
/// their masks meet (defocus_stacks.cpp says when disjoint ones may overlap), have the same flags
/// (not matte) and signed CoC scales within `tolerancePx` of the run's first by
/// their front-to-back composite, one sample per group of subpixels the same samples cover
/// (depth from the first to the last sample still visible). Other samples are copied. `cut` gets
/// one byte a sample of `out`: 1 where it came from a run of more than one id (`idChannel`, when
/// the image has it), whose composite holds only what is visible of each surface, so that its
/// pieces must add up with those of the other surfaces instead of compositing over them
/// (defocus.cpp, buildPixel). Returns the number of input samples that were merged in rows
/// [countFrom, countTo) of the image (0 = its first row).
std::uint64_t lockStacks(const DeepImage& image, const DefocusCamera& camera, double tolerancePx,
                         const std::string& idChannel, int threads, DeepImage& out,
                         std::vector<std::uint8_t>& cut, std::size_t countFrom = 0,
                         std::size_t countTo = SIZE_MAX);

} // namespace deep::detail
