#include "compare/series.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDataArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridReader.h>

namespace sphfem::compare {

double PointArray::magnitude(std::size_t i) const
{
  double s = 0.0;
  for (int c = 0; c < components; ++c) s += values[components * i + c] * values[components * i + c];
  return std::sqrt(s);
}

const PointArray& Frame::array(const std::string& name) const
{
  const auto it = arrays.find(name);
  if (it == arrays.end()) {
    std::string have;
    for (const auto& [k, v] : arrays) have += (have.empty() ? "" : ", ") + k;
    throw CompareError(fmt::format("{}: no point array '{}' (it has: {})", file, name, have));
  }
  return it->second;
}

namespace {
Frame read_pvtu(const std::string& path, double time);
Frame read_one_vtu(const std::string& path, double time, std::vector<std::int64_t>* cell_id);
}  // namespace

Frame read_vtu(const std::string& path, double time)
{
  if (path.size() > 5 && path.compare(path.size() - 5, 5, ".pvtu") == 0) return read_pvtu(path, time);
  return read_one_vtu(path, time, nullptr);
}

namespace {

/// One .vtu; `cell_id` (a piece): its cells' `cell_id` array, which it must have when it has cells.
Frame read_one_vtu(const std::string& path, double time, std::vector<std::int64_t>* cell_id)
{
  if (!std::filesystem::exists(path)) throw CompareError(fmt::format("{}: no such file", path));
  vtkNew<vtkXMLUnstructuredGridReader> reader;
  reader->SetFileName(path.c_str());
  reader->Update();
  vtkUnstructuredGrid* grid = reader->GetOutput();
  if (reader->GetErrorCode() != 0 || !grid || !grid->GetPoints())
    throw CompareError(fmt::format("{}: not a readable VTK unstructured grid", path));
  Frame f;
  f.file = path;
  f.time = time;
  if (!grid->GetPointData()->GetArray("node_id"))
    throw CompareError(fmt::format("{}: no 'node_id' point array (not a sphfem output?)", path));
  read_point_set(grid, "node_id", f);
  // Cells: hexahedra or quads only (vertex cells, as written without a mesh, are skipped).
  vtkNew<vtkIdList> pts;
  for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) {
    const int type = grid->GetCellType(c);
    if (type != VTK_HEXAHEDRON && type != VTK_QUAD) continue;
    grid->GetCellPoints(c, pts);
    const int nv = static_cast<int>(pts->GetNumberOfIds());
    if (f.nodes_per_cell == 0) f.nodes_per_cell = nv;
    if (nv != f.nodes_per_cell) throw CompareError(fmt::format("{}: mixed hexahedra and quads", path));
    for (int v = 0; v < nv; ++v) f.cells.push_back(pts->GetId(v));
  }
  if (cell_id && f.nodes_per_cell > 0) {
    vtkDataArray* ids = grid->GetCellData()->GetArray("cell_id");
    if (!ids || ids->GetNumberOfTuples() != grid->GetNumberOfCells())
      throw CompareError(fmt::format("{}: a piece of a partitioned frame without the cell array 'cell_id'", path));
    for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c)
      if (grid->GetCellType(c) == VTK_HEXAHEDRON || grid->GetCellType(c) == VTK_QUAD)
        cell_id->push_back(static_cast<std::int64_t>(std::llround(ids->GetComponent(c, 0))));
  }
  return f;
}

}  // namespace

void read_point_set(vtkPointSet* ps, const std::string& id_array, Frame& f)
{
  const vtkIdType n = ps->GetNumberOfPoints();
  f.points.resize(static_cast<std::size_t>(n));
  for (vtkIdType i = 0; i < n; ++i) {
    double p[3];
    ps->GetPoint(i, p);
    f.points[i] = {p[0], p[1], p[2]};
  }
  vtkPointData* pd = ps->GetPointData();
  vtkDataArray* ids = pd->GetArray(id_array.c_str());
  f.node_id.resize(static_cast<std::size_t>(n));
  for (vtkIdType i = 0; i < n; ++i) f.node_id[i] = static_cast<std::int64_t>(std::llround(ids->GetComponent(i, 0)));
  for (int a = 0; a < pd->GetNumberOfArrays(); ++a) {
    vtkDataArray* arr = pd->GetArray(a);
    if (!arr || !arr->GetName() || id_array == arr->GetName()) continue;
    PointArray pa;
    pa.components = arr->GetNumberOfComponents();
    pa.values.resize(static_cast<std::size_t>(n) * pa.components);
    for (vtkIdType i = 0; i < n; ++i)
      for (int c = 0; c < pa.components; ++c) pa.values[i * pa.components + c] = arr->GetComponent(i, c);
    f.arrays.emplace(arr->GetName(), std::move(pa));
  }
}

std::size_t Series::nearest(double t) const
{
  if (times.empty()) throw CompareError(fmt::format("{}: empty series", pvd));
  std::size_t best = 0;
  for (std::size_t i = 1; i < times.size(); ++i)
    if (std::abs(times[i] - t) < std::abs(times[best] - t)) best = i;
  return best;
}

namespace {

bool is_word_char(char c) { return std::isalnum(static_cast<unsigned char>(c)) || c == '_'; }

/// The value of attribute `name` in the text of one tag (`name="value"`, blanks allowed around '=',
/// the name not preceded by a letter, digit or '_'); nullopt when the tag has none.
std::optional<std::string> attribute(const std::string& tag, const std::string& name)
{
  for (std::size_t at = tag.find(name); at != std::string::npos; at = tag.find(name, at + 1)) {
    if (at > 0 && is_word_char(tag[at - 1])) continue;
    std::size_t i = at + name.size();
    while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
    if (i >= tag.size() || tag[i] != '=') continue;
    ++i;
    while (i < tag.size() && std::isspace(static_cast<unsigned char>(tag[i]))) ++i;
    if (i >= tag.size() || tag[i] != '"') continue;
    const std::size_t end = tag.find('"', i + 1);
    if (end == std::string::npos) continue;
    return tag.substr(i + 1, end - i - 1);
  }
  return std::nullopt;
}

/// A frame time [s]: the whole attribute a finite number (std::stod threw std::invalid_argument /
/// std::out_of_range past the CompareError contract, and accepted "1.5s" as 1.5 and "nan").
double frame_time(const std::string& text, const std::string& path, std::size_t frame)
{
  const char* begin = text.c_str();
  char* end = nullptr;
  const double t = std::strtod(begin, &end);  // overflow gives +-HUGE_VAL: rejected as not finite
  const bool whole = end != begin && *end == '\0' && !std::isspace(static_cast<unsigned char>(text.front()));
  if (!whole || !std::isfinite(t))
    throw CompareError(fmt::format("{}: DataSet {}: timestep \"{}\" is not a finite number [s]", path, frame, text));
  return t;
}

std::string read_text(const std::string& path, const char* what)
{
  std::ifstream is(path);
  if (!is) throw CompareError(fmt::format("{}: no such file ({})", path, what));
  std::stringstream ss;
  ss << is.rdbuf();
  return ss.str();
}

/// The attribute `name` of every `<element ...>` tag of `text`, in order (scanned by hand, as read_pvd).
std::vector<std::string> element_attributes(const std::string& text, const std::string& element,
                                            const std::string& name, const std::string& path)
{
  std::vector<std::string> out;
  const std::string open = "<" + element;
  for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
    const std::size_t attrs = at + open.size();
    if (attrs < text.size() && is_word_char(text[attrs])) continue;  // <PieceX...: another element
    const std::size_t close = text.find('>', attrs);
    if (close == std::string::npos) break;
    const auto value = attribute(text.substr(attrs, close - attrs), name);
    if (!value) throw CompareError(fmt::format("{}: a {} without the {} attribute", path, element, name));
    out.push_back(*value);
    at = close;
  }
  return out;
}

/// A partitioned frame (io/vtu_series.h): the pieces merged by node_id and cell_id.
Frame read_pvtu(const std::string& path, double time)
{
  const std::string text = read_text(path, "a partitioned frame");
  const std::vector<std::string> sources = element_attributes(text, "Piece", "Source", path);
  if (sources.empty()) throw CompareError(fmt::format("{}: the parallel frame names no pieces", path));
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  std::vector<Frame> pieces;
  std::vector<std::vector<std::int64_t>> cell_ids(sources.size());
  for (std::size_t k = 0; k < sources.size(); ++k) {
    const std::filesystem::path src = sources[k];
    const std::string file = (src.is_absolute() ? src : base / src).string();
    if (!std::filesystem::exists(file))
      throw CompareError(fmt::format("{}: piece {} of {}, '{}', is missing (an incomplete partitioned frame)", path, k,
                                     sources.size(), file));
    pieces.push_back(read_one_vtu(file, time, &cell_ids[k]));
  }
  // Points: every node_id once, in increasing order; a node in several pieces must be the same bits
  // in each (its owner's value copied, parallel/output_piece.h).
  std::vector<std::int64_t> ids;
  for (const Frame& p : pieces) ids.insert(ids.end(), p.node_id.begin(), p.node_id.end());
  std::sort(ids.begin(), ids.end());
  ids.erase(std::unique(ids.begin(), ids.end()), ids.end());
  auto index_of = [&](std::int64_t id) {
    return static_cast<std::size_t>(std::lower_bound(ids.begin(), ids.end(), id) - ids.begin());
  };
  const std::size_t n = ids.size();
  Frame f;
  f.file = path;
  f.time = time;
  f.node_id = ids;
  f.points.resize(n);
  for (const auto& [name, a] : pieces.front().arrays) f.arrays[name] = PointArray{a.components, std::vector<double>(n * a.components)};
  std::vector<int> from(n, -1);  // the piece that set each point first
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const Frame& p = pieces[k];
    if (p.arrays.size() != f.arrays.size())
      throw CompareError(fmt::format("{}: its pieces hold different point arrays ({} against {})", path, p.file,
                                     pieces.front().file));
    for (std::size_t i = 0; i < p.size(); ++i) {
      const std::size_t j = index_of(p.node_id[i]);
      const bool first = from[j] < 0;
      auto put = [&](double* dst, const double* src, int count, const std::string& what) {
        if (first) {
          std::memcpy(dst, src, sizeof(double) * count);
        } else if (std::memcmp(dst, src, sizeof(double) * count) != 0) {
          throw CompareError(fmt::format("{}: node_id {} differs between its pieces {} and {} ({})", path,
                                         p.node_id[i], pieces[from[j]].file, p.file, what));
        }
      };
      put(f.points[j].data(), p.points[i].data(), 3, "position");
      for (auto& [name, a] : f.arrays) {
        const auto it = p.arrays.find(name);
        if (it == p.arrays.end() || it->second.components != a.components)
          throw CompareError(fmt::format("{}: piece {} lacks the point array '{}' of {}", path, p.file, name,
                                         pieces.front().file));
        put(a.values.data() + j * a.components, it->second.values.data() + i * a.components, a.components, name);
      }
      if (first) from[j] = static_cast<int>(k);
    }
  }
  // Cells: each once, in cell_id order, their vertices as indices of the merged points.
  std::vector<std::pair<std::int64_t, std::vector<std::int64_t>>> cells;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const Frame& p = pieces[k];
    if (p.nodes_per_cell == 0) continue;
    if (f.nodes_per_cell == 0) f.nodes_per_cell = p.nodes_per_cell;
    if (p.nodes_per_cell != f.nodes_per_cell) throw CompareError(fmt::format("{}: mixed hexahedra and quads", path));
    const std::size_t nv = static_cast<std::size_t>(p.nodes_per_cell);
    for (std::size_t c = 0; c < cell_ids[k].size(); ++c) {
      std::vector<std::int64_t> v(nv);
      for (std::size_t a = 0; a < nv; ++a) v[a] = static_cast<std::int64_t>(index_of(p.node_id[p.cells[c * nv + a]]));
      cells.emplace_back(cell_ids[k][c], std::move(v));
    }
  }
  std::sort(cells.begin(), cells.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (std::size_t c = 0; c < cells.size(); ++c) {
    if (c > 0 && cells[c].first == cells[c - 1].first)
      throw CompareError(fmt::format("{}: cell_id {} is in two pieces", path, cells[c].first));
    f.cells.insert(f.cells.end(), cells[c].second.begin(), cells[c].second.end());
  }
  return f;
}

}  // namespace

Series read_pvd(const std::string& path)
{
  std::ifstream is(path);
  if (!is)
    throw CompareError(fmt::format("{}: no such file (no VTU series: was the run made with output.vtu = true?)", path));
  std::stringstream ss;
  ss << is.rdbuf();
  const std::string text = ss.str();
  Series s;
  s.pvd = path;
  const std::filesystem::path base = std::filesystem::path(path).parent_path();
  // <DataSet timestep="..." ... file="..."/>, attributes in any order. Scanned by hand, not with
  // std::regex: libstdc++'s regex recurses once per character it matches, and a long tag (a corrupt
  // file) overflowed the stack (tests/fuzz/fuzz_pvd_series; tests/unit/test_readers_fuzzed.cpp).
  const std::string open = "<DataSet";
  for (std::size_t at = text.find(open); at != std::string::npos; at = text.find(open, at + 1)) {
    const std::size_t attrs = at + open.size();
    if (attrs < text.size() && is_word_char(text[attrs])) continue;  // <DataSetX...: another element
    const std::size_t close = text.find('>', attrs);
    if (close == std::string::npos) break;
    const std::string tag = text.substr(attrs, close - attrs);
    const auto time = attribute(tag, "timestep");
    const auto file = attribute(tag, "file");
    if (!time || !file) throw CompareError(fmt::format("{}: a DataSet without timestep or file attribute", path));
    s.times.push_back(frame_time(*time, path, s.times.size()));
    std::filesystem::path f = *file;
    s.files.push_back((f.is_absolute() ? f : base / f).string());
    at = close;
  }
  if (s.times.empty()) throw CompareError(fmt::format("{}: the collection lists no frames", path));
  return s;
}

}  // namespace sphfem::compare
