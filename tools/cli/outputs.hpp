// Where a verb may write, checked before any work starts.
//
// A single-file output (identify --out, export --out and --header, sil --csv
// and --json, ...) may be a new file in an existing folder, or a file the
// same adp verb made (its provenance says which, provenance.hpp: a sil
// summary does not replace a trained.json) and nobody edited since (the
// content hash adp records in it, with_content_hash, still holds); --force
// replaces any other regular file. Its name must leave room for the temporary file beside it
// (files::longest_name), so that a long name is refused before the work. Never allowed, --force or not: an output that
// is one of the verb's inputs (the same file, by path or by inode), two outputs that are one file, a folder, a symbolic
// link, a device or FIFO, a path ending in
// '/'. Outputs are written through one files::Transaction: all of them, or
// none.
//
// adp run's output folder (RunFolder) may be a new path or a folder an
// earlier adp run made (adp-manifest.json lists every file in it with its
// size and hash, and nothing else may be there). Never: '/', the working
// folder or a folder above it, the home folder or one above it, a folder
// that holds an input, a file. The run locks the folder (a second run into
// it is refused), builds the new result in a staging folder beside it, and
// replaces the earlier result only when the new one is complete.
#pragma once

#include <filesystem>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "adp/files/files.hpp"

namespace adp::cli {

struct Config;

enum class OutputKind { Json, Csv, Blob, Header };

// An input file of a verb and the option that named it.
struct Input {
  std::string option;
  std::string path;
};

// The absolute, normalised form of a typed path: "res/", "./res" and "res"
// are one path; symbolic links in the folders above it are resolved, the
// last component is kept as it is. Throws naming option if it is empty.
std::filesystem::path normal_path(const std::string& typed, const std::string& option);

class Outputs {
 public:
  // maker: the verb that writes, as its outputs' provenance names it ("adp sil").
  Outputs(std::vector<Input> inputs, bool force, std::string maker);

  // Checks that path may be written as the output named by option (see
  // above); throws a one-line error otherwise. Call for every output before
  // the work starts.
  void declare(const std::string& option, const std::string& path, OutputKind kind);
  // Stages a declared output's whole content.
  void write(const std::string& path, std::string_view bytes);
  // Every staged output in place, or none (files::Transaction::commit).
  void commit();

 private:
  struct Out {
    std::string option, typed;
    std::filesystem::path path;
    OutputKind kind;
  };
  std::vector<Input> inputs_;
  bool force_;
  std::string maker_;
  std::vector<Out> outs_;
  files::Transaction tx_;
};

class RunFolder {
 public:
  // Checks, creates the folders above it, locks and stages; throws a
  // one-line error naming --out when the folder may not be written.
  RunFolder(const std::string& typed, const std::vector<Input>& inputs);
  ~RunFolder();

  const std::filesystem::path& path() const { return final_; }
  // The folder being filled; it becomes path() at commit.
  const std::filesystem::path& staging() const { return stage_; }
  // A new file in the staging folder.
  void write(const std::string& name, std::string_view bytes);
  // Writes the manifest of everything in the staging folder, then puts the
  // folder in place; an earlier result is removed only after that.
  void commit(const Config& c);

 private:
  files::Transaction tx_;  // destroyed last: the lock file lies in a folder it may remove
  std::unique_ptr<files::TargetLock> lock_;
  std::filesystem::path final_, stage_;
};

// The manifest's file name inside an adp run folder.
inline constexpr const char* kManifestName = "adp-manifest.json";

}  // namespace adp::cli
