// Internal: some rows of a deep image as an image of their own.
#pragma once

#include <deep/deep_image.h>

namespace deep::detail {

/// Makes `to` the rows [y0, y1] of `from` (inside its data window): the same channels, header and
/// flags, and the samples of those rows (contiguous in every per-sample array, so copied as runs).
/// `to` keeps its buffers (DeepImage::resetForOverwrite).
void copyRows(const DeepImage& from, int y0, int y1, DeepImage& to);

} // namespace deep::detail
