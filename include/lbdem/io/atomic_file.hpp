// Every output file is written to a temporary name in the same folder and renamed into
// place, so a crash never leaves a half-written file and earlier output stays intact.
#pragma once
#include <filesystem>
#include <functional>
#include <string_view>

namespace lbdem::io {

/// Write `content` to `path` atomically (tmp file + fsync + rename).
void write_atomically(const std::filesystem::path& path, std::string_view content);
/// Let `writer` produce the file at the temporary path it is given, then rename to `path`.
void write_atomically(const std::filesystem::path& path,
                      const std::function<void(const std::filesystem::path& tmp)>& writer);

}  // namespace lbdem::io
