// Output files: written atomically, and checked for writability before any work is done, with
// messages that give the real reason.

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "supervins/common/error.h"
#include "supervins/io/atomic_file.h"
#include "support/check_list.h"
#include "support/test_support.h"

namespace supervins {
namespace {

namespace fs = std::filesystem;

// The message of the InputError writeFileAtomically throws for `path`, or "" when it succeeds.
std::string writeError(const fs::path& path) {
  try {
    writeFileAtomically(path, [](std::ostream& out) { out << "x\n"; });
  } catch (const InputError& e) {
    return e.what();
  }
  return {};
}

// A folder nothing can be created in, even by root (sysfs refuses new files), or nothing.
std::optional<fs::path> unwritableFolder() {
  std::error_code ec;
  if (fs::is_directory("/sys", ec) && outputPathProblem("/sys/supervins-probe.txt")) return fs::path("/sys");
  return std::nullopt;
}

// How many entries `dir` holds (probe files must not stay behind).
std::size_t entries(const fs::path& dir) {
  std::size_t n = 0;
  for ([[maybe_unused]] const auto& entry : fs::directory_iterator(dir)) ++n;
  return n;
}

TEST(AtomicFile, WritingOverAFolderSaysSo) {
  const auto dir = test::scratchDir("atomic_folder");
  fs::create_directories(dir / "taken");
  const std::string message = writeError(dir / "taken");
  // It used to get as far as the rename and report "cannot move the written file into place:
  // Success" (the clean-up's error code overwrote the rename's).
  EXPECT_NE(message.find("is a folder"), std::string::npos) << message;
  EXPECT_EQ(message.find("Success"), std::string::npos) << message;
  EXPECT_NE(message.find((dir / "taken").string()), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(dir / "taken.tmp"));
}

TEST(AtomicFile, OutputPathProblemsAreFoundBeforeWriting) {
  const auto dir = test::scratchDir("atomic_check");
  test::writeText(dir / "file.txt", "x");
  fs::create_directories(dir / "folder");
  const std::size_t before = entries(dir);
  test::CheckList checks;
  const auto problem = [](const fs::path& p) { return outputPathProblem(p).value_or(""); };
  const auto names = [&](const fs::path& p, const std::string& needle) {
    const std::string found = problem(p);
    checks.expect(found.find(needle) != std::string::npos,
                  p.string() + ": expected a problem with '" + needle + "', found '" + found + "'");
  };
  // Fine: a new file, an existing one, one in folders still to be created (writeFileAtomically
  // creates them), a relative name.
  for (const fs::path& ok : {dir / "new.tum", dir / "file.txt", dir / "a" / "b" / "new.tum", fs::path("new.tum")})
    checks.expect(!outputPathProblem(ok), ok.string() + ": unexpected problem '" + problem(ok) + "'");
  names(dir / "folder", "is a folder");
  names(dir / "folder" / "", "expected a file name");
  names(dir / "file.txt" / "new.tum", "file.txt is a file, not a folder");
  names(dir / "file.txt" / "a" / "new.tum", "file.txt is a file, not a folder");
  names("", "no file name");
  names("/dev/null", "not a regular file");
  if (const auto sys = unwritableFolder()) {
    names(*sys / "out.tum", "cannot create files in folder /sys");
    names(*sys / "missing" / "out.tum", "cannot create files in folder /sys");
  }
  // Nothing was created: no folders for the missing parents, no probe files left.
  checks.expect(!fs::exists(dir / "a"), "the check created the missing folder");
  checks.expect(entries(dir) == before, "the check left files behind");
  EXPECT_TRUE(checks.result());

  try {
    checkWritableOutput(dir / "folder", "--out");
    ADD_FAILURE() << "no error for a folder";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("--out " + (dir / "folder").string() + ": is a folder"), std::string::npos)
        << e.what();
  }
}

TEST(AtomicFile, OutputFolderProblems) {
  const auto dir = test::scratchDir("atomic_folder_check");
  test::writeText(dir / "file.txt", "x");
  EXPECT_FALSE(outputFolderProblem(dir));
  EXPECT_FALSE(outputFolderProblem(dir / "new" / "deeper"));
  EXPECT_FALSE(fs::exists(dir / "new"));
  EXPECT_NE(outputFolderProblem(dir / "file.txt").value_or("").find("is a file"), std::string::npos);
  EXPECT_NE(outputFolderProblem(dir / "file.txt" / "sub").value_or("").find("is a file, not a folder"),
            std::string::npos);
  if (const auto sys = unwritableFolder()) {
    EXPECT_NE(outputFolderProblem(*sys / "seq").value_or("").find("cannot create files"), std::string::npos);
  }
}

}  // namespace
}  // namespace supervins
