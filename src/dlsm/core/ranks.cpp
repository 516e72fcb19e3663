#include "dlsm/core/ranks.hpp"

#include <cstdlib>
#include <exception>

#include "dlsm/core/error.hpp"

#ifdef DLSM_MPI
// The C interface only (Open MPI's and MPICH's deprecated C++ bindings would need their C++ library).
#define OMPI_SKIP_MPICXX 1
#define MPICH_SKIP_MPICXX 1
#include <mpi.h>
#endif

namespace dlsm::ranks {

namespace {
bool shared_error = false;

#ifdef DLSM_MPI
bool running() {
  int started = 0, finished = 0;
  MPI_Initialized(&started);
  MPI_Finalized(&finished);
  return started != 0 && finished == 0;
}
#endif
}  // namespace

bool built_with_mpi() {
#ifdef DLSM_MPI
  return true;
#else
  return false;
#endif
}

void start([[maybe_unused]] int& argc, [[maybe_unused]] char**& argv) {
#ifdef DLSM_MPI
  // Only under a launcher (mpirun / mpiexec of Open MPI or MPICH, srun with PMI or PMIx): a program started
  // on its own is one rank without MPI, as an MPI singleton it would spend half a second starting up.
  const bool launched = std::getenv("OMPI_COMM_WORLD_SIZE") != nullptr ||
                        std::getenv("PMIX_RANK") != nullptr || std::getenv("PMI_RANK") != nullptr ||
                        std::getenv("PMI_SIZE") != nullptr;
  if (launched && !running()) MPI_Init(&argc, &argv);
#endif
}

void finish() {
#ifdef DLSM_MPI
  if (running()) MPI_Finalize();
#endif
}

int rank() {
#ifdef DLSM_MPI
  if (running()) {
    int r = 0;
    MPI_Comm_rank(MPI_COMM_WORLD, &r);
    return r;
  }
#endif
  return 0;
}

int size() {
#ifdef DLSM_MPI
  if (running()) {
    int n = 1;
    MPI_Comm_size(MPI_COMM_WORLD, &n);
    return n;
  }
#endif
  return 1;
}

std::vector<std::string> all_gather(const std::string& mine) {
#ifdef DLSM_MPI
  const int n = size();
  if (n > 1) {
    // The lengths first, then the texts (an int count per rank: a text is a few kB of JSON).
    const int length = static_cast<int>(mine.size());
    std::vector<int> lengths(static_cast<std::size_t>(n)), offsets(static_cast<std::size_t>(n), 0);
    MPI_Allgather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, MPI_COMM_WORLD);
    for (std::size_t r = 1; r < lengths.size(); ++r) offsets[r] = offsets[r - 1] + lengths[r - 1];
    std::string all(static_cast<std::size_t>(offsets.back() + lengths.back()), '\0');
    MPI_Allgatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR,
                   MPI_COMM_WORLD);
    std::vector<std::string> out;
    for (std::size_t r = 0; r < lengths.size(); ++r)
      out.push_back(all.substr(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(lengths[r])));
    return out;
  }
#endif
  return {mine};
}

void abort_all(int code) {
#ifdef DLSM_MPI
  if (running() && size() > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

void collective(const std::function<void()>& f) {
  if (size() == 1) {  // one rank: nobody waits for it, its error goes up as it was thrown
    f();
    return;
  }
  // Each rank's outcome: "" (done), "I<message>" (InputError) or "R<message>" (any other error).
  std::string outcome;
  try {
    f();
  } catch (const InputError& e) {
    outcome = std::string("I") + e.what();
  } catch (const std::exception& e) {
    outcome = std::string("R") + e.what();
  }
  for (const auto& o : all_gather(outcome)) {
    if (o.empty()) continue;
    shared_error = true;
    if (o[0] == 'I') throw InputError(o.substr(1));
    throw RuntimeError(o.substr(1));
  }
}

bool error_is_shared() {
  return shared_error;
}

}  // namespace dlsm::ranks
