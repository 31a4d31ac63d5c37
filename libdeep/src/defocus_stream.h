// Internal: defocus() a block of rows at a time, for the streamed defocus (stream_ops.h).
#pragma once

#include <deep/defocus.h>

namespace deep::detail {

/// defocus() of `image` with output rows [outY0, outY1] only (absolute rows; `image` holds them and
/// the rows within defocusReachRows() of them, clipped to the file). Those rows have the bits the
/// whole image's defocus gives them; `stats` counts the input samples of rows [countY0, countY1].
DeepImage defocusRows(const DeepImage& image, const DefocusCamera& camera,
                      const DefocusOptions& options, int outY0, int outY1, int countY0, int countY1,
                      DefocusStats& stats);

/// Rows above and below an output row that its defocus can read (the largest footprint's reach).
int defocusReachRows(const DefocusOptions& options);

} // namespace deep::detail
