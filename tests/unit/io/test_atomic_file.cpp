#include <gtest/gtest.h>

#include <fstream>
#include <stdexcept>

#include "lbdem/io/atomic_file.hpp"
#include "temp_dir.hpp"

namespace lbdem::io {
namespace {

using test::read_text;
using test::TempDir;

TEST(AtomicFile, WritesContentAndLeavesNoTemporary) {
  TempDir dir("atomic");
  const auto p = dir / "a.txt";
  write_atomically(p, "hello\n");
  EXPECT_EQ(read_text(p), "hello\n");
  write_atomically(p, std::string(100000, 'x'));
  EXPECT_EQ(read_text(p), std::string(100000, 'x'));
  EXPECT_EQ(dir.temporaries(), 0);
}

TEST(AtomicFile, EmptyContent) {
  TempDir dir("atomic");
  const auto p = dir / "empty.txt";
  write_atomically(p, "");
  EXPECT_TRUE(std::filesystem::exists(p));
  EXPECT_EQ(std::filesystem::file_size(p), 0u);
}

TEST(AtomicFile, WriterThatThrowsKeepsPreviousContent) {
  TempDir dir("atomic");
  const auto p = dir / "b.txt";
  write_atomically(p, "previous");
  EXPECT_THROW(write_atomically(p,
                                [](const std::filesystem::path& tmp) {
                                  std::ofstream(tmp) << "half writ";
                                  throw std::runtime_error("crash in the middle");
                                }),
               std::runtime_error);
  EXPECT_EQ(read_text(p), "previous");
  EXPECT_EQ(dir.temporaries(), 0);
}

TEST(AtomicFile, CallbackWriterIsRenamedIntoPlace) {
  TempDir dir("atomic");
  const auto p = dir / "c.txt";
  std::filesystem::path seen;
  write_atomically(p, [&](const std::filesystem::path& tmp) {
    seen = tmp;
    std::ofstream(tmp) << "from callback";
  });
  EXPECT_EQ(read_text(p), "from callback");
  EXPECT_EQ(seen.parent_path(), dir.path());
  EXPECT_EQ(seen.filename().string().rfind(".c.txt.tmp.", 0), 0u) << seen;
  EXPECT_EQ(dir.temporaries(), 0);
}

TEST(AtomicFile, WriterThatProducesNothingIsAnError) {
  TempDir dir("atomic");
  EXPECT_THROW(write_atomically(dir / "d.txt", [](const std::filesystem::path&) {}),
               std::runtime_error);
  EXPECT_FALSE(std::filesystem::exists(dir / "d.txt"));
}

TEST(AtomicFile, MissingFolderNamesPathAndReason) {
  TempDir dir("atomic");
  const auto p = dir / "no_such_folder" / "e.txt";
  try {
    write_atomically(p, "x");
    FAIL() << "expected an exception";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(p.string()), std::string::npos) << what;
    EXPECT_NE(what.find("No such file or directory"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace lbdem::io
