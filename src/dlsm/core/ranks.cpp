#include "dlsm/core/ranks.hpp"

#include <algorithm>
#include <cstdint>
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

// The communicators of the groups made so far; index 0 is every rank.
std::vector<MPI_Comm>& groups() {
  static std::vector<MPI_Comm> g{MPI_COMM_WORLD};
  return g;
}

MPI_Comm comm(Group g) {
  return groups().at(static_cast<std::size_t>(g.id));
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
  if (running()) {
    for (std::size_t k = 1; k < groups().size(); ++k) MPI_Comm_free(&groups()[k]);
    groups().resize(1);
    MPI_Finalize();
  }
#endif
}

Group split([[maybe_unused]] int group_size) {
#ifdef DLSM_MPI
  if (running() && size() > 1 && group_size >= 1) {
    DLSM_CHECK(size() % group_size == 0, "split: the rank count is not a multiple of the group size");
    MPI_Comm c;
    MPI_Comm_split(MPI_COMM_WORLD, rank() / group_size, rank(), &c);
    groups().push_back(c);
    return Group{static_cast<int>(groups().size()) - 1};
  }
#endif
  return Group{};
}

int rank([[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  if (running()) {
    int r = 0;
    MPI_Comm_rank(comm(g), &r);
    return r;
  }
#endif
  return 0;
}

int size([[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  if (running()) {
    int n = 1;
    MPI_Comm_size(comm(g), &n);
    return n;
  }
#endif
  return 1;
}

const void* communicator([[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  if (running()) return &groups().at(static_cast<std::size_t>(g.id));
#endif
  return nullptr;
}

std::vector<std::string> all_gather(const std::string& mine, [[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  const int n = size(g);
  if (n > 1) {
    // The lengths first, then the texts (an int count per rank: a text is a few kB of JSON).
    const int length = static_cast<int>(mine.size());
    std::vector<int> lengths(static_cast<std::size_t>(n)), offsets(static_cast<std::size_t>(n), 0);
    MPI_Allgather(&length, 1, MPI_INT, lengths.data(), 1, MPI_INT, comm(g));
    for (std::size_t r = 1; r < lengths.size(); ++r) offsets[r] = offsets[r - 1] + lengths[r - 1];
    std::string all(static_cast<std::size_t>(offsets.back() + lengths.back()), '\0');
    MPI_Allgatherv(mine.data(), length, MPI_CHAR, all.data(), lengths.data(), offsets.data(), MPI_CHAR,
                   comm(g));
    std::vector<std::string> out;
    for (std::size_t r = 0; r < lengths.size(); ++r)
      out.push_back(all.substr(static_cast<std::size_t>(offsets[r]), static_cast<std::size_t>(lengths[r])));
    return out;
  }
#endif
  return {mine};
}

void all_gather_blocks([[maybe_unused]] void* data, [[maybe_unused]] std::size_t unit,
                       [[maybe_unused]] const std::vector<std::size_t>& first,
                       [[maybe_unused]] const std::vector<std::size_t>& count, [[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  const int n = size(g);
  if (n <= 1) return;
  DLSM_CHECK(first.size() == static_cast<std::size_t>(n) && count.size() == first.size(),
             "all_gather_blocks: one block per rank");
  // Counted in elements of `unit` bytes (MPI's counts are ints: 2^31 elements, not bytes).
  std::vector<int> counts(count.size()), displs(count.size());
  for (std::size_t r = 0; r < count.size(); ++r) {
    DLSM_CHECK(first[r] + count[r] <= static_cast<std::size_t>(INT32_MAX),
               "all_gather_blocks: more than 2^31 elements");
    counts[r] = static_cast<int>(count[r]);
    displs[r] = static_cast<int>(first[r]);
  }
  MPI_Datatype element;
  MPI_Type_contiguous(static_cast<int>(unit), MPI_BYTE, &element);
  MPI_Type_commit(&element);
  MPI_Allgatherv(MPI_IN_PLACE, 0, MPI_DATATYPE_NULL, data, counts.data(), displs.data(), element, comm(g));
  MPI_Type_free(&element);
#endif
}

#ifdef DLSM_MPI
namespace {
// One value reduced over the group by op (the one body of sum, max and any).
template <class T>
T all_reduce(T mine, MPI_Datatype type, MPI_Op op, Group g) {
  if (size(g) <= 1) return mine;
  T out{};
  MPI_Allreduce(&mine, &out, 1, type, op, comm(g));
  return out;
}
}  // namespace
#endif

std::uint64_t sum(std::uint64_t mine, [[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  return all_reduce(mine, MPI_UINT64_T, MPI_SUM, g);
#else
  return mine;
#endif
}

double max(double mine, [[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  return all_reduce(mine, MPI_DOUBLE, MPI_MAX, g);
#else
  return mine;
#endif
}

bool any(bool mine, [[maybe_unused]] Group g) {
#ifdef DLSM_MPI
  return all_reduce(mine ? 1 : 0, MPI_INT, MPI_LOR, g) != 0;
#else
  return mine;
#endif
}

std::vector<std::vector<char>> exchange([[maybe_unused]] const std::vector<Outgoing>& sends,
                                        const std::vector<int>& from, [[maybe_unused]] Group g) {
  std::vector<std::vector<char>> got(from.size());
#ifdef DLSM_MPI
  if (size(g) > 1) {
    MPI_Comm c = comm(g);
    constexpr int kTag = 17;
    std::vector<MPI_Request> req(sends.size());
    for (std::size_t k = 0; k < sends.size(); ++k) {
      DLSM_CHECK(sends[k].data.size() <= static_cast<std::size_t>(INT32_MAX),
                 "exchange: a message above 2 GB");
      MPI_Isend(sends[k].data.data(), static_cast<int>(sends[k].data.size()), MPI_CHAR, sends[k].peer, kTag,
                c, &req[k]);
    }
    for (std::size_t k = 0; k < from.size(); ++k) {
      MPI_Status st;
      MPI_Probe(from[k], kTag, c, &st);
      int count = 0;
      MPI_Get_count(&st, MPI_CHAR, &count);
      got[k].resize(static_cast<std::size_t>(count));
      MPI_Recv(got[k].data(), count, MPI_CHAR, from[k], kTag, c, MPI_STATUS_IGNORE);
    }
    MPI_Waitall(static_cast<int>(req.size()), req.data(), MPI_STATUSES_IGNORE);
  }
#endif
  return got;
}

void abort_all(int code) {
#ifdef DLSM_MPI
  if (running() && size() > 1) MPI_Abort(MPI_COMM_WORLD, code);
#endif
  std::exit(code);
}

void collective(const std::function<void()>& f, Group g) {
  if (size(g) == 1) {  // one rank: nobody waits for it, its error goes up as it was thrown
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
  for (const auto& o : all_gather(outcome, g)) {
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
