// Reading a scene from JSON (the format is documented in docs/renderer.md).
//
// The check is strict: an unknown field, a wrong type or an out-of-range value is an error
// naming the file and the field's path, e.g. "scene.json: objects[2].transform.scale: expected
// a number or an array of 3 numbers". Mesh files are checked for existence here, loaded later.
#pragma once

#include "scene.h"

#include <string>

namespace render {

/// Parses `text` as a scene; `path` names it in errors and resolves relative mesh paths.
/// Throws deep::Error.
Scene parseScene(const std::string& text, const std::string& path);

/// Reads and parses the file at `path`. Throws deep::Error.
Scene loadScene(const std::string& path);

} // namespace render
