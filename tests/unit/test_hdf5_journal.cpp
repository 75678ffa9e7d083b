// A writer killed in the middle of a flush (h5::Journal::undo): for every write the writer makes
// between two flushes, a forked writer SIGKILLs itself there, and the next open must give back
// exactly the file of the first flush; a kill after the second flush must give the second.
// Without journal records (h5::testing::save_records(false): the same driver writing as sec2
// does) the same kills leave files that do not open or read wrong: checked too, so the tests
// know they reach the window they guard.
#include <catch2/catch.hpp>

#include <granframe/detail/hdf5_journal.hpp>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
namespace h5 = granframe::h5;

namespace {

fs::path temp(const std::string& name) {
  return fs::temp_directory_path() / ("granframe_journal." + std::to_string(getpid()) + "." + name);
}

std::vector<double> ramp(std::size_t n, double scale) {
  std::vector<double> v(n);
  for (std::size_t i = 0; i < n; ++i) v[i] = scale * static_cast<double>(i) + 0.5;
  return v;
}

// What a results file goes through between two flushes: a series grows across chunks, groups
// are added until the link storage turns dense, a dataset is overwritten in place, another
// changes shape (unlinked, freed, re-created), an attribute grows.
struct State {
  std::vector<double> series;
  std::string name;
  std::vector<std::string> snapshots;
  std::vector<double> latest, reshaped, last_position;
  bool operator==(const State&) const = default;
};

State expected(int generation) {
  State s;
  s.series = ramp(generation == 0 ? 100 : 2000, 1.0);
  s.name = generation == 0 ? "first" : "second, a longer name than the first";
  const int snaps = generation == 0 ? 1 : 31;
  for (int k = 0; k < snaps; ++k) s.snapshots.push_back(std::to_string(1000 + k));
  s.latest = ramp(50, generation + 1.0);
  s.reshaped = ramp(generation == 0 ? 20 : 70, generation + 1.0);
  s.last_position = ramp(300, static_cast<double>(snaps));
  return s;
}

void write_generation(h5::File& f, int generation) {
  const State s = expected(generation);
  auto root = f.root();
  auto series = root.group("series");
  h5::Series x(series, "x", 64);
  for (std::size_t i = x.size(); i < s.series.size(); ++i) x.append(s.series[i]);
  x.flush();
  root.set_attr("name", s.name);
  for (std::size_t k = 0; k < s.snapshots.size(); ++k)
    root.group("snapshots/" + s.snapshots[k]).write("position", ramp(300, static_cast<double>(k + 1)), {100, 3});
  root.write("latest", s.latest, {s.latest.size()});
  root.write("reshaped", s.reshaped, {s.reshaped.size()});
}

State read_state(const fs::path& p) {
  auto f = h5::File::open(p.string(), false);
  auto root = f.root();
  State s;
  s.series = root.open_group("series").read_double("x");
  s.name = root.attr_string("name");
  auto snaps = root.open_group("snapshots");
  s.snapshots = snaps.children();
  s.latest = root.read_double("latest");
  s.reshaped = root.read_double("reshaped");
  s.last_position = snaps.open_group(s.snapshots.back()).read_double("position");
  return s;
}

enum class Start { created, reopened };

// The writer: generation 0 and a flush (or a closed file holding it, reopened), then, armed to
// die after `kill_after` writes, generation 1 and a flush, then its own SIGKILL. With
// kill_after < 0 it writes the number of writes made after arming into `count`.
void writer(const fs::path& p, bool records, Start start, long kill_after, const fs::path& count) {
  const h5::Journal journal = h5::Journal::undo;
  h5::testing::save_records(records);
  try {
    h5::File f;
    if (start == Start::created) {
      f = h5::File::create(p.string(), journal);
    } else {
      {
        auto first = h5::File::create(p.string());
        write_generation(first, 0);
        first.close();
      }
      f = h5::File::open(p.string(), true, journal);
    }
    if (start == Start::created) {
      write_generation(f, 0);
      f.flush();
    }
    const long before = h5::testing::write_count();
    h5::testing::kill_after_writes(kill_after);
    write_generation(f, 1);
    f.flush();
    if (kill_after < 0) std::ofstream(count) << h5::testing::write_count() - before;
    raise(SIGKILL);
  } catch (...) {
    _exit(3);
  }
  _exit(4);
}

int run_writer(const fs::path& p, bool records, Start start, long kill_after, const fs::path& count) {
  const pid_t pid = fork();
  if (pid == 0) writer(p, records, start, kill_after, count);
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

// Reads the file in a child, since a damaged HDF5 file may crash its reader: true if it held
// generation `g` exactly.
bool holds_in_child(const fs::path& p, int g) {
  const pid_t pid = fork();
  if (pid == 0) {
    try {
      _exit(read_state(p) == expected(g) ? 0 : 1);
    } catch (...) {
      _exit(2);
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

void remove_files(const fs::path& p) {
  std::error_code ec;
  for (const char* suffix : {"", ".journal", ".part", ".raw", ".count"}) fs::remove(p.string() + suffix, ec);
}

// Kills the writer at each of its writes between the two flushes; returns how many of those
// kills left a file that, opened as it is, did not hold the first flush.
int kill_everywhere(Start start, bool records) {
  const fs::path p = temp(records ? "undo.h5" : "plain.h5");
  const fs::path count = p.string() + ".count";
  remove_files(p);
  const int dry = run_writer(p, records, start, -1, count);
  REQUIRE(WIFSIGNALED(dry));
  long writes = 0;
  std::ifstream(count) >> writes;
  INFO("writes between the flushes: " << writes);
  REQUIRE(writes > 20);
  int damaged = 0;
  for (long n = 0; n < writes; ++n) {
    INFO("killed after " << n << " writes");
    remove_files(p);
    const int status = run_writer(p, records, start, n, count);
    REQUIRE(WIFSIGNALED(status));
    REQUIRE(WTERMSIG(status) == SIGKILL);
    fs::copy_file(p, p.string() + ".raw");
    if (!holds_in_child(p.string() + ".raw", 0)) ++damaged;
    if (records) {
      // A record torn by the kill as it was appended: ignored (its overwrite never started).
      if (fs::exists(p.string() + ".journal")) {
        std::ofstream torn(p.string() + ".journal", std::ios::binary | std::ios::app);
        const std::uint64_t header[4] = {0x31444e5546524724ULL, 0, 4096, 0};
        torn.write(reinterpret_cast<const char*>(header), sizeof header);
        torn.write("half a rec", 10);
      }
      CHECK(read_state(p) == expected(0));
      CHECK_FALSE(fs::exists(p.string() + ".journal"));
    }
  }
  // After the second flush: the second generation, with nothing to roll back.
  remove_files(p);
  const int late = run_writer(p, records, start, writes, count);
  REQUIRE(WIFSIGNALED(late));
  CHECK(read_state(p) == expected(1));
  remove_files(p);
  return damaged;
}

}  // namespace

TEST_CASE("hdf5 journal: a writer killed at any write between two flushes leaves the first flush",
          "[hdf5][journal][process]") {
  SECTION("a file created with the journal") {
    // The kills do reach the flush's in-place rewrites: the files they leave, as they lie, are
    // broken for some, with records or without; the roll back repairs each (checked inside).
    CHECK(kill_everywhere(Start::created, false) > 0);
    CHECK(kill_everywhere(Start::created, true) > 0);
  }
  SECTION("an existing file reopened with the journal (a resumed run)") {
    CHECK(kill_everywhere(Start::reopened, false) > 0);
    CHECK(kill_everywhere(Start::reopened, true) > 0);
  }
}

TEST_CASE("hdf5 journal: the file of a writer still running is not rolled back", "[hdf5][journal]") {
  const fs::path p = temp("live.h5");
  remove_files(p);
  {
    auto f = h5::File::create(p.string(), h5::Journal::undo);
    write_generation(f, 0);
    f.flush();
    CHECK(fs::exists(p.string() + ".journal"));
    write_generation(f, 1);
    f.flush();               // committed: the journal is empty again
    write_generation(f, 0);  // rewrites flushed datasets in place: their old bytes are journaled
    CHECK(fs::file_size(p.string() + ".journal") > 0);
    try {
      h5::roll_back_interrupted_flush(p.string());
      FAIL("rolled back the file of a running writer");
    } catch (const std::runtime_error& e) {
      CHECK_THAT(e.what(), Catch::Contains("being written by a running process"));
    }
    CHECK(fs::file_size(p.string() + ".journal") > 0);
    f.close();
  }
  // A clean close commits and removes the journal.
  CHECK_FALSE(fs::exists(p.string() + ".journal"));
  CHECK(read_state(p).series.size() == 2000);
  CHECK(h5::roll_back_interrupted_flush(p.string()).records == 0);
  remove_files(p);
}
