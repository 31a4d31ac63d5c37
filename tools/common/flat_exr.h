// Flat EXR reading and writing through OpenEXR directly (no OpenImageIO), and the size limits
// every flat reader applies. Internal to tools/common: the tools call flat_input.h/flat_output.h.
#pragma once

#include <deep/flat_image.h>

#include <string>
#include <vector>

namespace deeptools {

/// True when the file starts with the OpenEXR magic number.
bool isExrFile(const std::string& path);

/// Reads part 0 of a flat EXR: every channel as a float plane, in OpenImageIO's order (by layer;
/// R, G, B, A, Z first within a layer), the data and display windows. Refuses damaged files
/// (missing chunks, a header claiming more pixels than the file can hold), deep parts and
/// sub-sampled channels. UINT channels are scaled to [0, 1] as OpenImageIO does. Throws
/// deep::Error naming the file.
deep::FlatImage readFlatExr(const std::string& path);

/// Writes `image` as a single-part scanline EXR with ZIP compression, keeping the windows and
/// channel names; float channels, or half when `half` (a Z channel stays float). Throws
/// deep::Error naming the file.
void writeFlatExr(const std::string& path, const deep::FlatImage& image, bool half);

/// An all-zero image of that layout, after the size limits (at most 2^30 pixels and 2^32
/// values). Throws deep::Error naming `path` when too large or out of memory.
deep::FlatImage newFlatImage(const std::string& path, const deep::Box2i& dataWindow,
                             const deep::Box2i& displayWindow, std::vector<std::string> names);

} // namespace deeptools
