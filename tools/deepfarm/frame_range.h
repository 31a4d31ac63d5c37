// How frames are named on the command line: a range of frame numbers (--frames) and a printf
// pattern of scene files (shot.%04d.json) expanded for each of them.
#pragma once

#include <string>
#include <vector>

namespace deepfarm {

/// "A-B" or "A" (frame numbers >= 0, at most 100000 of them) as the list of numbers; anything
/// else throws deep::Error naming --frames.
std::vector<int> parseFrameRange(const std::string& s);

/// True when `s` holds a printf conversion (a % that is not part of "%%", a literal %).
bool isPattern(const std::string& s);

/// The pattern with its one conversion (%d, %Nd or %0Nd) replaced by `frame` and each "%%" by %;
/// any other conversion, or a second one, throws deep::Error naming the pattern.
std::string expandPattern(const std::string& pattern, int frame);

} // namespace deepfarm
