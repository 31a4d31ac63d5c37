// Internal: flatten() for some rows of an image, into an image that holds more rows (the streamed
// flatten of stream_ops.h, one block of rows at a time, and flatten() itself, all rows at once).
#pragma once

#include <deep/flatten.h>

namespace deep::detail {

/// Flattens rows [firstRow, lastRow] of `image` (absolute rows of its data window) into the same
/// rows of `out`, whose data window must span the image's columns and those rows, with the
/// channels flattenChannelNames() gives. Rows of `image` outside them are flattened only as
/// neighbours of a filter wider than a pixel (so a block read with the filter's reach above and
/// below gives the bits the whole image gives). Adds what it repaired in the output rows to
/// `*stats` (or warns, without stats); progress counts output rows.
void flattenRows(const DeepImage& image, const FlattenOptions& options, int firstRow, int lastRow,
                 FlatImage& out, FlattenStats* stats);

/// Rows above and below a pixel that its filtered value reads (0 for the box filter).
int filterReachRows(const FlattenOptions& options);

} // namespace deep::detail
