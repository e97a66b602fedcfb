// libsphfem_fem_plugin.so: the FE reference behind the C entry point of fem_plugin_abi.h (issue 13
// item 5). Everything deal.II-related lives in this shared object; `sphfem` opens it only for
// --solver fem (apps/fem_plugin.cpp). Exceptions stop here and become a status and a message.
#include "fem_reference/fem_plugin_abi.h"

#include <exception>
#include <string>

#include "cases/case_reader.h"
#include "cases/run_control.h"
#include "cases/scene.h"
#include "fem_reference/explicit_solid.h"
#include "io/build_info.h"
#include "parallel/mpi_env.h"

namespace {

int run_solid(const sphfem::Scene* scene, const sphfem::RunOptions* options, sphfem_text_sink summary,
              sphfem_text_sink error, void* context) noexcept
{
  try {
    // Under mpirun: adopt the MPI the executable initialised (this plugin has its own copy of
    // parallel/, so its rank and size are set here; parallel/mpi_env.cpp).
    int argc = 0;
    char** argv = nullptr;
    const sphfem::parallel::Session mpi(argc, argv);
    const nlohmann::json entry = scene->dimension == 3 ? sphfem::fem::run_fem_solid<3>(*scene, *options)
                                                       : sphfem::fem::run_fem_solid<2>(*scene, *options);
    summary(context, entry.dump().c_str());
    return sphfem_fem_ok;
  } catch (const sphfem::CaseError& e) {
    error(context, e.what());
    return sphfem_fem_case_error;
  } catch (const sphfem::InstabilityError& e) {
    error(context, e.what());
    return sphfem_fem_unstable;
  } catch (const std::exception& e) {
    error(context, e.what());
    return sphfem_fem_internal_error;
  } catch (...) {
    error(context, "the FE reference plugin failed with an exception of unknown type");
    return sphfem_fem_internal_error;
  }
}

}  // namespace

extern "C" __attribute__((visibility("default"))) const sphfem_fem_plugin* sphfem_fem_plugin_v1()
{
  static const std::string build_id = sphfem::io::build_info().id();
  static const sphfem_fem_plugin table{SPHFEM_FEM_PLUGIN_ABI, build_id.c_str(), sizeof(sphfem::Scene),
                                       sizeof(sphfem::RunOptions), &run_solid};
  return &table;
}
