// Internal: some rows of a deep image as an image of their own.
#pragma once

#include <deep/deep_image.h>

namespace deep::detail {

/// The same channel names and types, in the same order.
bool sameChannels(const std::vector<Channel>& a, const std::vector<Channel>& b);

/// Gives `to` the channels (keeping its arrays when they already match), display window, header
/// and flags of `from`; its data window and samples are the caller's to set.
void takeShape(const DeepImage& from, DeepImage& to);

/// Makes `to` the rows [y0, y1] of `from` (inside its data window): the same channels, header and
/// flags, and the samples of those rows (contiguous in every per-sample array, so copied as runs).
/// `to` keeps its buffers (DeepImage::resetForOverwrite).
void copyRows(const DeepImage& from, int y0, int y1, DeepImage& to);

} // namespace deep::detail
