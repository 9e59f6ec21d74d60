#pragma once
// Checking an output path before the work that fills it: a report asked for at the end of a
// ten-minute run must not fail at the end because its folder cannot be written.

#include <filesystem>
#include <string>

namespace supervins {

/// Throws InputError naming `path` (and `option`, e.g. "--report") unless a file can be written
/// there as writeFileAtomically writes it: `path` is not a folder, and the nearest existing
/// folder above it (missing folders are created when writing) accepts a new file, which is
/// tried with a temporary file that is removed again. Creates nothing that stays.
void checkOutputWritable(const std::filesystem::path& path, const std::string& option);

}  // namespace supervins
