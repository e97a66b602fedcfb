#include "io/vtu_series.h"

#include <cstdio>
#include <stdexcept>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include "io/atomic_file.h"
#include "io/checkpoint.h"

namespace sphfem::io {

void write_vtu(const std::string& path, const Frame& f)
{
  const vtkIdType n = static_cast<vtkIdType>(f.node_id.size());
  if (static_cast<vtkIdType>(f.points.size()) != 3 * n) throw std::logic_error("write_vtu: points/node_id mismatch");
  vtkNew<vtkUnstructuredGrid> grid;
  vtkNew<vtkPoints> pts;
  pts->SetDataTypeToDouble();
  pts->SetNumberOfPoints(n);
  for (vtkIdType i = 0; i < n; ++i) pts->SetPoint(i, f.points[3 * i], f.points[3 * i + 1], f.points[3 * i + 2]);
  grid->SetPoints(pts);

  if (f.cells && !f.cells->empty()) {
    // Lexicographic (deal.II) to VTK vertex order.
    static constexpr int hex[8] = {0, 1, 3, 2, 4, 5, 7, 6};
    static constexpr int quad[4] = {0, 1, 3, 2};
    const int nv = f.nodes_per_cell;
    const int* perm = nv == 8 ? hex : quad;
    const std::size_t nc = f.cells->size() / nv;
    grid->Allocate(static_cast<vtkIdType>(nc));
    vtkIdType ids[8];
    for (std::size_t c = 0; c < nc; ++c) {
      for (int v = 0; v < nv; ++v) ids[v] = (*f.cells)[c * nv + perm[v]];
      grid->InsertNextCell(nv == 8 ? VTK_HEXAHEDRON : VTK_QUAD, nv, ids);
    }
  } else {
    grid->Allocate(n);
    for (vtkIdType i = 0; i < n; ++i) grid->InsertNextCell(VTK_VERTEX, 1, &i);
  }

  vtkNew<vtkTypeInt64Array> id;
  id->SetName("node_id");
  id->SetNumberOfTuples(n);
  for (vtkIdType i = 0; i < n; ++i) id->SetValue(i, f.node_id[i]);
  grid->GetPointData()->AddArray(id);
  for (const auto& field : f.fields) {
    if (static_cast<vtkIdType>(field.values.size()) != field.components * n)
      throw std::logic_error("write_vtu: field '" + field.name + "' has the wrong size");
    vtkNew<vtkDoubleArray> a;
    a->SetName(field.name.c_str());
    a->SetNumberOfComponents(field.components);
    a->SetNumberOfTuples(n);
    std::copy(field.values.begin(), field.values.end(), a->GetPointer(0));
    grid->GetPointData()->AddArray(a);
  }

  const std::string tmp = temporary_name(path);
  vtkNew<vtkXMLUnstructuredGridWriter> w;
  w->SetFileName(tmp.c_str());
  w->SetInputData(grid);
  w->SetDataModeToAppended();
  w->EncodeAppendedDataOff();
  w->SetCompressorTypeToNone();
  if (w->Write() != 1) throw std::runtime_error(fmt::format("cannot write '{}'", tmp));
  if (std::rename(tmp.c_str(), path.c_str()) != 0)
    throw std::runtime_error(fmt::format("cannot rename '{}' to '{}'", tmp, path));
}

VtuSeries::VtuSeries(std::string directory, std::string prefix)
    : directory_(std::move(directory)), prefix_(std::move(prefix))
{
  make_directories(directory_);
}

void VtuSeries::write(double time, const Frame& frame)
{
  const std::string file = fmt::format("{}_{:05d}.vtu", prefix_, times_.size());
  write_vtu(directory_ + "/" + file, frame);
  times_.push_back(time);
  files_.push_back(file);
  write_collection();
}

void VtuSeries::write_collection() const
{
  std::string pvd =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" byte_order=\"LittleEndian\">\n"
      "  <Collection>\n";
  for (std::size_t i = 0; i < times_.size(); ++i)
    pvd += fmt::format("    <DataSet timestep=\"{:.10e}\" group=\"\" part=\"0\" file=\"{}\"/>\n", times_[i], files_[i]);
  pvd += "  </Collection>\n</VTKFile>\n";
  write_text_atomic(directory_ + "/" + prefix_ + ".pvd", pvd);
}

void VtuSeries::checkpoint(StateArchive& ar)
{
  ar.field("series.times", times_);
  ar.field("series.files", files_);
  // A restart drops the frames written after the checkpoint from the collection (their files are
  // overwritten as the series reaches them again).
  if (!ar.saving() && !times_.empty()) write_collection();
}

}  // namespace sphfem::io
