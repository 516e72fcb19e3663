// The processes of a run started by mpirun (Open MPI, when dlsm is built with DLSM_MPI), or the one process
// of a run without it: the only place the library talks to MPI. Today `dlsm sweep` uses it to run several
// values at once, one per rank (docs/ARCHITECTURE.md, "Ranks"); one model on several ranks (a domain
// decomposition) is not built yet, and the other commands refuse more than one rank.
#pragma once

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

int rank();  // 0 ... size() - 1
int size();

// Every rank's text, in rank order, on every rank (a collective: every rank must call it).
std::vector<std::string> all_gather(const std::string& mine);

// Ends every rank of the run with this exit code: for an error that only this rank has seen, which the
// others would otherwise wait for in their next collective.
[[noreturn]] void abort_all(int code);

// Runs f on every rank and makes its failure shared: when f throws on any rank, every rank throws the
// lowest failing rank's error (an InputError stays an InputError), so that all of them report it and exit
// with the same code.
void collective(const std::function<void()>& f);

// True after collective() rethrew an error on this rank (main() then exits normally with its code instead
// of aborting the other ranks).
bool error_is_shared();

}  // namespace dlsm::ranks
