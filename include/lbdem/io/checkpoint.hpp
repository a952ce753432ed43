// HDF5 checkpoint files (design.md: "HDF5 checkpoints"): one io::State per file, one dataset per
// entry ("fluid/f" → group fluid, dataset f), each with a checksum attribute; the file carries
// its format version and the lbdem version as root attributes. Written to `<file>.tmp`, flushed,
// closed, fsynced and renamed, so a crash while writing never destroys the previous checkpoint.
#pragma once
#include <cstdint>
#include <filesystem>
#include <string>

#include "lbdem/io/state.hpp"

namespace lbdem::io {

/// Layout version of the file (root attribute "format_version"). A file of another version is
/// refused: bump it whenever an entry changes meaning, so old files are never misread.
inline constexpr std::int64_t kCheckpointFormat = 1;

/// Write `s` to `path` atomically: `<path>.tmp`, flush + close, fsync, rename, fsync the folder.
/// Throws std::runtime_error naming the file when it cannot be written (the previous file at
/// `path`, if any, is left as it was).
void write_checkpoint(const std::filesystem::path& path, const State& s);

/// Read every entry of a checkpoint. Throws StateError naming the file and what is wrong: not
/// there, not HDF5 or truncated, another format version, an entry whose checksum or type does
/// not match (corrupt).
State read_checkpoint(const std::filesystem::path& path);

/// Format version and lbdem version of a checkpoint without reading its entries.
struct CheckpointInfo {
  std::int64_t format_version = 0;
  std::string lbdem_version;
};
CheckpointInfo checkpoint_info(const std::filesystem::path& path);

/// 64-bit checksum of a byte range (the per-entry "checksum" attribute; also used for the deck
/// fingerprint). Not cryptographic: it catches corruption, not tampering.
std::uint64_t checksum64(const void* data, std::size_t bytes, std::uint64_t seed = 0);

}  // namespace lbdem::io
