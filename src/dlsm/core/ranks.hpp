// The processes of a run started by mpirun (Open MPI, when dlsm is built with DLSM_MPI), or the one process
// of a run without it: the only place the library talks to MPI. Today `dlsm sweep` uses it to run several
// values at once, one per rank, and `dlsm run` / `dlsm bench` to step one model on several ranks (a slab
// decomposition, solver/domain.hpp; docs/ARCHITECTURE.md, "Ranks").
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace dlsm::ranks {

// True when this build has MPI.
bool built_with_mpi();

// Starts MPI when the build has it (a program started without mpirun is one rank); finish() ends it. Both
// are for main(); the library's other users (the Python module, the tests) see one rank without them.
void start(int& argc, char**& argv);
void finish();

// A set of ranks that runs one thing together: all of them (the default), or this rank's part of a
// split() (a sweep running each value on its own group of ranks). The functions below that take one work
// within it: ranks are numbered in the group, collectives are the group's.
struct Group {
  int id = 0;  // 0: every rank
};
// Splits the ranks into consecutive groups of group_size (a collective of every rank; size() must be a
// multiple of it) and returns this rank's.
Group split(int group_size);

int rank(Group g = {});  // 0 ... size(g) - 1
int size(Group g = {});

// The group's MPI communicator (a pointer to its MPI_Comm) for a library that takes one, parallel HDF5
// (io/checkpoint.cpp); nullptr when MPI is not running.
const void* communicator(Group g = {});

// Every rank's text, in rank order, on every rank (a collective: every rank must call it).
std::vector<std::string> all_gather(const std::string& mine, Group g = {});

// Every rank's block of the array `data` (elements of `unit` bytes) to every rank, in place: rank r's block
// is the elements [first[r], first[r] + count[r]) (a collective).
void all_gather_blocks(void* data, std::size_t unit, const std::vector<std::size_t>& first,
                       const std::vector<std::size_t>& count, Group g = {});

// Sum, maximum and logical or over the ranks (collectives; any() also serves as a barrier).
std::uint64_t sum(std::uint64_t mine, Group g = {});
double max(double mine, Group g = {});
bool any(bool mine, Group g = {});

// One round of point-to-point messages: sends[k].data to rank sends[k].peer, and one message (of any size)
// from each rank in `from`, returned in the order of `from`. Every rank that sends to another must be in its
// `from` (the caller computes both from the same decomposition).
struct Outgoing {
  int peer;
  std::vector<char> data;
};
std::vector<std::vector<char>> exchange(const std::vector<Outgoing>& sends, const std::vector<int>& from,
                                        Group g = {});

// Ends every rank of the run with this exit code: for an error that only this rank has seen, which the
// others would otherwise wait for in their next collective.
[[noreturn]] void abort_all(int code);

// Runs f on every rank of the group and makes its failure shared: when f throws on any rank, every rank
// throws the lowest failing rank's error (an InputError stays an InputError), so that all of them report it
// and exit with the same code.
void collective(const std::function<void()>& f, Group g = {});

// True after collective() rethrew an error on this rank (main() then exits normally with its code instead
// of aborting the other ranks).
bool error_is_shared();

}  // namespace dlsm::ranks
