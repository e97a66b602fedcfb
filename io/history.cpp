#include "io/history.h"

#include <iterator>
#include <stdexcept>

#include <fmt/format.h>

#include "io/atomic_file.h"
#include "io/checkpoint.h"

namespace sphfem::io {

HistoryWriter::HistoryWriter(std::string path, std::vector<std::string> columns)
    : path_(std::move(path)), columns_(std::move(columns))
{
  for (std::size_t c = 0; c < columns_.size(); ++c) text_ += (c ? "," : "") + columns_[c];
  text_ += '\n';
}

void HistoryWriter::add_row(const std::vector<double>& values)
{
  if (values.size() != columns_.size())
    throw std::logic_error(fmt::format("history row has {} values for {} columns", values.size(), columns_.size()));
  rows_.push_back(values);
  for (std::size_t c = 0; c < values.size(); ++c) fmt::format_to(std::back_inserter(text_), "{}{:.12e}", c ? "," : "", values[c]);
  text_ += '\n';
}

void HistoryWriter::checkpoint(StateArchive& ar)
{
  std::vector<double> flat;
  if (ar.saving())
    for (const auto& r : rows_) flat.insert(flat.end(), r.begin(), r.end());
  ar.field("history.rows", flat);
  ar.field("history.text", text_);
  if (ar.saving()) return;
  const std::size_t nc = columns_.size();
  if (flat.size() % nc != 0)
    throw CaseError(fmt::format("{}: checkpoint history rows do not have {} columns", path_, nc));
  rows_.clear();
  for (std::size_t i = 0; i < flat.size(); i += nc) rows_.emplace_back(flat.begin() + i, flat.begin() + i + nc);
}

void HistoryWriter::flush() const { write_text_atomic(path_, text_); }

}  // namespace sphfem::io
