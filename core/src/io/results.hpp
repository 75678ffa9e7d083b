// The run's results file: provenance, time series, snapshots, observer groups, diagnostics.
#pragma once
#include <granframe/component.hpp>
#include <granframe/hdf5.hpp>

#include <map>
#include <string>
#include <vector>

namespace granframe {

// Never half-overwritten (docs/output.md): the file is written as PATH.tmp and renamed to PATH by
// close(), so PATH is always a complete, closed file (the previous run's until this one closes).
// flush() makes PATH.tmp readable up to that point, which is what a SIGKILL leaves, and rewrites
// the ParaView index PATH-without-.h5 + ".xdmf" (results.xdmf) beside it, via a rename too.
class Results {
 public:
  explicit Results(const std::string& path);
  // Continues an existing results file: `from` (default PATH; PATH.tmp for what a killed run
  // left) is copied to PATH.tmp unless it is PATH.tmp itself, and rows of /series/ after
  // `last_step` (written after the checkpoint a run resumes from) are dropped.
  Results(const std::string& path, std::int64_t last_step, const std::string& from = "");
  ~Results();
  h5::Group& root() { return root_; }
  const std::string& path() const { return path_; }
  const std::string& live_path() const { return live_path_; }
  static std::string live_path_for(const std::string& path) { return path + ".tmp"; }
  static std::string xdmf_path_for(const std::string& path);

  void set_meta(const std::map<std::string, std::string>& text, const std::map<std::string, std::int64_t>& ints);
  // One row of /series/: a quantity first seen late is padded with NaN so rows line up.
  void append_series(const std::vector<std::pair<std::string, double>>& row);
  void snapshot(const Context& ctx);
  // An ObserverOutput writing to /observers/<name>/ and /observers/<name>/<step>/.
  std::unique_ptr<ObserverOutput> observer_output(const std::string& name, std::int64_t step);
  void diagnostics(const std::string& reason, const std::string& text, std::int64_t step, double time);
  // A stage that ended at its limit under on_limit: continue: /stages_at_limit/<stage> with step, time, limit.
  void stage_limit_note(const std::string& stage, const std::string& limit, std::int64_t step, double time);
  void flush();
  void close();

 private:
  void open_live();
  std::string xdmf_text(const std::string& h5_file_name);
  std::string path_, live_path_;
  h5::File file_;
  h5::Group root_;
  h5::Group series_group_;
  std::map<std::string, h5::Series> series_;
  std::size_t rows_ = 0;
};

}  // namespace granframe
