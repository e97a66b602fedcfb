#include "io/checkpoint.h"

#include <filesystem>
#include <fstream>
#include <iterator>

#include <fmt/format.h>

#include "io/atomic_file.h"

namespace sphfem::io {

namespace {

constexpr char kMagic[8] = {'S', 'P', 'H', 'F', 'E', 'M', 'C', 'K'};
constexpr std::uint32_t kVersion = 1;
constexpr std::size_t kHeaderBytes = 8 + 4 + 4 + 8 + 8;

template <class T>
void append(std::string& s, T v)
{
  s.append(reinterpret_cast<const char*>(&v), sizeof(T));
}

template <class T>
T take(const std::string& s, std::size_t& pos)
{
  T v;
  std::memcpy(&v, s.data() + pos, sizeof(T));
  pos += sizeof(T);
  return v;
}

}  // namespace

std::uint64_t fnv1a64(const void* data, std::size_t bytes, std::uint64_t h)
{
  const auto* p = static_cast<const unsigned char*>(data);
  for (std::size_t i = 0; i < bytes; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

void CheckpointWriter::add(const std::string& name, std::size_t size, std::size_t count, const void* data)
{
  append<std::uint32_t>(payload_, static_cast<std::uint32_t>(name.size()));
  payload_ += name;
  append<std::uint32_t>(payload_, static_cast<std::uint32_t>(size));
  append<std::uint64_t>(payload_, count);
  if (size * count != 0) payload_.append(static_cast<const char*>(data), size * count);
  ++sections_;
}

std::string CheckpointWriter::bytes() const
{
  std::string out(kMagic, sizeof(kMagic));
  append<std::uint32_t>(out, kVersion);
  append<std::uint32_t>(out, sections_);
  append<std::uint64_t>(out, payload_.size());
  append<std::uint64_t>(out, fnv1a64(payload_.data(), payload_.size()));
  return out + payload_;
}

void CheckpointWriter::write(const std::string& path) const
{
  make_directories(std::filesystem::path(path).parent_path().string());
  write_text_atomic(path, bytes());
}

CheckpointReader::CheckpointReader(const std::string& path) : path_(path)
{
  auto refuse = [&](const std::string& why) { throw CaseError(fmt::format("checkpoint {}: {}", path, why)); };
  {
    std::ifstream is(path, std::ios::binary);
    if (!is) refuse("cannot be read (no checkpoint here: was the run started with --checkpoint-interval?)");
    data_.assign(std::istreambuf_iterator<char>(is), std::istreambuf_iterator<char>());
  }
  if (data_.size() < kHeaderBytes || std::memcmp(data_.data(), kMagic, sizeof(kMagic)) != 0)
    refuse("not a sphfem checkpoint (bad magic or shorter than the 32-byte header)");
  std::size_t pos = sizeof(kMagic);
  const auto version = take<std::uint32_t>(data_, pos);
  if (version != kVersion) refuse(fmt::format("format version {}, this build reads version {}", version, kVersion));
  const auto n_sections = take<std::uint32_t>(data_, pos);
  const auto payload = take<std::uint64_t>(data_, pos);
  const auto hash = take<std::uint64_t>(data_, pos);
  if (data_.size() - kHeaderBytes != payload)
    refuse(fmt::format("truncated or padded: the header announces {} payload bytes, the file holds {}", payload,
                       data_.size() - kHeaderBytes));
  if (fnv1a64(data_.data() + kHeaderBytes, payload) != hash)
    refuse("corrupted: the payload's FNV-1a hash does not match the header");
  for (std::uint32_t s = 0; s < n_sections; ++s) {
    if (pos + 4 > data_.size()) refuse("corrupted section table");
    const auto len = take<std::uint32_t>(data_, pos);
    if (pos + len + 12 > data_.size()) refuse("corrupted section table");
    std::string name = data_.substr(pos, len);
    pos += len;
    Section sec;
    sec.size = take<std::uint32_t>(data_, pos);
    sec.count = take<std::uint64_t>(data_, pos);
    sec.offset = pos;
    if (sec.size * sec.count > data_.size() - pos) refuse(fmt::format("section '{}' overruns the file", name));
    pos += sec.size * sec.count;
    sections_[name] = sec;
  }
  if (pos != data_.size()) refuse("trailing bytes after the last section");
}

std::size_t CheckpointReader::read(const std::string& name, std::size_t size, std::vector<char>& out) const
{
  const auto it = sections_.find(name);
  if (it == sections_.end()) throw CaseError(fmt::format("checkpoint {}: no section '{}'", path_, name));
  if (it->second.size != size)
    throw CaseError(fmt::format("checkpoint {}: section '{}' has {}-byte elements, this build expects {}", path_, name,
                                it->second.size, size));
  out.assign(data_.data() + it->second.offset, data_.data() + it->second.offset + size * it->second.count);
  return it->second.count;
}

void StateArchive::field(const std::string& name, std::string& text)
{
  std::vector<char> c(text.begin(), text.end());
  field(name, c);
  if (!writer_) text.assign(c.begin(), c.end());
}

void StateArchive::field(const std::string& name, std::vector<std::string>& texts)
{
  std::uint64_t n = texts.size();
  field(name + ".count", n);
  texts.resize(n);
  for (std::uint64_t i = 0; i < n; ++i) field(fmt::format("{}.{}", name, i), texts[i]);
}

void StateArchive::field(const std::string& name, bool& b)
{
  char c = b ? 1 : 0;
  field(name, c);
  b = c != 0;
}

void StateArchive::fail(const std::string& name, const std::string& why) const
{
  throw CaseError(fmt::format("checkpoint {}: section '{}' {}", reader_ ? reader_->path() : "", name, why));
}

std::string checkpoint_path(const std::string& out_dir, const std::string& solver)
{
  return out_dir + "/" + solver + "/checkpoint/state.bin";
}

}  // namespace sphfem::io
