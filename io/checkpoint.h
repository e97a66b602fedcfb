// Checkpoint files (issue 15 item 4): the whole state of a run, so that `sphfem run --restart DIR`
// continues it and reproduces the uninterrupted run bit for bit.
//
// One file, DIR/<solver>/checkpoint/state.bin, replaced atomically (io/atomic_file.h) at every
// checkpoint, so the directory always holds exactly one complete checkpoint (the latest). Format
// (little-endian, docs/outputs.md "Checkpoints"):
//   header  (32 bytes)  magic "SPHFEMCK" | u32 version (1) | u32 sections | u64 payload bytes |
//                       u64 FNV-1a 64 hash of the payload
//   payload             `sections` records: u32 name length | name | u32 element size |
//                       u64 element count | count * size raw bytes
// Element data are the raw bytes of the C++ objects (doubles, integers, fixed-size Eigen matrices
// column-major, the J2 history struct): a checkpoint is read back only by the build that wrote it,
// which the "meta" section (JSON text: build id, solver, dimension, the case text and overrides,
// the resolved case, step and time) records and the restart checks before anything else is read.
//
// The solver, its recorder and the run loop each declare their state once, through StateArchive:
// the same function saves (archive over a CheckpointWriter) and restores (over a CheckpointReader),
// so the field lists of save and load cannot drift apart.
#pragma once

#include <cstdint>
#include <cstring>
#include <map>
#include <string>
#include <vector>

#include "cases/case_reader.h"

namespace sphfem::io {

/// FNV-1a 64-bit hash (the payload checksum of the format).
std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t h = 14695981039346656037ull);

class CheckpointWriter {
 public:
  /// Adds a section of `count` elements of `size` bytes each.
  void add(const std::string& name, std::size_t size, std::size_t count, const void* data);
  /// Writes header + payload to `path` atomically (parent directories created).
  void write(const std::string& path) const;
  std::string bytes() const;

 private:
  std::string payload_;
  std::uint32_t sections_ = 0;
};

/// Reads and validates a checkpoint file. Every failure (missing, truncated, corrupted, other
/// format version, a missing section or a size mismatch) is a CaseError naming the file and the
/// reason: the CLI exits 2.
class CheckpointReader {
 public:
  explicit CheckpointReader(const std::string& path);
  bool has(const std::string& name) const { return sections_.count(name) > 0; }
  /// Copies section `name` into `out` (element size must be `size`); returns its element count.
  std::size_t read(const std::string& name, std::size_t size, std::vector<char>& out) const;
  const std::string& path() const { return path_; }

 private:
  struct Section {
    std::size_t size = 0, count = 0, offset = 0;
  };
  std::string path_, data_;
  std::map<std::string, Section> sections_;
};

/// Save-or-load over one list of fields (see the banner).
class StateArchive {
 public:
  explicit StateArchive(CheckpointWriter& w) : writer_(&w) {}
  explicit StateArchive(const CheckpointReader& r) : reader_(&r) {}
  bool saving() const { return writer_ != nullptr; }

  /// A trivially copyable value (scalar, fixed-size Eigen matrix, plain struct).
  template <class T>
  void field(const std::string& name, T& value)
  {
    if (writer_) {
      writer_->add(name, sizeof(T), 1, &value);
      return;
    }
    const std::size_t n = reader_->read(name, sizeof(T), buffer_);
    if (n != 1) fail(name, "expected one value");
    std::memcpy(static_cast<void*>(&value), buffer_.data(), sizeof(T));
  }
  template <class T>
  void field(const std::string& name, std::vector<T>& values)
  {
    if (writer_) {
      writer_->add(name, sizeof(T), values.size(), values.data());
      return;
    }
    const std::size_t n = reader_->read(name, sizeof(T), buffer_);
    values.resize(n);
    if (n) std::memcpy(static_cast<void*>(values.data()), buffer_.data(), n * sizeof(T));
  }
  /// A vector whose length the loader already knows (from the case): a different length is refused.
  template <class T>
  void sized_field(const std::string& name, std::vector<T>& values)
  {
    const std::size_t expected = values.size();
    field(name, values);
    if (values.size() != expected)
      fail(name, "has " + std::to_string(values.size()) + " entries, the case gives " + std::to_string(expected));
  }
  void field(const std::string& name, std::string& text);
  void field(const std::string& name, std::vector<std::string>& texts);
  void field(const std::string& name, bool& b);

 private:
  [[noreturn]] void fail(const std::string& name, const std::string& why) const;
  CheckpointWriter* writer_ = nullptr;
  const CheckpointReader* reader_ = nullptr;
  std::vector<char> buffer_;
};

/// DIR/<solver>/checkpoint/state.bin
std::string checkpoint_path(const std::string& out_dir, const std::string& solver);

}  // namespace sphfem::io
