// Shared by the libFuzzer targets: one core, no warnings on stderr, and a per-process scratch file
// (libdeep reads files by path, so each input is written to a file before it is read; the folder
// is $DEEP_FUZZ_SCRATCH, default /dev/shm). The checks themselves are in
// tests/support/fuzz_cases.h, shared with the gtest that replays tests/corpus/.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace deepfuzz {

/// TBB to one thread, the library's warning handler silenced. Idempotent.
void setUp();

/// A scratch path of this process (`slot` picks one of a few names).
std::string scratchPath(int slot);

/// Writes the input to scratchPath(slot) and returns the path.
std::string writeScratch(const std::uint8_t* data, std::size_t size, int slot = 0);

/// Aborts with the message when it is not empty: libFuzzer reports the input as a crash.
void require(const std::string& brokenInvariant);

} // namespace deepfuzz
