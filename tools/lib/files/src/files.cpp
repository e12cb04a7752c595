#include "adp/files/files.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <mutex>
#include <set>
#include <stdexcept>
#include <thread>

namespace adp::files {

namespace {

// Every open transaction and lock, for the signal cleanup. Never destroyed:
// the cleanup thread may use it while the process exits.
struct Registry {
  std::mutex m;
  std::set<Transaction*> transactions;
  std::set<TargetLock*> locks;
};

Registry& registry() {
  static Registry* r = new Registry;
  return *r;
}

std::atomic<long> g_child{0};
std::atomic<bool> g_stopping{false};
std::vector<int> g_cleanup_signals;

std::string os_reason(int err) { return std::strerror(err); }

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

std::string random_tag() {
  unsigned char b[8] = {};
  std::size_t got = 0;
  while (got < sizeof b) {
    const ssize_t r = getrandom(b + got, sizeof b - got, 0);
    if (r > 0) {
      got += static_cast<std::size_t>(r);
    } else if (r < 0 && errno != EINTR) {
      // No entropy source: the clock and a counter still make the name unique per process.
      static std::atomic<std::uint64_t> counter{0};
      const std::uint64_t v =
          static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count()) ^ (counter++ << 48);
      std::memcpy(b, &v, sizeof b);
      break;
    }
  }
  std::uint64_t v = 0;
  std::memcpy(&v, b, sizeof v);
  return hex64(v);
}

std::string base_name(const fs::path& target) { return target.filename().string(); }

fs::path parent_of(const fs::path& target) {
  const fs::path p = target.parent_path();
  return p.empty() ? fs::path(".") : p;
}

// .T.adp-<kind>-<pid>-<tag>
fs::path sibling(const fs::path& target, const char* kind) {
  return parent_of(target) /
         ("." + base_name(target) + ".adp-" + kind + "-" + std::to_string(::getpid()) + "-" + random_tag());
}

}  // namespace

std::size_t longest_name(const fs::path& target) {
  const long limit = ::pathconf(parent_of(target).c_str(), _PC_NAME_MAX);
  // '.' + ".adp-" + "new" + '-' + a pid of up to 10 digits + '-' + 16 hex
  constexpr std::size_t kAdded = 1 + 5 + 3 + 1 + 10 + 1 + 16;
  const std::size_t name_max = limit > 0 ? static_cast<std::size_t>(limit) : 255u;
  return name_max > kAdded ? name_max - kAdded : 0u;
}

namespace {

// entry is .<base>.adp-<kind>-<pid>-<16 hex>: its kind and pid.
bool parse_sibling(const std::string& entry, const std::string& base, std::string& kind, long& pid) {
  for (const char* k : {"new", "old"}) {
    const std::string prefix = "." + base + ".adp-" + k + "-";
    if (entry.size() <= prefix.size() || entry.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string rest = entry.substr(prefix.size());
    const auto dash = rest.find('-');
    if (dash == std::string::npos || dash == 0 || dash > 9) return false;
    const std::string digits = rest.substr(0, dash), tag = rest.substr(dash + 1);
    if (!std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) return false;
    if (tag.size() != 16 ||
        !std::all_of(tag.begin(), tag.end(), [](char c) { return (c >= '0' && c <= '9') || (c >= 'a' && c <= 'f'); }))
      return false;
    kind = k;
    pid = std::stol(digits);
    return true;
  }
  return false;
}

bool process_alive(long pid) {
  if (pid <= 0 || pid == static_cast<long>(::getpid())) return true;
  return ::kill(static_cast<pid_t>(pid), 0) == 0 || errno == EPERM;
}

bool lexists(const fs::path& p, struct stat* st = nullptr) {
  struct stat s;
  const bool ok = ::lstat(p.c_str(), &s) == 0;
  if (ok && st != nullptr) *st = s;
  return ok;
}

bool is_dir(const fs::path& p) {
  struct stat s;
  return lexists(p, &s) && S_ISDIR(s.st_mode);
}

void remove_tree(const fs::path& p) noexcept {
  std::error_code ec;
  fs::remove_all(p, ec);
}

bool write_all(int fd, std::string_view bytes) {
  const char* p = bytes.data();
  std::size_t left = bytes.size();
  while (left > 0) {
    const ssize_t w = ::write(fd, p, std::min<std::size_t>(left, 1u << 30));
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    p += w;
    left -= static_cast<std::size_t>(w);
  }
  return true;
}

void sync_folder(const fs::path& dir) noexcept {
  const int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

// Writes bytes to a new file (O_EXCL) at path with the given mode (or the
// default one), flushed to disk; on failure removes it and returns errno.
int write_exclusive(const fs::path& path, std::string_view bytes, const mode_t* mode) {
  const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
  if (fd < 0) return errno;
  bool ok = mode == nullptr || ::fchmod(fd, *mode) == 0;
  ok = ok && write_all(fd, bytes) && ::fsync(fd) == 0;
  int err = ok ? 0 : errno;
  if (::close(fd) != 0 && err == 0) err = errno;
  if (!ok && err == 0) err = EIO;
  if (err != 0) ::unlink(path.c_str());
  return err;
}

void stop_child() noexcept {
  const long pid = g_child.load();
  if (pid <= 0) return;
  ::kill(static_cast<pid_t>(pid), SIGTERM);
  for (int i = 0; i < 300; ++i) {
    siginfo_t info{};
    if (::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOHANG | WNOWAIT) != 0) return;  // reaped already
    if (info.si_pid == static_cast<pid_t>(pid)) return;
    ::usleep(10000);
  }
  ::kill(static_cast<pid_t>(pid), SIGKILL);
  siginfo_t info{};
  ::waitid(P_PID, static_cast<id_t>(pid), &info, WEXITED | WNOWAIT);
}

}  // namespace

std::string hex64(std::uint64_t v) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(v));
  return buf;
}

std::uint64_t fnv1a64(std::string_view bytes, std::uint64_t h) {
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 1099511628211ull;
  }
  return h;
}

std::string size_text(std::uint64_t bytes) {
  char buf[32];
  const double b = static_cast<double>(bytes);
  if (bytes < 1000) std::snprintf(buf, sizeof buf, "%llu B", static_cast<unsigned long long>(bytes));
  else if (b < 1e6) std::snprintf(buf, sizeof buf, "%.0f kB", b / 1e3);
  else if (b < 1e9) std::snprintf(buf, sizeof buf, "%.1f MB", b / 1e6);
  else std::snprintf(buf, sizeof buf, "%.1f GB", b / 1e9);
  return buf;
}

int recover(const fs::path& target) {
  const fs::path dir = parent_of(target);
  const std::string base = base_name(target);
  if (base.empty()) return 0;
  struct Left {
    fs::path path;
    std::string kind;
    fs::file_time_type time;
  };
  std::vector<Left> left;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::string kind;
    long pid = 0;
    const std::string name = it->path().filename().string();
    if (!parse_sibling(name, base, kind, pid) || process_alive(pid)) continue;
    std::error_code tec;
    left.push_back(Left{it->path(), kind, fs::last_write_time(it->path(), tec)});
  }
  // The newest old version first: it is the one to restore.
  std::sort(left.begin(), left.end(), [](const Left& a, const Left& b) { return a.time > b.time; });
  int handled = 0;
  for (const Left& l : left) {
    const bool folder = is_dir(l.path);
    if (l.kind == "new") {
      if (folder) {
        // A staged folder carries its marker; one killed between its mkdir
        // and the marker is still empty, and rmdir removes only that.
        if (lexists(l.path / ".adp-staging")) remove_tree(l.path);
        else if (::rmdir(l.path.c_str()) != 0) continue;  // not recognisably a staged folder: leave it
      } else {
        ::unlink(l.path.c_str());
      }
    } else if (!lexists(target)) {
      if (::rename(l.path.c_str(), target.c_str()) != 0) continue;
    } else if (folder) {
      remove_tree(l.path);
    } else {
      ::unlink(l.path.c_str());
    }
    ++handled;
  }
  return handled;
}

// ------------------------------------------------------------------ Transaction

Transaction::Transaction() {
  Registry& r = registry();
  std::lock_guard<std::mutex> g(r.m);
  r.transactions.insert(this);
}

Transaction::~Transaction() {
  Registry& r = registry();
  std::lock_guard<std::mutex> g(r.m);
  rollback_locked();
  r.transactions.erase(this);
}

void Transaction::write(const fs::path& target, std::string_view bytes) {
  std::lock_guard<std::mutex> g(registry().m);
  if (done_) throw std::logic_error("Transaction::write after commit");
  for (const Entry& e : entries_)
    if (e.target == target) throw std::logic_error("Transaction: " + quoted(target) + " staged twice");
  recover(target);
  Entry e;
  e.target = target;
  e.temp = sibling(target, "new");
  entries_.push_back(e);  // before the file exists, so a signal removes it
  struct stat st;
  mode_t mode = 0;
  const bool keep_mode = ::stat(target.c_str(), &st) == 0 && S_ISREG(st.st_mode);
  if (keep_mode) mode = st.st_mode & 07777;
  const int err = write_exclusive(e.temp, bytes, keep_mode ? &mode : nullptr);
  if (err != 0) {
    entries_.pop_back();
    throw std::runtime_error("cannot write " + quoted(target) + ": " + os_reason(err));
  }
}

fs::path Transaction::stage_folder(const fs::path& target) {
  std::lock_guard<std::mutex> g(registry().m);
  if (done_) throw std::logic_error("Transaction::stage_folder after commit");
  recover(target);
  Entry e;
  e.target = target;
  e.temp = sibling(target, "new");
  e.folder = true;
  entries_.push_back(e);
  if (::mkdir(e.temp.c_str(), 0777) != 0) {
    const int err = errno;
    entries_.pop_back();
    throw std::runtime_error("cannot create a folder in " + quoted(parent_of(target)) + ": " + os_reason(err));
  }
  const int err = write_exclusive(e.temp / ".adp-staging", "", nullptr);
  if (err != 0) {
    ::rmdir(e.temp.c_str());
    entries_.pop_back();
    throw std::runtime_error("cannot write in " + quoted(parent_of(target)) + ": " + os_reason(err));
  }
  return e.temp;
}

void Transaction::make_parent_folders(const fs::path& target) {
  std::lock_guard<std::mutex> g(registry().m);
  std::vector<fs::path> missing;
  for (fs::path p = target.parent_path(); !p.empty() && p != p.root_path() && !lexists(p); p = p.parent_path())
    missing.push_back(p);
  for (auto it = missing.rbegin(); it != missing.rend(); ++it) {
    if (::mkdir(it->c_str(), 0777) != 0) {
      if (errno == EEXIST) continue;
      throw std::runtime_error("cannot create the folder " + quoted(*it) + ": " + os_reason(errno));
    }
    made_folders_.push_back(*it);
  }
}

void Transaction::restore_locked(std::size_t count) noexcept {
  for (std::size_t k = count; k-- > 0;) {
    Entry& e = entries_[k];
    const bool had_old = e.old_linked || e.old_moved;
    if (e.installed) {
      if (had_old) {
        if (e.folder) {
          ::rename(e.target.c_str(), e.temp.c_str());  // the new folder back to its temporary name
          ::rename(e.old.c_str(), e.target.c_str());
        } else {
          ::rename(e.old.c_str(), e.target.c_str());  // the old file back over the new one, atomically
        }
      } else if (e.folder) {
        ::rename(e.target.c_str(), e.temp.c_str());
      } else {
        ::unlink(e.target.c_str());
      }
    } else if (e.old_moved) {
      ::rename(e.old.c_str(), e.target.c_str());
    } else if (e.old_linked) {
      ::unlink(e.old.c_str());
    }
    e.installed = e.old_linked = e.old_moved = false;
  }
}

bool Transaction::rollback_locked() noexcept {
  if (done_) return false;
  const bool staged = !entries_.empty();
  restore_locked(entries_.size());
  for (const Entry& e : entries_) {
    if (e.folder) remove_tree(e.temp);
    else ::unlink(e.temp.c_str());
  }
  for (auto it = made_folders_.rbegin(); it != made_folders_.rend(); ++it) ::rmdir(it->c_str());
  entries_.clear();
  made_folders_.clear();
  done_ = true;
  return staged;
}

void Transaction::commit() {
  std::lock_guard<std::mutex> g(registry().m);
  if (done_) return;
  for (std::size_t i = 0; i < entries_.size(); ++i) {
    Entry& e = entries_[i];
    if (e.folder) ::unlink((e.temp / ".adp-staging").c_str());
    struct stat st;
    if (lexists(e.target, &st)) {
      if (!e.folder && S_ISDIR(st.st_mode)) {  // a folder appeared where a file goes: never replace it
        const fs::path target = e.target;
        restore_locked(i);
        rollback_locked();
        throw std::runtime_error("cannot write " + quoted(target) + ": " + os_reason(EISDIR) +
                                 (i > 0 ? " (the outputs already replaced have their old versions back)" : ""));
      }
      e.old = sibling(e.target, "old");
      if (!e.folder && ::link(e.target.c_str(), e.old.c_str()) == 0) {
        e.old_linked = true;
      } else if (::rename(e.target.c_str(), e.old.c_str()) == 0) {
        e.old_moved = true;
      } else {
        const int err = errno;
        const fs::path target = e.target;
        restore_locked(i + 1);
        rollback_locked();
        throw std::runtime_error("cannot replace " + quoted(target) + ": " + os_reason(err) +
                                 (i > 0 ? " (the outputs already replaced have their old versions back)" : ""));
      }
    }
    if (::rename(e.temp.c_str(), e.target.c_str()) != 0) {
      const int err = errno;
      const fs::path target = e.target;
      restore_locked(i + 1);
      rollback_locked();
      throw std::runtime_error("cannot write " + quoted(target) + ": " + os_reason(err) +
                               (i > 0 ? " (the outputs already replaced have their old versions back)" : ""));
    }
    e.installed = true;
  }
  std::set<fs::path> folders;
  for (const Entry& e : entries_) folders.insert(parent_of(e.target));
  for (const fs::path& f : folders) sync_folder(f);
  for (const Entry& e : entries_) {
    if (e.old_linked) ::unlink(e.old.c_str());
    if (e.old_moved) {
      if (e.folder) remove_tree(e.old);
      else ::unlink(e.old.c_str());
    }
  }
  entries_.clear();
  made_folders_.clear();
  done_ = true;
}

void write_new_file(const fs::path& path, std::string_view bytes) {
  std::lock_guard<std::mutex> g(registry().m);
  const int err = write_exclusive(path, bytes, nullptr);
  if (err != 0) throw std::runtime_error("cannot write " + quoted(path) + ": " + os_reason(err));
}

// ------------------------------------------------------------------ TargetLock

TargetLock::TargetLock(const fs::path& target) : path_(parent_of(target) / ("." + base_name(target) + ".adp-lock")) {
  // Under the registry lock from the lock file's creation on, so a signal
  // cleanup never misses a lock file this constructor made.
  Registry& r = registry();
  std::lock_guard<std::mutex> g(r.m);
  for (int attempt = 0; attempt < 10; ++attempt) {
    const int fd = ::open(path_.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw std::runtime_error("cannot lock " + quoted(target) + ": " + os_reason(errno));
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      char buf[32] = {};
      const ssize_t got = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      if (err == EWOULDBLOCK) {
        std::string holder = got > 0 ? std::string(buf, static_cast<std::size_t>(got)) : std::string();
        while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
        throw std::runtime_error("another process" + (holder.empty() ? std::string() : " (pid " + holder + ")") +
                                 " is writing " + quoted(target) + " right now");
      }
      throw std::runtime_error("cannot lock " + quoted(target) + ": " + os_reason(err));
    }
    // The holder before us may have removed the file between our open and
    // our lock: then the lock is on a file nobody else sees; try again.
    struct stat a, b;
    if (::fstat(fd, &a) != 0 || ::stat(path_.c_str(), &b) != 0 || a.st_ino != b.st_ino || a.st_dev != b.st_dev) {
      ::close(fd);
      continue;
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::pwrite(fd, pid.data(), pid.size(), 0) != static_cast<ssize_t>(pid.size())) {
      // The lock holds without the pid; only the message of a second writer loses it.
    }
    fd_ = fd;
    r.locks.insert(this);
    return;
  }
  throw std::runtime_error("cannot lock " + quoted(target) + ": its lock file keeps changing");
}

TargetLock::~TargetLock() {
  Registry& r = registry();
  std::lock_guard<std::mutex> g(r.m);
  release_locked();
  r.locks.erase(this);
}

void TargetLock::release_locked() noexcept {
  if (fd_ < 0) return;
  ::unlink(path_.c_str());  // while still holding the lock, so no one else holds this file
  ::close(fd_);
  fd_ = -1;
}

// ------------------------------------------------------------------ reading

namespace {

int open_input(const fs::path& path, const std::string& what, std::uint64_t limit, const std::string& hint,
               std::uint64_t* size) {
  // O_NONBLOCK: opening a FIFO must not wait for a writer before the check refuses it.
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) throw std::runtime_error("cannot read " + what + " " + quoted(path) + ": " + os_reason(errno));
  struct stat st;
  if (::fstat(fd, &st) != 0) {
    const int err = errno;
    ::close(fd);
    throw std::runtime_error("cannot read " + what + " " + quoted(path) + ": " + os_reason(err));
  }
  if (S_ISDIR(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(what + " " + quoted(path) + " is a folder, not a file");
  }
  if (!S_ISREG(st.st_mode)) {
    ::close(fd);
    throw std::runtime_error(what + " " + quoted(path) + " is not a regular file (a device, a FIFO or a socket)");
  }
  const auto bytes = static_cast<std::uint64_t>(st.st_size);
  if (bytes > limit) {
    ::close(fd);
    throw std::runtime_error(what + " " + quoted(path) + " is " + size_text(bytes) + ", more than the limit of " +
                             size_text(limit) + (hint.empty() ? std::string() : " (" + hint + ")"));
  }
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL) & ~O_NONBLOCK);
  *size = bytes;
  return fd;
}

}  // namespace

std::uint64_t check_input_file(const fs::path& path, std::uint64_t limit, const std::string& what,
                               const std::string& hint) {
  std::uint64_t size = 0;
  ::close(open_input(path, what, limit, hint, &size));
  return size;
}

std::string read_file(const fs::path& path, std::uint64_t limit, const std::string& what, const std::string& hint) {
  std::uint64_t size = 0;
  const int fd = open_input(path, what, limit, hint, &size);
  std::string out;
  out.reserve(static_cast<std::size_t>(size));
  char buf[1 << 16];
  while (true) {
    const ssize_t r = ::read(fd, buf, sizeof buf);
    if (r < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      throw std::runtime_error("cannot read " + what + " " + quoted(path) + ": " + os_reason(err));
    }
    if (r == 0) break;
    out.append(buf, static_cast<std::size_t>(r));
    if (out.size() > limit) {  // it grew while we read
      ::close(fd);
      throw std::runtime_error(what + " " + quoted(path) + " is more than the limit of " + size_text(limit) +
                               (hint.empty() ? std::string() : " (" + hint + ")"));
    }
  }
  ::close(fd);
  return out;
}

std::string read_head(const fs::path& path, std::size_t count) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC | O_NONBLOCK);
  if (fd < 0) return {};
  struct stat st;
  std::string out;
  if (::fstat(fd, &st) == 0 && S_ISREG(st.st_mode)) {
    out.resize(count);
    const ssize_t r = ::pread(fd, out.data(), count, 0);
    out.resize(r > 0 ? static_cast<std::size_t>(r) : 0);
  }
  ::close(fd);
  return out;
}

// ------------------------------------------------------------------ signals

void set_running_child(long pid) noexcept { g_child.store(pid); }

std::vector<int> cleanup_signals() { return g_cleanup_signals; }

bool stopping() noexcept { return g_stopping.load(); }

void wait_for_cleanup() noexcept {
  for (;;) ::pause();
}

namespace {
std::atomic<std::atomic<bool>*> g_soft_stop{nullptr};
}  // namespace

void stop_softly(std::atomic<bool>* flag) noexcept { g_soft_stop.store(flag); }

void install_signal_cleanup(void (*before_exit)(int signal, bool removed)) {
  static std::atomic<bool> installed{false};
  if (installed.exchange(true)) return;
  sigset_t set;
  sigemptyset(&set);
  for (const int s : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    // A signal the caller ignores (SIGHUP under nohup) stays ignored.
    if (::sigaction(s, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    sigaddset(&set, s);
    g_cleanup_signals.push_back(s);
  }
  ::pthread_sigmask(SIG_BLOCK, &set, nullptr);
  std::thread([set, before_exit]() {
    int sig = 0;
    for (;;) {
      while (::sigwait(&set, &sig) != 0) {
      }
      std::atomic<bool>* soft = g_soft_stop.exchange(nullptr);
      if (soft == nullptr) break;
      soft->store(true);  // the first signal asks the verb to finish; a second one ends the process
    }
    g_stopping = true;
    stop_child();
    Registry& r = registry();
    r.m.lock();  // held until the end: no transaction may move on
    bool removed = false;
    for (Transaction* t : r.transactions) removed = t->rollback_locked() || removed;
    for (TargetLock* l : r.locks) l->release_locked();
    if (before_exit != nullptr) before_exit(sig, removed);
    std::signal(sig, SIG_DFL);
    sigset_t one;
    sigemptyset(&one);
    sigaddset(&one, sig);
    ::pthread_sigmask(SIG_UNBLOCK, &one, nullptr);
    ::raise(sig);
    ::_exit(128 + sig);
  }).detach();
}

}  // namespace adp::files
