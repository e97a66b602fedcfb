#include "compare/series.h"

#include <cctype>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <optional>
#include <sstream>

#include <fmt/format.h>
#include <vtkCellArray.h>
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

Frame read_vtu(const std::string& path, double time)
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
  return f;
}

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
