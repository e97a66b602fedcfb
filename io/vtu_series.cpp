#include "io/vtu_series.h"

#include <cstdio>
#include <stdexcept>

#include <fmt/format.h>
#include <vtkCellArray.h>
#include <vtkCellData.h>
#include <vtkDoubleArray.h>
#include <vtkNew.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkTypeInt64Array.h>
#include <vtkUnstructuredGrid.h>
#include <vtkXMLUnstructuredGridWriter.h>

#include "io/atomic_file.h"
#include "io/checkpoint.h"
#include "parallel/collectives.h"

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

  if (f.cell_id) {
    if (static_cast<vtkIdType>(f.cell_id->size()) != grid->GetNumberOfCells())
      throw std::logic_error("write_vtu: cell_id has the wrong size");
    vtkNew<vtkTypeInt64Array> cid;
    cid->SetName("cell_id");
    cid->SetNumberOfTuples(grid->GetNumberOfCells());
    for (vtkIdType c = 0; c < grid->GetNumberOfCells(); ++c) cid->SetValue(c, (*f.cell_id)[c]);
    grid->GetCellData()->AddArray(cid);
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

std::string pvtu_text(const Frame& f, const std::vector<std::string>& pieces)
{
  // The types write_vtu gives its arrays: Float64 points and fields, Int64 node_id and cell_id.
  std::string t =
      "<?xml version=\"1.0\"?>\n<VTKFile type=\"PUnstructuredGrid\" version=\"0.1\" byte_order=\"LittleEndian\" "
      "header_type=\"UInt64\">\n  <PUnstructuredGrid GhostLevel=\"0\">\n    <PPointData>\n"
      "      <PDataArray type=\"Int64\" Name=\"node_id\"/>\n";
  for (const auto& field : f.fields)
    t += fmt::format("      <PDataArray type=\"Float64\" Name=\"{}\" NumberOfComponents=\"{}\"/>\n", field.name,
                     field.components);
  t += "    </PPointData>\n";
  if (f.cell_id) t += "    <PCellData>\n      <PDataArray type=\"Int64\" Name=\"cell_id\"/>\n    </PCellData>\n";
  t += "    <PPoints>\n      <PDataArray type=\"Float64\" Name=\"Points\" NumberOfComponents=\"3\"/>\n    </PPoints>\n";
  for (const auto& p : pieces) t += fmt::format("    <Piece Source=\"{}\"/>\n", p);
  t += "  </PUnstructuredGrid>\n</VTKFile>\n";
  return t;
}

VtuSeries::VtuSeries(std::string directory, std::string prefix)
    : directory_(std::move(directory)), prefix_(std::move(prefix))
{
  make_directories(directory_);
}

void VtuSeries::set_pieces(int rank, int size)
{
  rank_ = rank;
  size_ = size;
}

void VtuSeries::write(double time, const Frame& frame)
{
  if (size_ <= 1) {  // one rank: the serial frame
    const std::string file = fmt::format("{}_{:05d}.vtu", prefix_, times_.size());
    write_vtu(directory_ + "/" + file, frame);
    times_.push_back(time);
    files_.push_back(file);
    write_collection();
    return;
  }
  // The frame number is rank 0's on every rank (a restart may restore rank 0's series alone).
  const auto index = static_cast<std::size_t>(parallel::broadcast(static_cast<double>(times_.size()), 0));
  times_.resize(index);
  files_.resize(index);
  const std::string stem = fmt::format("{}_{:05d}", prefix_, index);
  write_vtu(fmt::format("{}/{}_{}.vtu", directory_, stem, rank_), frame);
  // Every piece is in place before the .pvtu names it: parallel::all is a barrier, and each rank
  // renamed its piece into place before entering it.
  parallel::all(true);
  times_.push_back(time);
  files_.push_back(stem + ".pvtu");
  if (rank_ != 0) return;
  std::vector<std::string> pieces;
  for (int r = 0; r < size_; ++r) pieces.push_back(fmt::format("{}_{}.vtu", stem, r));
  write_text_atomic(directory_ + "/" + files_.back(), pvtu_text(frame, pieces));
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
  if (!ar.saving() && !times_.empty() && rank_ == 0) write_collection();
}

}  // namespace sphfem::io
