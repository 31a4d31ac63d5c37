// Nothing is lost: outputs are written to a temporary file in the target folder and renamed into
// place, an existing output is kept unless --force, and an input is never the output.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace deeptools {

/// Checks that `output` may be written: it is not one of `inputs` (same file, even through
/// another path), and it does not exist unless `force`. Throws deep::Error otherwise.
void checkOutput(const std::string& output, const std::vector<std::string>& inputs, bool force);

/// Calls write(tempPath) with a fresh temporary path beside `output` (same folder, same extension
/// so format detection still works), then renames it onto `output`. On any failure the temporary
/// file is removed and the error rethrown; `output` is then untouched.
void writeAtomically(const std::string& output, const std::function<void(const std::string&)>& write);

} // namespace deeptools
