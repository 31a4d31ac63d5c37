// Internal: a structural check of an OpenEXR file's headers and chunk offset tables against the
// file's size, made before OpenEXR's C++ API parses it. OpenEXR 3.1 allocates what a header
// claims before reading it (an attribute of any size, a preview image of any dimensions, an
// offset table of any length), so a few hundred hostile bytes could ask for gigabytes; here every
// such claim must fit in the bytes the file has.
#pragma once

#include <string>

namespace deep::detail {

/// Throws Error ("path: reason") when `path` is not a regular file (a folder, pipe or device),
/// or when the file's headers or offset tables claim more bytes than
/// the file holds, or are malformed in a way OpenEXR would trip over. Reads only the headers and
/// never allocates more than the file's header bytes. A file that is not an OpenEXR file at all
/// (wrong magic number) is left to OpenEXR, which names the problem itself.
void prescanExrFile(const std::string& path);

} // namespace deep::detail
