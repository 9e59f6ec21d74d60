#pragma once
// Output files are written to a temporary sibling and renamed into place, so that a failed or
// interrupted run never leaves a half-written file where a good one used to be.

#include <filesystem>
#include <functional>
#include <ostream>

namespace supervins {

/// Calls `write` with a stream to a temporary file next to `path`, then renames it to `path`.
/// Creates missing parent folders. Throws InputError naming `path` on any failure.
void writeFileAtomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

}  // namespace supervins
