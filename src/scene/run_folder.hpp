// The run folder and the process's limits (run_folder.cpp): which checkpoint names are safe,
// the leftovers of killed runs and of other runs, and the memory this process may use.
// Private to lbdem_scene.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

namespace lbdem::scene::detail {

/// Why `name` cannot be output.checkpoint_file, or "": it must be a plain file name (no
/// folder, not "." or ".."), end in ".h5", and not be a name the run writes itself (run.json,
/// series.csv, run.pvd, deck.resolved.toml, the analysis tables, frame files).
std::string checkpoint_name_problem(const std::string& name);

/// Is `name` a file lbdem writes into a run folder (frames, tables, run.json, ...)?
bool is_run_output(const std::string& name);

/// Remove the temporary files of atomic writes (".NAME.tmp.PID", "NAME.h5.tmp") that a killed
/// process left in `dir`; the live processes' are kept. Returns the names removed.
std::vector<std::string> remove_stale_temporaries(const std::filesystem::path& dir);

/// Holds a run folder for one run: an advisory lock (flock) on DIR/.lbdem.lock, with the pid in
/// it, released when the run ends (the object goes) or the process dies (the kernel drops it,
/// so a killed run never leaves the folder locked). The constructor throws RefusedError naming
/// the folder and the other run's pid when another run holds it: two runs writing one folder
/// would interleave their tables and overwrite each other's checkpoints.
class FolderLock {
 public:
  explicit FolderLock(const std::filesystem::path& dir);
  ~FolderLock();
  FolderLock(const FolderLock&) = delete;
  FolderLock& operator=(const FolderLock&) = delete;

 private:
  int fd_ = -1;
};

/// Does `dir` hold the run.json of an lbdem run (an earlier run, before this one writes its own)?
bool holds_lbdem_run(const std::filesystem::path& dir);

/// Remove the run outputs in `dir` (frames, tables, run.pvd, series.csv) that this run will not
/// list: frames not in `keep` and tables not in `keep`. Only for a folder that holds_lbdem_run()
/// (never a user's own files of those names). Checkpoints, run.json and files lbdem does not
/// write are left. Returns the names removed.
std::vector<std::string> remove_other_outputs(const std::filesystem::path& dir,
                                              const std::vector<std::string>& keep);

/// The memory this process may use, bytes: the least of physical memory, the cgroup limit and
/// RLIMIT_AS / RLIMIT_DATA; `what` says which limit it is. 0 when none can be read.
double memory_limit(std::string* what);

}  // namespace lbdem::scene::detail
