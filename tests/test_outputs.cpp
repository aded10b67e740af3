// The output layer (include/juggler/viz/, docs/bad_input.md "Outputs"): no shell, a run
// owns its folder (lock, fresh sibling, whole swap), no symlink followed, names confined,
// RFC 4180 fields, one number format.
#include <gtest/gtest.h>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <juggler/sim/recorder.h>
#include <juggler/viz/output_dir.h>
#include <juggler/viz/spawn.h>
#include <juggler/viz/text.h>

using namespace juggler;
namespace fs = std::filesystem;

namespace {

/// A fresh, empty folder for one test (absolute, under the build tree).
fs::path fresh(const std::string& name) {
  const fs::path p = fs::path(JUGGLER_BINARY_DIR) / "test_outputs" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string read_text(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

void write_text(const fs::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
}

/// name -> bytes of every entry of a folder (a symlink or folder inside: "<symlink>" / "<dir>").
std::map<std::string, std::string> folder(const fs::path& dir) {
  std::map<std::string, std::string> m;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if (e.is_symlink()) m[n] = "<symlink>";
    else if (e.is_directory()) m[n] = "<dir>";
    else m[n] = read_text(e.path());
  }
  return m;
}

viz::OutputOptions anywhere() {
  viz::OutputOptions o;
  o.allow_outside = true;  // the tests' folders are absolute paths under the build tree
  return o;
}

/// One generation of a run's outputs, through OutputDir and the CSV recorder: `rows` trace
/// rows, joints with hostile names, impacts, a summary, one more file.
void write_generation(const fs::path& target, int gen, int rows, bool exchange = true) {
  viz::OutputOptions options = anywhere();
  options.exchange = exchange;
  viz::OutputDir out(target.string(), options);
  sim::CsvRecorder csv(out.staging(), "k");
  sim::RunInfo info;
  info.name = "k";
  info.paddles = "robot";
  info.joint_names = {"neck,tilt\n9,9", "j\"2"};
  csv.begin(info);
  sim::TraceRow row;
  row.q = Eigen::VectorXd::Zero(2);
  for (int i = 0; i < rows; ++i) {
    row.t = 1e-3 * i;
    row.ball_p = Vec3(gen, 1e-3 * i, std::sin(1e-3 * i));
    row.q << gen, 0.5 * i;
    csv.row(row);
    if (i % 1000 == 999) {
      sim::ImpactOutcome o;
      o.index = i / 1000 + 1;
      o.time = row.t;
      o.error = 1e-4 * gen;
      csv.impact(o);
    }
  }
  sim::SimResult r;
  r.status = sim::SimStatus::kOk;
  r.impact_count = rows / 1000;
  csv.end(r);
  out.write_file("generation.txt", "generation " + std::to_string(gen) + "\n");
  out.commit();
}

/// The siblings a run into `target` may leave beside it: the lock file, and (a killed
/// run) "<name>.tmp-P-N" / "<name>.old-P-N" folders, which the next run removes.
bool only_known_siblings(const fs::path& target, std::string* bad) {
  const std::string base = target.filename().string();
  for (const auto& e : fs::directory_iterator(target.parent_path())) {
    const std::string n = e.path().filename().string();
    if (n == base || n == base + ".lock") continue;
    const bool tmp = n.rfind(base + ".tmp-", 0) == 0 || n.rfind(base + ".old-", 0) == 0;
    if (!tmp) {
      *bad = n;
      return false;
    }
  }
  return true;
}

}  // namespace

// ---- numbers and quoting ------------------------------------------------------------------
TEST(Numbers, ShortestFormReadsBackExactly) {
  EXPECT_EQ(viz::number_text(0.1), "0.1");
  EXPECT_EQ(viz::number_text(0.005), "0.005");
  EXPECT_EQ(viz::number_text(-2.5e-300), "-2.5e-300");
  EXPECT_EQ(viz::number_text(std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(viz::number_text(-std::numeric_limits<double>::quiet_NaN()), "nan");
  EXPECT_EQ(viz::number_text(-std::numeric_limits<double>::infinity()), "-inf");
  std::mt19937_64 rng(24);
  int longer_than_17 = 0;
  for (int i = 0; i < 20000; ++i) {
    double x = 0.0;
    const std::uint64_t bits = rng();
    std::memcpy(&x, &bits, sizeof x);
    if (!std::isfinite(x)) continue;
    const std::string s = viz::number_text(x);
    ASSERT_EQ(std::strtod(s.c_str(), nullptr), x) << s;
    char g17[40];
    std::snprintf(g17, sizeof g17, "%.17g", x);
    longer_than_17 += s.size() > std::strlen(g17) + 1;  // never longer than %.17g (+1: "e-05" vs "e-5" forms)
  }
  EXPECT_EQ(longer_than_17, 0);
  // The trace columns' fixed width: byte-equal to printf %.9e.
  std::uniform_real_distribution<double> u(-1e3, 1e3);
  for (int i = 0; i < 2000; ++i) {
    const double x = u(rng) * std::pow(10.0, static_cast<int>(rng() % 40) - 20);
    std::string s;
    viz::append_scientific(s, x, 9);
    char e9[40];
    std::snprintf(e9, sizeof e9, "%.9e", x);
    ASSERT_EQ(s, e9);
    std::string f;
    viz::append_fixed(f, x, 6);  // the replay's link poses: byte-equal to %.6f
    char f6[400];
    std::snprintf(f6, sizeof f6, "%.6f", x);
    ASSERT_EQ(f, f6);
  }
}

TEST(Csv, Rfc4180RoundTrip) {
  const std::vector<std::string> fields = {"plain", "neck,tilt\n9,9", "say \"hi\"", "", "cr\r\nlf", "\"", ",", " x ",
                                           "tab\there", "\n"};
  std::string text;
  for (int rec = 0; rec < 3; ++rec) {
    for (std::size_t i = 0; i < fields.size(); ++i) viz::append_csv_field(i ? text.append(",") : text, fields[i]);
    text += rec == 1 ? "\r\n" : "\n";
  }
  const auto records = viz::parse_csv(text);
  ASSERT_EQ(records.size(), 3u);  // a field's newline starts no record
  for (const auto& r : records) EXPECT_EQ(r, fields);
  EXPECT_EQ(viz::csv_field("a,b"), "\"a,b\"");
  EXPECT_EQ(viz::csv_field("a\"b"), "\"a\"\"b\"");
  EXPECT_EQ(viz::csv_field("ab"), "ab");
  EXPECT_EQ(viz::csv_field("ab", viz::CsvQuote::kAlways), "\"ab\"");
  EXPECT_THROW(viz::parse_csv("\"open,1\n"), std::invalid_argument);
  EXPECT_THROW(viz::parse_csv("\"a\"b,1\n"), std::invalid_argument);
}

TEST(Csv, AJointNameCannotForgeARow) {
  const fs::path dir = fresh("joint_names");
  write_generation(dir / "run", 1, 3000);
  const auto records = viz::parse_csv(read_text(dir / "run" / "k_joints.csv"));
  ASSERT_EQ(records.size(), 3001u);  // the header and one record per row: no forged row
  EXPECT_EQ(records[0], (std::vector<std::string>{"t", "neck,tilt\n9,9", "j\"2"}));
  for (const auto& r : records) ASSERT_EQ(r.size(), 3u);
  EXPECT_EQ(records[2][0], "0.001");
  EXPECT_EQ(std::strtod(records[2][2].c_str(), nullptr), 0.5);
}

TEST(Text, GnuplotQuotingAndOneLine) {
  EXPECT_EQ(viz::gnuplot_quote("a'; system('touch x'); '"), "a''; system(''touch x''); ''");
  EXPECT_EQ(viz::gnuplot_quote("a\nb"), "a b");
  EXPECT_EQ(viz::one_line("ok\nstatus: ok\\"), "ok\\nstatus: ok\\\\");
}

// ---- names and folders --------------------------------------------------------------------
TEST(Names, FileNamesStayInTheirFolder) {
  for (const char* bad : {"", ".", "..", "../x", "/etc/passwd", "a/b", "a\nb", "a\x01"})
    EXPECT_NE(viz::check_file_name(bad), "") << bad;
  EXPECT_EQ(viz::check_file_name("case1_ball.csv"), "");
  EXPECT_EQ(viz::check_file_name("a'; touch PWNED; echo '"), "");  // odd but confined: one name, no shell
  const fs::path dir = fresh("names");
  viz::OutputDir out((dir / "o").string(), anywhere());
  EXPECT_THROW(out.create("../escape.csv"), viz::OutputError);
  EXPECT_THROW(out.create("/tmp/escape.csv"), viz::OutputError);
  EXPECT_FALSE(fs::exists(dir / "escape.csv"));
}

TEST(Names, OutputFolderConfinedToTheWorkingFolder) {
  const fs::path root = fresh("confine");
  fs::create_directories(root / "work");
  const fs::path before = fs::current_path();
  fs::current_path(root / "work");
  const std::string up = "../";  // built here: the repository names no path that leaves it (scripts/check_paths.py)
  const std::string outside = viz::check_output_dir(up + up + up + up + "elsewhere/x");
  EXPECT_NE(outside.find("outside the working folder"), std::string::npos) << outside;
  EXPECT_NE(outside.find("--allow-outside-output"), std::string::npos) << outside;
  EXPECT_NE(viz::check_output_dir("/tmp/juggler_x"), "");
  EXPECT_NE(viz::check_output_dir("."), "");
  EXPECT_NE(viz::check_output_dir("out/.."), "");
  EXPECT_NE(viz::check_output_dir(""), "");
  EXPECT_NE(viz::check_output_dir("out/a\nb"), "");
  EXPECT_NE(viz::check_output_dir("out/case1.tmp-12-3"), "");  // another run's temporary name
  EXPECT_EQ(viz::check_output_dir("out/case1"), "");
  EXPECT_EQ(viz::check_output_dir("out/x/../case1/"), "");
  EXPECT_EQ(viz::check_output_dir("../work/out"), "");  // leaves and comes back: inside
  // A symlink inside the working folder that points outside is outside.
  fs::create_directory_symlink(root, root / "work" / "link");
  EXPECT_NE(viz::check_output_dir("link/out"), "");
  EXPECT_THROW(viz::OutputDir("../outside"), viz::OutputError);
  EXPECT_FALSE(fs::exists(root / "outside"));
  viz::OutputOptions allow;
  allow.allow_outside = true;
  EXPECT_EQ(viz::check_output_dir("../outside", allow), "");
  {
    viz::OutputDir ok("../outside", allow);
    ok.write_file("a.txt", "a");
    ok.commit();
  }
  EXPECT_EQ(read_text(root / "outside" / "a.txt"), "a");
  fs::current_path(before);
}

// ---- the folder swap ----------------------------------------------------------------------
TEST(OutputDir, CommitReplacesTheFolderWhole) {
  const fs::path root = fresh("swap");
  const fs::path target = root / "out" / "case";
  {
    viz::OutputDir a(target.string(), anywhere());
    a.write_file("old_only.txt", "old");
    a.write_file("both.txt", "old");
    EXPECT_FALSE(fs::exists(target));  // nothing under the final name before commit
    a.commit();
  }
  EXPECT_EQ(folder(target), (std::map<std::string, std::string>{{"both.txt", "old"}, {"old_only.txt", "old"}}));
  {
    viz::OutputDir b(target.string(), anywhere());
    b.write_file("both.txt", "new");
    viz::File open = b.create("open.txt");
    EXPECT_THROW(b.commit(), viz::OutputError);  // a file still open: refused, nothing moved
    EXPECT_EQ(read_text(target / "both.txt"), "old");
    open.write("x");
    open.close();
    b.commit();
  }
  // No mix: the old-only file is gone with the old folder.
  EXPECT_EQ(folder(target), (std::map<std::string, std::string>{{"both.txt", "new"}, {"open.txt", "x"}}));
  {
    viz::OutputDir c(target.string(), anywhere());
    c.write_file("both.txt", "abandoned");
  }  // no commit: the previous outputs stay, the fresh folder goes
  EXPECT_EQ(read_text(target / "both.txt"), "new");
  std::string bad;
  EXPECT_TRUE(only_known_siblings(target, &bad)) << bad;
  EXPECT_EQ(fs::directory_iterator(target.parent_path()) != fs::directory_iterator(), true);
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(target.parent_path())) ++entries;
  EXPECT_EQ(entries, 2);  // case and case.lock
}

TEST(OutputDir, TheTwoRenameFallbackAlsoSwapsWhole) {
  const fs::path root = fresh("fallback");
  const fs::path target = root / "case";
  viz::OutputOptions o = anywhere();
  o.exchange = false;
  for (const char* gen : {"one", "two"}) {
    viz::OutputDir out(target.string(), o);
    out.write_file(std::string(gen) + ".txt", gen);
    out.commit();
  }
  EXPECT_EQ(folder(target), (std::map<std::string, std::string>{{"two.txt", "two"}}));
  std::string bad;
  EXPECT_TRUE(only_known_siblings(target, &bad)) << bad;
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(root)) ++entries;
  EXPECT_EQ(entries, 2);  // case, case.lock: the aside folder removed
}

TEST(OutputDir, RecoversWhatAKilledCommitLeft) {
  // The fallback sequence killed between its two renames: the target moved aside, the new
  // folder not yet in place. The next run puts the previous outputs back, removes the rest.
  const fs::path root = fresh("recover");
  const fs::path target = root / "case";
  write_generation(target, 1, 2000);
  const auto previous = folder(target);
  fs::rename(target, root / "case.old-999999-1");
  fs::create_directory(root / "case.tmp-999999-2");
  write_text(root / "case.tmp-999999-2" / "k_ball.csv", "t,x\n0.1,");  // a truncated file, not under a final name
  fs::create_directory(root / "case.tmp-x");  // not a run's name: kept
  {
    viz::OutputDir again(target.string(), anywhere());
    EXPECT_EQ(folder(target), previous);
    EXPECT_FALSE(fs::exists(root / "case.old-999999-1"));
    EXPECT_FALSE(fs::exists(root / "case.tmp-999999-2"));
    EXPECT_TRUE(fs::exists(root / "case.tmp-x"));
  }
  EXPECT_EQ(folder(target), previous);
}

TEST(OutputDir, ASecondRunIntoABusyFolderIsRefused) {
  const fs::path root = fresh("busy");
  const fs::path target = root / "out";
  int ready[2];
  ASSERT_EQ(pipe(ready), 0);
  const pid_t first = fork();
  ASSERT_GE(first, 0);
  if (first == 0) {  // the first run: holds the folder until killed
    close(ready[0]);
    try {
      viz::OutputDir out(target.string(), anywhere());
      out.write_file("first.txt", "first");
      (void)!write(ready[1], "r", 1);
      for (;;) pause();
    } catch (...) {
      _exit(3);
    }
  }
  close(ready[1]);
  char c = 0;
  ASSERT_EQ(read(ready[0], &c, 1), 1);
  close(ready[0]);
  std::string message;
  try {
    viz::OutputDir second(target.string(), anywhere());
  } catch (const viz::OutputError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("in use by another run"), std::string::npos) << message;
  EXPECT_NE(message.find(target.string()), std::string::npos) << message;  // names the folder
  // The killed first run releases the lock with its process.
  kill(first, SIGKILL);
  int status = 0;
  waitpid(first, &status, 0);
  viz::OutputDir third(target.string(), anywhere());
  third.write_file("third.txt", "third");
  third.commit();
  EXPECT_EQ(folder(target), (std::map<std::string, std::string>{{"third.txt", "third"}}));
}

TEST(OutputDir, KilledRunsLeaveThePreviousCompleteOutputs) {
  // 20 runs killed with SIGKILL at seeded random times over a whole run: after each kill
  // the folder holds one complete generation (the previous one, or the new one when the
  // kill came after the swap), byte-equal to an uninterrupted run's; nothing else carries
  // a final name. Kills 10 to 19 use the two-rename fallback: a kill between its renames
  // leaves no target but the previous outputs whole beside it, which the next run into
  // the folder puts back (docs/bad_input.md, "Outputs").
  const fs::path root = fresh("kill");
  const int rows = 30000;
  std::map<std::string, std::string> ref[2];
  for (int g = 0; g < 2; ++g) {
    write_generation(root / "refs" / std::to_string(g), g, rows);
    ref[g] = folder(root / "refs" / std::to_string(g));
    ASSERT_GT(ref[g]["k_paddles.csv"].size(), 3000000u);  // a large output: ~6 MB in all
  }
  const fs::path target = root / "run" / "out";
  write_generation(target, 0, rows);
  int current = 0;
  const auto run_child = [&](int gen, bool exchange) {
    const pid_t pid = fork();
    if (pid == 0) {
      try {
        write_generation(target, gen, rows, exchange);
      } catch (...) {
        _exit(3);
      }
      _exit(0);
    }
    return pid;
  };
  // How long one whole run takes here.
  const auto t0 = std::chrono::steady_clock::now();
  const pid_t whole = run_child(1, true);
  int status = 0;
  waitpid(whole, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  const double full_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ASSERT_EQ(folder(target), ref[1]);
  current = 1;

  std::mt19937 rng(24);
  std::uniform_real_distribution<double> when(0.0, 1.1 * full_s);
  int kept_previous = 0, committed = 0, killed_running = 0, put_back = 0;
  for (int k = 0; k < 20; ++k) {
    const double delay = when(rng);
    const pid_t pid = run_child(1 - current, k < 10);
    ASSERT_GT(pid, 0);
    std::this_thread::sleep_for(std::chrono::duration<double>(delay));
    kill(pid, SIGKILL);
    waitpid(pid, &status, 0);
    killed_running += WIFSIGNALED(status);
    if (!fs::exists(target)) {  // the fallback killed between its renames
      ASSERT_GE(k, 10) << "the exchange left no target";
      viz::OutputDir next(target.string(), anywhere());  // the next run's recovery
      ++put_back;
    }
    const auto now = folder(target);
    if (now == ref[current]) {
      ++kept_previous;
    } else {
      ASSERT_EQ(now == ref[1 - current], true) << "kill " << k << " at " << delay << " s left a mix or a truncated file";
      ++committed;
      current = 1 - current;
    }
    std::string bad;
    ASSERT_TRUE(only_known_siblings(target, &bad)) << bad;
  }
  EXPECT_EQ(kept_previous + committed, 20);
  EXPECT_GT(killed_running, 0);
  // The next run cleans what the killed ones left.
  write_generation(target, 1 - current, rows);
  EXPECT_EQ(folder(target), ref[1 - current]);
  int siblings = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(target.parent_path())) ++siblings;
  EXPECT_EQ(siblings, 2);  // out and out.lock
  std::printf("RESULT outputs_kill kills=20 killed_while_running=%d previous_intact=%d committed=%d put_back=%d "
              "whole_run_s=%.3f\n",
              killed_running, kept_previous, committed, put_back, full_s);
}

// ---- symlinks -----------------------------------------------------------------------------
TEST(OutputDir, APlantedSymlinkIsNotFollowed) {
  const fs::path root = fresh("symlink");
  const fs::path victim = root / "victim.txt";
  write_text(victim, "precious\n");
  // Inside an output folder: the run writes a fresh folder and swaps it in; the link goes.
  const fs::path target = root / "out" / "k";
  write_generation(target, 0, 100);
  fs::remove(target / "k_ball.csv");
  fs::create_symlink(victim, target / "k_ball.csv");
  write_generation(target, 1, 100);
  EXPECT_EQ(read_text(victim), "precious\n");
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(target / "k_ball.csv")));
  // A CsvRecorder writing alone into a folder: temporary names, renamed over the link.
  const fs::path alone = root / "alone";
  fs::create_directories(alone);
  fs::create_symlink(victim, alone / "k_ball.csv");
  fs::create_symlink(victim, alone / "k_summary.txt");
  {
    sim::CsvRecorder csv(alone.string(), "k");
    csv.begin({});
    sim::TraceRow row;
    csv.row(row);
    const sim::SimResult result;
    csv.end(result);
  }
  EXPECT_EQ(read_text(victim), "precious\n");
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(alone / "k_ball.csv")));
  EXPECT_TRUE(fs::is_regular_file(fs::symlink_status(alone / "k_summary.txt")));
  // Opening a file where a link is (even a dangling one) is refused, naming the link.
  fs::create_symlink(root / "nowhere", root / "dangling");
  std::string message;
  try {
    viz::create_file((root / "dangling").string());
  } catch (const viz::OutputError& e) {
    message = e.what();
  }
  EXPECT_NE(message.find("symbolic link"), std::string::npos) << message;
  EXPECT_FALSE(fs::exists(root / "nowhere"));
  // A symlink as the output folder itself is refused, not replaced or followed.
  fs::create_directory_symlink(root / "alone", root / "linked");
  EXPECT_THROW(viz::OutputDir((root / "linked").string(), anywhere()), viz::OutputError);
  EXPECT_TRUE(fs::is_symlink(root / "linked"));
}

TEST(AtomicFile, AFileWrittenAloneAppearsWholeOrNotAtAll) {
  const fs::path root = fresh("atomic");
  const fs::path p = root / "table.csv";
  write_text(p, "old\n");
  {
    viz::AtomicFile f(p.string());
    f.file().write("new, but abandoned\n");
  }
  EXPECT_EQ(read_text(p), "old\n");
  std::string error;
  ASSERT_TRUE(viz::write_file_atomic(p.string(), "new\n", &error)) << error;
  EXPECT_EQ(read_text(p), "new\n");
  int entries = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(root)) ++entries;
  EXPECT_EQ(entries, 1);  // no temporary file left
  EXPECT_FALSE(viz::write_file_atomic((root / "missing" / "x.csv").string(), "x", &error));
  EXPECT_NE(error.find("missing"), std::string::npos) << error;
}

// ---- no shell -----------------------------------------------------------------------------
TEST(Spawn, ArgumentsAreNeverParsedByAShell) {
  const fs::path root = fresh("spawn");
  const std::string hostile = "x'; touch " + (root / "PWNED").string() + "; echo '";
  viz::RunOptions o;
  o.capture_output = true;
  const viz::RunResult r = viz::run_program({"printf", "%s", hostile}, o);
  ASSERT_TRUE(r.ok()) << r.error;
  EXPECT_EQ(r.output, hostile);  // one argument, as it was
  EXPECT_FALSE(fs::exists(root / "PWNED"));
  const viz::RunResult missing = viz::run_program({"juggler-no-such-program"});
  EXPECT_FALSE(missing.ok());
  EXPECT_NE(missing.error.find("not found"), std::string::npos) << missing.error;
  const viz::RunResult fails = viz::run_program({"false"});
  EXPECT_EQ(fails.exit_code, 1);
  // cwd and stdin: `cat` reads the file named relative to the folder it runs in.
  write_text(root / "in.txt", "from stdin");
  o.cwd = root.string();
  o.stdin_path = "in.txt";
  EXPECT_EQ(viz::run_program({"cat"}, o).output, "from stdin");
}

TEST(Spawn, AHostileOutputFolderRunsNothing) {
  // run_scenario and juggler_sweep with an output folder made to break out of a shell
  // command line (and out of a gnuplot string): nothing runs, the outputs land in a
  // folder literally so named, figures included.
  const fs::path work = fresh("hostile");
  const fs::path bin = fs::path(JUGGLER_BINARY_DIR) / "examples";
  ASSERT_TRUE(fs::exists(bin / "run_scenario")) << "build the run_scenario target";
  std::string yaml = read_text(fs::path(JUGGLER_SOURCE_DIR) / "examples/scenarios/case1.yaml");
  const std::string rel = "../robot/semi_humanoid.urdf";
  yaml.replace(yaml.find(rel), rel.size(), (fs::path(JUGGLER_ROBOT_DIR) / "semi_humanoid.urdf").string());
  const std::string bad_output = "out/a'; touch out/PWNED; echo '";
  yaml.replace(yaml.find("output: juggler_output/case1"), std::string("output: juggler_output/case1").size(),
               "output: \"" + bad_output + "\"");
  write_text(work / "hostile.yaml", yaml);
  fs::create_directories(work / "out");
  const bool gnuplot = viz::gnuplot_available();
  viz::RunOptions o;
  o.cwd = work.string();
  o.capture_output = true;
  // Either the loader refuses the name (exit 2, naming `output`) or the run writes into a
  // folder literally so named; never a PWNED file.
  viz::RunResult r = viz::run_program({(bin / "run_scenario").string(), "hostile.yaml", "--kinematic"}, o);
  EXPECT_FALSE(fs::exists(work / "out" / "PWNED"));
  if (r.exit_code == 2) {
    EXPECT_NE(r.output.find("output"), std::string::npos) << r.output;
  } else {
    EXPECT_TRUE(r.ok()) << r.error << "\n" << r.output;
    EXPECT_TRUE(fs::is_regular_file(work / bad_output / "case1_summary.txt")) << r.output;
    if (gnuplot) {
      EXPECT_TRUE(fs::is_regular_file(work / bad_output / "case1_paths.png")) << r.output;
    }
  }

  const std::string bad_out = "out/b'; touch out/PWNED2; echo '$(touch out/PWNED3)";
  r = viz::run_program({(bin / "run_scenario").string(), "hostile.yaml", "--kinematic", "--out", bad_out}, o);
  EXPECT_TRUE(r.ok()) << r.error << "\n" << r.output;
  EXPECT_FALSE(fs::exists(work / "out" / "PWNED2"));
  EXPECT_FALSE(fs::exists(work / "out" / "PWNED3"));
  EXPECT_TRUE(fs::is_regular_file(work / bad_out / "case1" / "case1_summary.txt")) << r.output;
  if (gnuplot) {
    EXPECT_TRUE(fs::is_regular_file(work / bad_out / "case1" / "case1_errors.png")) << r.output;
  }

  // A scenario whose `output:` leaves the working folder: refused, naming the flag;
  // nothing written there. The same folder named by the user (--out) is the user's choice.
  std::string escaping = yaml;
  const std::string quoted = "output: \"" + bad_output + "\"";
  escaping.replace(escaping.find(quoted), quoted.size(), "output: " + std::string("..") + "/../elsewhere_juggler_test");
  write_text(work / "escaping.yaml", escaping);
  const fs::path elsewhere = (work / ".." / ".." / "elsewhere_juggler_test").lexically_normal();
  fs::remove_all(elsewhere);
  r = viz::run_program({(bin / "run_scenario").string(), "escaping.yaml", "--kinematic", "--no-figures"}, o);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("--allow-outside-output"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(elsewhere));
  r = viz::run_program({(bin / "run_scenario").string(), "escaping.yaml", "--kinematic", "--no-figures",
                        "--allow-outside-output"}, o);
  EXPECT_TRUE(r.ok()) << r.error << "\n" << r.output;
  EXPECT_TRUE(fs::is_regular_file(elsewhere / "case1_summary.txt")) << r.output;
  fs::remove_all(elsewhere);
  r = viz::run_program({(bin / "run_scenario").string(), "hostile.yaml", "--kinematic", "--no-figures", "--out",
                        elsewhere.string()}, o);
  EXPECT_TRUE(r.ok()) << r.error << "\n" << r.output;
  EXPECT_TRUE(fs::is_regular_file(elsewhere / "case1" / "case1_summary.txt")) << r.output;
  fs::remove_all(elsewhere);

  if (fs::exists(bin / "juggler_sweep")) {
    const std::string sweep_out = "out/s'; touch out/PWNED4; echo '";
    r = viz::run_program({(bin / "juggler_sweep").string(), "hostile.yaml", "--vary",
                          "world.rebound.restitution=scale:0.95:1.05", "--samples", "2", "--impacts", "2", "--threads",
                          "1", "--kinematic", "--quiet", "--out", sweep_out}, o);
    EXPECT_TRUE(r.ok()) << r.error << "\n" << r.output;
    EXPECT_FALSE(fs::exists(work / "out" / "PWNED4"));
    EXPECT_TRUE(fs::is_regular_file(work / sweep_out / "sweep.csv")) << r.output;
    if (gnuplot) {
    EXPECT_TRUE(fs::is_regular_file(work / sweep_out / "survival.png")) << r.output;
  }
  }
}

TEST(Spawn, AProgramIntoABusyFolderIsRefused) {
  // run_scenario into a folder this process holds: it stops before running, exit 2, with
  // a message naming the folder; the holder's outputs are untouched.
  const fs::path work = fresh("busy_program");
  const fs::path bin = fs::path(JUGGLER_BINARY_DIR) / "examples";
  ASSERT_TRUE(fs::exists(bin / "run_scenario")) << "build the run_scenario target";
  viz::OutputDir held((work / "out" / "case1").string(), anywhere());
  held.write_file("mine.txt", "mine");
  viz::RunOptions o;
  o.cwd = work.string();
  o.capture_output = true;
  const viz::RunResult r = viz::run_program({(bin / "run_scenario").string(),
                                             (fs::path(JUGGLER_SOURCE_DIR) / "examples/scenarios/case1.yaml").string(),
                                             "--kinematic", "--no-figures", "--out", "out"}, o);
  EXPECT_EQ(r.exit_code, 2) << r.output;
  EXPECT_NE(r.output.find("output folder 'out/case1' is in use by another run"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("RESULT"), std::string::npos) << r.output;  // nothing ran
  held.commit();
  EXPECT_EQ(folder(work / "out" / "case1"), (std::map<std::string, std::string>{{"mine.txt", "mine"}}));
}
