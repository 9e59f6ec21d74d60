#pragma once
// Output files are written to a temporary sibling and renamed into place, so that a failed or
// interrupted run never leaves a half-written file where a good one used to be.

#include <filesystem>
#include <functional>
#include <optional>
#include <ostream>
#include <string>

namespace supervins {

/// Calls `write` with a stream to a temporary file next to `path`, then renames it to `path`.
/// Creates missing parent folders. Throws InputError naming `path` and the system's reason on
/// any failure.
void writeFileAtomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write);

/// Why writeFileAtomically(path) would fail, found before any work is done, or nothing when it
/// can succeed: `path` is a folder or another non-regular file (a device, a socket), a component
/// of its folder is a file, or the nearest existing folder on the way cannot be written (checked
/// by creating and removing a probe file there, which sees permissions, read-only mounts and
/// full disks alike). Missing folders are fine: writeFileAtomically creates them. Creates
/// nothing that stays.
std::optional<std::string> outputPathProblem(const std::filesystem::path& path);

/// Throws InputError("<what> <path>: <problem>") when outputPathProblem(path) finds one, e.g.
/// checkWritableOutput(args.out, "--out") before a run that ends by writing it.
void checkWritableOutput(const std::filesystem::path& path, const std::string& what);

/// The same for an output folder that a command fills with files (`supervins sim --out`): it
/// may exist (as a folder) or be created.
std::optional<std::string> outputFolderProblem(const std::filesystem::path& folder);

}  // namespace supervins
