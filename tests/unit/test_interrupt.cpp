// No data lost: real `granframe run` processes are stopped by SIGINT, SIGTERM and SIGKILL in the
// middle of a run; what they leave must open, hold the series up to the stop, and --resume from
// the checkpoint must end in the same state as a run that was never stopped (docs/output.md).
#include "harness.hpp"

#include <catch2/catch.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <thread>

using namespace granframe;
namespace fs = std::filesystem;

namespace {

// The scene, tests/support/interrupt.yaml (tools/kill_loop.sh kills it too): 64 spheres colliding
// in a periodic box, ~1 s on one thread; snapshots every 2000 steps and one at the end (the state
// compared across runs), whose last step is this.
constexpr double kLastStep = 100000;

// Every path is per process: ctest runs these test cases in parallel.
fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("granframe_interrupt." + std::to_string(getpid()) + "." + name);
}

fs::path scene_file() { return fs::path(GRANFRAME_SOURCE_DIR) / "tests/support/interrupt.yaml"; }

// fork + exec of the granframe executable, its output to `log`; returns the child's pid.
pid_t spawn(const std::vector<std::string>& args, const fs::path& log) {
  std::vector<std::string> argv_s{GRANFRAME_EXE};
  argv_s.insert(argv_s.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : argv_s) argv.push_back(a.data());
  argv.push_back(nullptr);
  const pid_t pid = fork();
  if (pid == 0) {
    const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd >= 0) {
      dup2(fd, 1);
      dup2(fd, 2);
    }
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

int wait_status(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::vector<std::string> run_args(const fs::path& dir) {
  return {"run", scene_file().string(), "-o", dir.string(), "--quiet", "--threads", "1"};
}

// Final positions by particle id, from the last snapshot of a results file.
std::map<std::int64_t, Vec3> final_positions(const fs::path& results) {
  auto f = h5::File::open(results.string(), false);
  auto snaps = f.root().open_group("snapshots");
  const auto names = snaps.children();
  REQUIRE_FALSE(names.empty());
  auto p = snaps.open_group(names.back() + "/particles");
  const auto id = p.read_int64("id");
  const auto x = p.read_double("position");
  std::map<std::int64_t, Vec3> out;
  for (std::size_t i = 0; i < id.size(); ++i) out[id[i]] = Vec3(x[3 * i], x[3 * i + 1], x[3 * i + 2]);
  return out;
}

// Removes this process's reference run at exit.
struct Cleanup {
  ~Cleanup() {
    std::error_code ec;
    fs::remove_all(temp("ref"), ec);
    fs::remove(temp("ref.log"), ec);
  }
};

// The uninterrupted run, once for all the tests below.
const std::map<std::int64_t, Vec3>& reference() {
  static Cleanup cleanup;
  static const std::map<std::int64_t, Vec3> ref = [] {
    const fs::path dir = temp("ref");
    fs::remove_all(dir);
    const int status = wait_status(spawn(run_args(dir), temp("ref.log")));
    REQUIRE(WIFEXITED(status));
    REQUIRE(WEXITSTATUS(status) == 0);
    return final_positions(dir / "results.h5");
  }();
  return ref;
}

// Starts a run in `dir` and sends `sig` mid-run, once it has written a checkpoint and flushed a
// snapshot (results.xdmf appears at the first flush after a snapshot, step 5000 of 100000).
int interrupt_run(const fs::path& dir, int sig) {
  const pid_t pid = spawn(run_args(dir), dir.string() + ".log");
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  bool exited = false;
  int status = 0;
  while (!(fs::exists(dir / "checkpoint.h5") && fs::exists(dir / "results.xdmf")) &&
         std::chrono::steady_clock::now() < deadline) {
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  INFO("log:\n" << slurp(dir.string() + ".log"));
  REQUIRE_FALSE(exited);  // the run ended before it could be interrupted: make the scene longer
  REQUIRE(fs::exists(dir / "checkpoint.h5"));
  kill(pid, sig);
  return wait_status(pid);
}

struct SeriesCheck {
  std::size_t rows = 0;
  double last_step = -1;
};

// Every series has the same length and /series/step strictly increases (no duplicated rows).
SeriesCheck check_series(h5::Group& root) {
  SeriesCheck c;
  auto series = root.open_group("series");
  const auto steps = series.read_double("step");
  c.rows = steps.size();
  for (auto& name : series.children()) {
    INFO("series " << name);
    CHECK(series.read_double(name).size() == c.rows);
  }
  for (std::size_t k = 1; k < steps.size(); ++k) CHECK(steps[k] > steps[k - 1]);
  if (!steps.empty()) c.last_step = steps.back();
  return c;
}

std::int64_t checkpoint_step(const fs::path& ckpt) {
  auto f = h5::File::open(ckpt.string(), false);
  return f.root().open_group("checkpoint").attr_int64("step");
}

// Resumes in `dir` and requires the final state of the uninterrupted run, and a results file
// whose series run from step 0 to the last without gap or duplicate.
void resume_and_compare(const fs::path& dir) {
  const auto& ref = reference();
  auto args = run_args(dir);
  args.push_back("--resume");
  args.push_back((dir / "checkpoint.h5").string());
  const int status = wait_status(spawn(args, dir.string() + ".resume.log"));
  INFO("resume log:\n" << slurp(dir.string() + ".resume.log"));
  REQUIRE(WIFEXITED(status));
  REQUIRE(WEXITSTATUS(status) == 0);
  CHECK_FALSE(fs::exists(dir / "results.h5.tmp"));
  const auto resumed = final_positions(dir / "results.h5");
  REQUIRE(resumed.size() == ref.size());
  double worst = 0;
  for (auto& [id, x] : ref) worst = std::max(worst, (resumed.at(id) - x).cwiseAbs().maxCoeff());
  // One thread; a resume rebuilds the neighbour list at the checkpoint step instead of where the
  // uninterrupted run did, so forces are summed in another order: round-off (measured 4e-14 m
  // after 87000 steps of collisions, in a 4.8 mm box), nothing a lost state would give.
  CHECK(worst <= 1e-12);
  auto f = h5::File::open((dir / "results.h5").string(), false);
  auto root = f.root();
  const auto s = check_series(root);
  CHECK(s.last_step == kLastStep);
  CHECK(s.rows == static_cast<std::size_t>(kLastStep / 50) + 1);  // every 50 steps, from step 0
}

void interrupted_cleanly(int sig) {
  const fs::path dir = temp("sig" + std::to_string(sig));
  fs::remove_all(dir);
  reference();
  const int status = interrupt_run(dir, sig);
  REQUIRE(WIFEXITED(status));
  CHECK(WEXITSTATUS(status) == 130);
  // Closed and renamed: results.h5 complete, no live file left; the checkpoint is the stop.
  REQUIRE(fs::exists(dir / "results.h5"));
  CHECK_FALSE(fs::exists(dir / "results.h5.tmp"));
  CHECK_FALSE(fs::exists(dir / "results.h5.tmp.journal"));
  CHECK(fs::exists(dir / "results.xdmf"));
  {
    // Nothing to recover after a clean stop: `granframe recover` says so and exits 2.
    const int rec = wait_status(spawn({"recover", dir.string()}, dir.string() + ".recover.log"));
    REQUIRE(WIFEXITED(rec));
    CHECK(WEXITSTATUS(rec) == 2);
    CHECK(slurp(dir.string() + ".recover.log").find("needs no recovery") != std::string::npos);
    fs::remove(dir.string() + ".recover.log");
  }
  {
    auto f = h5::File::open((dir / "results.h5").string(), false);
    auto root = f.root();
    const auto s = check_series(root);
    CHECK(s.last_step > 0);
    CHECK(s.last_step < kLastStep);
    CHECK(root.open_group("diagnostics").attr_string("reason") == "interrupted");
    // The checkpoint is written at the stop, after the last row.
    CHECK(checkpoint_step(dir / "checkpoint.h5") >= s.last_step);
    CHECK(checkpoint_step(dir / "checkpoint.h5") < s.last_step + 50);
  }
  resume_and_compare(dir);
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
  fs::remove(dir.string() + ".resume.log");
}

}  // namespace

TEST_CASE("SIGINT mid-run: exit 130, a closed results file, and resume reaches the uninterrupted state",
          "[interrupt][process]") {
  interrupted_cleanly(SIGINT);
}

TEST_CASE("SIGTERM mid-run: exit 130, a closed results file, and resume reaches the uninterrupted state",
          "[interrupt][process]") {
  interrupted_cleanly(SIGTERM);
}

TEST_CASE("SIGKILL mid-run leaves a readable file up to the last flush, the previous results intact, "
          "and resume reaches the uninterrupted state", "[interrupt][process]") {
  const fs::path dir = temp("kill");
  fs::remove_all(dir);
  fs::create_directories(dir);
  reference();
  // A previous run's results in the folder: the killed run must not have touched them.
  const fs::path previous = temp("ref") / "results.h5";
  fs::copy_file(previous, dir / "results.h5");
  const std::string before = slurp(previous);
  const int status = interrupt_run(dir, SIGKILL);
  REQUIRE(WIFSIGNALED(status));
  REQUIRE(WTERMSIG(status) == SIGKILL);
  CHECK(slurp(dir / "results.h5") == before);

  // A kill during a flush leaves a file only the journal beside it makes whole again:
  // `granframe recover` rolls it back to its last complete flush (nothing to do when the kill
  // fell between flushes, as most do), and then any HDF5 reader opens it.
  REQUIRE(fs::exists(dir / "results.h5.tmp"));
  {
    const int rec = wait_status(spawn({"recover", dir.string()}, dir.string() + ".recover.log"));
    const std::string said = slurp(dir.string() + ".recover.log");
    INFO("recover said: " << said);
    REQUIRE(WIFEXITED(rec));
    CHECK(WEXITSTATUS(rec) == 0);
    CHECK(said.find("results.h5.tmp: ") != std::string::npos);
    CHECK_FALSE(fs::exists(dir / "results.h5.tmp.journal"));
    fs::remove(dir.string() + ".recover.log");
  }
  // The live file opens (HDF5 C API) with every series up to at least the checkpoint: results
  // are flushed before each checkpoint, and every 5000 steps.
  const std::int64_t ckpt = checkpoint_step(dir / "checkpoint.h5");
  {
    auto f = h5::File::open((dir / "results.h5.tmp").string(), false);
    auto root = f.root();
    const auto s = check_series(root);
    CHECK(s.last_step >= static_cast<double>(ckpt) - 50);
    CHECK(s.last_step < kLastStep);
    CHECK(root.open_group("meta").attr_string("scene_yaml").find("interrupt") != std::string::npos);
    // Snapshots flushed so far read back whole.
    auto snaps = root.open_group("snapshots");
    for (auto& n : snaps.children()) CHECK(snaps.open_group(n + "/particles").read_double("position").size() == 64 * 3);
  }
  // The ParaView index written at the last flush points at the live file, which exists.
  CHECK(slurp(dir / "results.xdmf").find("results.h5.tmp:/snapshots/") != std::string::npos);
  // h5py, when this machine has it, reads every dataset too.
  if (std::system("/usr/bin/python3 -c 'import h5py' > /dev/null 2>&1") == 0) {
    const std::string cmd = "/usr/bin/python3 -c \"import h5py, sys; f = h5py.File(sys.argv[1], 'r'); "
                            "f.visititems(lambda n, o: o[()] if isinstance(o, h5py.Dataset) else None)\" " +
                            (dir / "results.h5.tmp").string();
    CHECK(std::system(cmd.c_str()) == 0);
  }
  resume_and_compare(dir);
  fs::remove_all(dir);
  fs::remove(dir.string() + ".log");
  fs::remove(dir.string() + ".resume.log");
}
