// The one way the host programs write files: whole or not at all, never
// over anything but their targets, and nothing left behind by a failure or
// an interrupt.
//
// A Transaction stages every output of a command beside its target under a
// unique name, and renames them all into place only when all are written.
// If a rename fails, the targets already replaced get their old versions
// back. The names it uses beside a target T, each with the writing process's
// id and a random tag, are recognisable:
//
//   .T.adp-new-<pid>-<tag>   the new T being written (a file, or a folder
//                            that holds a .adp-staging marker until commit)
//   .T.adp-old-<pid>-<tag>   the T being replaced, kept until every target
//                            of the commit is in place
//   .T.adp-lock              the lock of T while one process writes it
//                            (TargetLock; a folder output holds one)
//
// Whatever a SIGKILL or a power cut leaves there is put right by the next
// transaction into the same place (recover). SIGINT, SIGTERM and SIGHUP
// remove every open transaction's files first (install_signal_cleanup).
#pragma once

#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace adp::files {

namespace fs = std::filesystem;

// Puts right what a process that no longer runs left beside target: its
// "new" entries are removed (a folder only if it still holds its staging
// marker), and so are its "old" ones, except that an old T is renamed back
// to T where T is missing (the process died between the two renames).
// Returns how many entries it handled.
int recover(const fs::path& target);

class Transaction {
 public:
  Transaction();
  // Without a commit: removes every temporary and every folder it created.
  ~Transaction();
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;

  // Stages the whole new content of the file target: written now, in full
  // and flushed, to a unique temporary beside it (with the mode of the file
  // it will replace, if any). Throws std::runtime_error naming the target
  // and the OS reason; the temporary is gone then.
  void write(const fs::path& target, std::string_view bytes);
  // Stages a new folder for target: an empty unique folder beside it, for
  // the caller to fill (write_new_file) before the commit.
  fs::path stage_folder(const fs::path& target);
  // Creates the missing folders above target; a rollback removes the ones
  // it made (if they are still empty).
  void make_parent_folders(const fs::path& target);

  // Renames every staged entry over its target. If one fails, the targets
  // replaced so far get their old versions back and it throws naming the
  // target and the OS reason. After the last rename, the old versions are
  // removed. A second commit, or a commit of nothing, does nothing.
  void commit();

  // The rollback of the destructor, also used by the signal cleanup;
  // requires the registry lock. Returns whether anything was staged.
  bool rollback_locked() noexcept;

 private:
  struct Entry {
    fs::path target, temp, old;
    bool folder = false;
    bool old_moved = false;   // target renamed to old (a folder, or a file where link() failed)
    bool old_linked = false;  // old is a hard link to the replaced file
    bool installed = false;   // temp renamed to target
  };
  void restore_locked(std::size_t count) noexcept;

  std::vector<Entry> entries_;
  std::vector<fs::path> made_folders_;
  bool done_ = false;
};

// Writes bytes to a new file at path (which must not exist yet), in full
// and flushed to disk: for the files inside a staged folder. Throws
// std::runtime_error naming the path and the OS reason.
void write_new_file(const fs::path& path, std::string_view bytes);

// Only one process at a time writes a target: a lock file beside it
// (.T.adp-lock, created if missing, removed with the lock). A lock left by a
// process that is gone is taken over. Throws std::runtime_error naming the
// process that holds it.
// The longest name, in bytes, that a file or folder `target` may have for
// a transaction to replace it and a lock to guard it: the file system's
// name limit there (NAME_MAX) less what the temporary siblings add
// (".T.adp-new-<pid>-<16 hex>"). A longer name would fail only at the
// write, after the work.
std::size_t longest_name(const std::filesystem::path& target);

class TargetLock {
 public:
  explicit TargetLock(const fs::path& target);
  ~TargetLock();
  TargetLock(const TargetLock&) = delete;
  TargetLock& operator=(const TargetLock&) = delete;
  void release_locked() noexcept;  // requires the registry lock

 private:
  fs::path path_;
  int fd_ = -1;
};

// The whole content of the regular file path, refused (std::runtime_error
// naming the file as `what`) when it cannot be opened, is a folder, a device,
// a FIFO or a socket, or holds more than limit bytes (the message gives its
// size, the limit, and then `hint`, say how to raise it).
std::string read_file(const fs::path& path, std::uint64_t limit, const std::string& what, const std::string& hint);
// The same checks without reading: the size of the regular file path.
std::uint64_t check_input_file(const fs::path& path, std::uint64_t limit, const std::string& what,
                               const std::string& hint);
// The first up to `count` bytes of path ("" if it cannot be read).
std::string read_head(const fs::path& path, std::size_t count);

// "2.5 MB", "812 kB", "31 B": a size as a person reads it.
std::string size_text(std::uint64_t bytes);

// 64-bit FNV-1a of bytes, continuing from h.
std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h = 14695981039346656037ull);
std::string hex64(std::uint64_t v);  // 16 lower-case hex digits

// SIGINT, SIGTERM and SIGHUP from now on: the running child (set_running_child)
// is stopped, every open transaction is rolled back and every target lock
// released, before_exit(signal, removed) runs (say, to print one line;
// removed: some staged output was thrown away), and the process dies of the
// signal. Call at the start of main, before any thread is started: it
// blocks the three signals and takes them on a thread of its own, so the
// cleanup runs as ordinary code, never inside a signal handler.
void install_signal_cleanup(void (*before_exit)(int signal, bool removed));
// From now on the first of those signals only sets *flag (a verb that ends
// cleanly on request, such as adp monitor, then writes its outputs whole); a
// second one does the cleanup above. nullptr restores the default.
void stop_softly(std::atomic<bool>* flag) noexcept;
// True once a signal is being handled: the main thread must then print
// nothing more and leave the exit to the cleanup (wait_for_cleanup).
bool stopping() noexcept;
// Never returns: waits for the signal cleanup to end the process.
[[noreturn]] void wait_for_cleanup() noexcept;
// The child process a signal must stop before the cleanup (0: none).
void set_running_child(long pid) noexcept;
// The signals install_signal_cleanup takes over, for a child to reset.
std::vector<int> cleanup_signals();

}  // namespace adp::files
