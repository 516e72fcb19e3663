// The files a run writes into its output directory: history.csv (one row per history step and stage end),
// broken_bonds.csv (every bond as it breaks), VTK frames of particles and bonds with their .pvd series,
// joints.vtu, and summary.json. Every file that is written whole goes through the atomic writer
// (core/atomic_file.hpp); the CSV histories grow by appending and are flushed at each checkpoint.
#pragma once

#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "dlsm/io/case.hpp"
#include "dlsm/io/checkpoint.hpp"
#include "dlsm/io/vtk.hpp"
#include "dlsm/run/monitors.hpp"
#include "dlsm/solver/solver.hpp"

namespace dlsm {

class Outputs {
 public:
  // With `resume`, the CSV files keep their rows up to the checkpoint's step and grow from there, and the
  // .pvd series restart from the frames the checkpoint lists. Without `files` (the ranks of a distributed
  // run but the first) nothing is written.
  Outputs(const std::filesystem::path& dir, const io::CaseSpec& c, const Model& m,
          std::vector<Monitor> monitors, const io::CheckpointHeader* resume, bool files = true);

  // A row of history.csv; none if a row of this step was written already (a stage whose last step is a
  // history step).
  void history_row(const Solver& s, const std::string& stage, const Metrics& mt);
  // Rows of broken_bonds.csv for the bonds the last step broke.
  void broken(const Solver& s);
  // A particles frame (and a bonds frame unless output.bonds = "none"), if VTK output is on.
  void snapshot(Solver& s);
  // Flushes the histories; throws RuntimeError if they could not be written.
  void flush();

  // A distributed run (solver/domain.hpp): each rank writes its particles of every frame as one piece
  // (vtk/particles_NNNNNN_R.vtu), and the writing rank the frame's index (vtk/particles_NNNNNN.pvtu) that
  // ParaView opens as one grid; `owned` is every rank's particle range, `barrier` waits for all of them.
  // Bond and contact frames stay whole, written by the writing rank.
  void partition(int rank, std::vector<std::pair<std::size_t, std::size_t>> owned,
                 std::function<void()> barrier);

  std::vector<io::SeriesEntry> particle_frames() const { return series(pvd_); }
  std::vector<io::SeriesEntry> bond_frames() const { return series(bonds_pvd_); }
  const std::vector<Monitor>& monitors() const { return monitors_; }

 private:
  static std::vector<io::SeriesEntry> series(const io::PvdSeries& s);
  void write_joints(const Model& m);
  void write_bonds(Solver& s, const std::vector<Vec3>& pos, int frame);
  void write_contacts(Solver& s, const std::vector<Vec3>& pos, int frame);

  std::filesystem::path dir_;
  const io::CaseSpec& case_;
  std::vector<Monitor> monitors_;
  std::ofstream history_, broken_;
  io::PvdSeries pvd_;
  io::PvdSeries bonds_pvd_;
  io::PvdSeries contacts_pvd_;
  int frame_ = 0;
  long long last_row_step_ = -1;  // step of the last history row
  bool files_ = true;
  int piece_rank_ = -1;  // >= 0: partitioned frames (partition())
  std::vector<std::pair<std::size_t, std::size_t>> pieces_;
  std::function<void()> barrier_;
};

// Opens a CSV for appending with `header`; on resume keeps the header and the rows whose first column (step)
// is not beyond the checkpoint's step (rewritten atomically first), dropping rows an interrupted run wrote
// after it. Throws InputError if the existing file has other columns. Returns the step of the last row kept
// (-1: none).
long long open_csv(std::ofstream& os, const std::filesystem::path& file, const std::string& header,
                   const io::CheckpointHeader* resume);

// The generated fractures of a case: dfn.fab (FracMan, every fracture with its set id; readable as a case's
// `dfn_file` joints) and, with `vtk`, dfn.vtu (one polygon cell per fracture, cell data set, fracture id,
// radius and area), both through the atomic writer.
void write_dfn(const std::filesystem::path& dir, const joints::DfnNetwork& network, bool vtk);

// Writes summary.json atomically.
void write_summary(const std::filesystem::path& dir, const nlohmann::json& summary);

}  // namespace dlsm
