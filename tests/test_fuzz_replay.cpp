// Replays every seed of fuzz/corpus/<target>/ and every past crash reproducer of
// fuzz/regressions/<target>/ through the fuzz targets' entries (fuzz/fuzz_entries.h) as
// ordinary tests, so that a fixed crash stays fixed without clang (docs/bad_input.md). A target's
// entry returns "" when the API kept its promises for that input (an error with a
// message, or a result satisfying the invariants), else what broke. Each reproducer also
// has its verdict in fuzz/regressions/<target>.expect (the error it must get, or that it
// loads): a reproducer must be refused for the right reason, not merely not crash.
// The reproducers too large to store (the 10,000-link chain, the 40,000-deep
// nesting) and the one that is not a file's content (a directory) are built here.
#include <gtest/gtest.h>

#include <gmock/gmock.h>
#include <sys/stat.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <map>
#include <sstream>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include "../fuzz/fuzz_entries.h"
#include "../fuzz/mutators.h"

namespace {

namespace fs = std::filesystem;

std::vector<fs::path> files_of(const std::string& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && e.path().filename().string()[0] != '.') out.push_back(e.path());  // not .gitkeep
  std::sort(out.begin(), out.end());
  return out;
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

/// <file> TAB <expected part of the outcome> per line; '#' starts a comment line.
std::map<std::string, std::string> expectations(const std::string& path) {
  std::map<std::string, std::string> out;
  std::ifstream in(path);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    const auto tab = line.find('\t');
    if (tab == std::string::npos) {
      ADD_FAILURE() << path << ": a line without a tab: " << line;
      continue;
    }
    out[line.substr(0, tab)] = line.substr(tab + 1);
  }
  return out;
}

std::string outcome_of(juggler::fuzz::Entry entry, const std::string& bytes, std::string* broken = nullptr) {
  std::string outcome;
  const std::string b = entry(reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size(), &outcome);
  if (broken) *broken = b;
  return outcome;
}

class FuzzReplay : public ::testing::TestWithParam<const char*> {};

TEST_P(FuzzReplay, EveryCorpusAndRegressionFileKeepsTheInvariants) {
  const std::string target = GetParam();
  const juggler::fuzz::Entry entry = juggler::fuzz::entry(target);
  ASSERT_NE(entry, nullptr);
  const std::string root = std::string(JUGGLER_SOURCE_DIR) + "/fuzz/";
  const std::vector<fs::path> corpus = files_of(root + "corpus/" + target);
  const std::vector<fs::path> regressions = files_of(root + "regressions/" + target);
  std::map<std::string, std::string> expected = expectations(root + "regressions/" + target + ".expect");
  EXPECT_GE(corpus.size(), 5u) << "the seed corpus of " << target << " is missing";
  EXPECT_GE(regressions.size(), 1u) << "the regressions of " << target << " are missing";
  for (const fs::path& p : corpus) {
    std::string broken;
    outcome_of(entry, read_bytes(p), &broken);
    EXPECT_EQ(broken, "") << p;
  }
  for (const fs::path& p : regressions) {
    std::string broken;
    const std::string outcome = outcome_of(entry, read_bytes(p), &broken);
    EXPECT_EQ(broken, "") << p;
    const auto e = expected.find(p.filename().string());
    if (e == expected.end()) {
      ADD_FAILURE() << p << " has no verdict in regressions/" << target << ".expect (its outcome: " << outcome << ")";
      continue;
    }
    EXPECT_NE(outcome.find(e->second), std::string::npos) << p << "\n  outcome: " << outcome << "\n  expected: " << e->second;
    expected.erase(e);
  }
  for (const auto& [file, verdict] : expected) ADD_FAILURE() << target << ".expect names a missing file " << file;
  std::printf("%s: %zu corpus files, %zu regressions replayed\n", target.c_str(), corpus.size(), regressions.size());
}

// The shipped seeds are what they claim: the valid ones load, so the fuzzers start from
// inputs that reach past the validation.
TEST(FuzzReplay, ValidSeedsAreAccepted) {
  const std::string root = std::string(JUGGLER_SOURCE_DIR) + "/fuzz/corpus/";
  for (const char* f : {"minimal.urdf", "chain3.urdf", "toy.urdf", "chain40.urdf", "semi_humanoid.urdf", "inertial.urdf"})
    EXPECT_EQ(outcome_of(&juggler::fuzz::urdf_entry, read_bytes(root + "urdf/" + f)).rfind("loaded: ", 0), 0u) << f;
  EXPECT_EQ(outcome_of(&juggler::fuzz::urdf_entry, read_bytes(root + "urdf/chain3.urdf")), "loaded: 3 joints");
  for (const char* f : {"case1.yaml", "case2.yaml", "case3_paper.yaml", "dual_ur5_case1.yaml", "kinematic_explicit.yaml"})
    EXPECT_EQ(outcome_of(&juggler::fuzz::scenario_entry, read_bytes(root + "scenario/" + f)).rfind("parsed: ", 0), 0u)
        << f;
  EXPECT_EQ(outcome_of(&juggler::fuzz::impact_entry, read_bytes(root + "impact/case1_raw")), "status: ok");
}

// The reproducers that are generated rather than stored.
std::string planar_chain(int links) {
  std::string x = "<robot name=\"chain\">";
  for (int i = 0; i < links; ++i) x += "<link name=\"l" + std::to_string(i) + "\"/>";
  for (int i = 1; i < links; ++i)
    x += "<joint name=\"j" + std::to_string(i) + "\" type=\"revolute\"><parent link=\"l" + std::to_string(i - 1) +
         "\"/><child link=\"l" + std::to_string(i) +
         "\"/><origin xyz=\"0.001 0 0\"/><axis xyz=\"0 0 1\"/><limit lower=\"-1\" upper=\"1\" effort=\"1\" velocity=\"1\"/></joint>";
  return x + "</robot>";
}

TEST(FuzzRegressions, TenThousandLinkChainIsRefusedPastTheDepthLimit) {
  std::string broken;
  const std::string outcome = outcome_of(&juggler::fuzz::urdf_entry, planar_chain(10000), &broken);
  EXPECT_EQ(broken, "");
  EXPECT_NE(outcome.find("error: URDF: the kinematic tree is 10000 links deep (root 'l0' to link 'l9999'), more than "
                         "UrdfLoadOptions::max_tree_depth = 1000"),
            std::string::npos)
      << outcome;
  EXPECT_EQ(outcome_of(&juggler::fuzz::urdf_entry, planar_chain(1000), &broken), "loaded: 999 joints");
  EXPECT_EQ(broken, "");
}

TEST(FuzzRegressions, FortyThousandNestedElementsAreRefusedBeforeParsing) {
  std::string xml = "<robot name=\"deep\">";
  for (int i = 0; i < 40000; ++i) xml += "<a>";
  for (int i = 0; i < 40000; ++i) xml += "</a>";
  xml += "</robot>";
  std::string broken;
  const std::string outcome = outcome_of(&juggler::fuzz::urdf_entry, xml, &broken);
  EXPECT_EQ(broken, "");
  EXPECT_NE(outcome.find("error: URDF: elements nested more than 64 deep at line 1, column 209"), std::string::npos)
      << outcome;
}

TEST(FuzzRegressions, ADirectoryGivenAsTheRobotFileIsNamedAsSuch) {
  const std::string dir = std::string(JUGGLER_SOURCE_DIR) + "/fuzz/corpus";
  try {
    juggler::robot::load_urdf_file(dir);
    ADD_FAILURE() << "a directory loaded as a URDF";
  } catch (const std::runtime_error& e) {
    EXPECT_EQ(std::string(e.what()), "URDF: file '" + dir + "': is a folder (directory), not a regular file");
  }
}

// The time review's reproducers that are not stored: a 3.2 MB attribute flood (more than
// a minute in TinyXML's quadratic duplicate check), 4 MiB of empty elements (3.5 s), and
// the inputs that are not regular files or too large to read (a FIFO blocked forever,
// /dev/zero read until memory ran out, a 16 MB scenario): each refused in well under 1 s.
TEST(FuzzRegressions, FloodsAndFilesThatAreNotFilesAreRefusedFast) {
  std::string flood = "<robot name=\"r\"><link name=\"a\" ";
  for (int i = 0; i < 300000; ++i) flood += "a" + std::to_string(i) + "=\"\" ";
  flood += "/></robot>";
  std::string empties = "<robot name=\"r\"><link name=\"a\"/>";
  while (empties.size() < (std::size_t{4} << 20) - 16) empties += "<x/>";
  empties += "</robot>";
  const auto t0 = std::chrono::steady_clock::now();
  std::string broken;
  EXPECT_THAT(outcome_of(&juggler::fuzz::urdf_entry, flood, &broken),
              ::testing::HasSubstr("error: URDF: an element at line 1, column 17 has more than 64 attributes"));
  EXPECT_EQ(broken, "");
  EXPECT_THAT(outcome_of(&juggler::fuzz::urdf_entry, empties, &broken),
              ::testing::HasSubstr("more than 200000 XML elements and attributes"));
  EXPECT_EQ(broken, "");

  const std::string dir = std::string(JUGGLER_BINARY_DIR) + "/test_fuzz_replay_files";
  fs::create_directories(dir);
  const std::string fifo = dir + "/fifo";
  std::remove(fifo.c_str());
  ASSERT_EQ(mkfifo(fifo.c_str(), 0600), 0);
  const std::string big = dir + "/big.yaml";
  {
    std::ofstream f(big, std::ios::binary);
    f << "name: big\nball: {position: [";
    for (int i = 0; i < 8000000; ++i) f << "0,";
    f << "0]}\n";
  }
  auto urdf_error = [](const std::string& path) {
    try {
      juggler::robot::load_urdf_file(path);
    } catch (const std::runtime_error& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  auto scenario_error = [](const std::string& path) {
    try {
      juggler::sim::load_scenario(path);
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string("(loaded)");
  };
  EXPECT_EQ(urdf_error(fifo), "URDF: file '" + fifo + "': is a FIFO (named pipe), not a regular file");
  EXPECT_EQ(urdf_error("/dev/zero"), "URDF: file '/dev/zero': is a character device, not a regular file");
  EXPECT_EQ(scenario_error(fifo), "scenario file '" + fifo + "': is a FIFO (named pipe), not a regular file");
  EXPECT_EQ(scenario_error("/dev/zero"), "scenario file '/dev/zero': is a character device, not a regular file");
  EXPECT_EQ(scenario_error(dir), "scenario file '" + dir + "': is a folder (directory), not a regular file");
  EXPECT_EQ(scenario_error(big), "scenario file '" + big + "': 16000032 bytes, more than the limit of 1048576 bytes");
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LT(s, 2.0);
  std::printf("floods and non-files refused in %.3f s\n", s);
  std::remove(fifo.c_str());
  std::remove(big.c_str());
}

// The custom mutators build what they claim (fuzz/mutators.h), and the entries refuse it
// for that reason or accept it within the invariants.
TEST(FuzzMutators, StructuralMutationsBuildFloodsDuplicatesAndDocuments) {
  using juggler::fuzz::Mutation;
  const std::string root = std::string(JUGGLER_SOURCE_DIR) + "/fuzz/corpus/";
  const std::string chain = read_bytes(root + "urdf/chain3.urdf");
  const std::string yaml = read_bytes(root + "scenario/kinematic_explicit.yaml");
  int floods = 0, second_robots = 0, twice = 0;
  for (std::uint32_t seed = 1; seed <= 100; ++seed) {
    for (const Mutation m : {Mutation::kAttributeFlood, Mutation::kDuplicateTag, Mutation::kElementFlood}) {
      std::string t = chain;
      juggler::fuzz::mutate_structure(t, m, seed, 1 << 20);
      EXPECT_GT(t.size(), chain.size());
      std::string broken;
      const std::string outcome = outcome_of(&juggler::fuzz::urdf_entry, t, &broken);
      EXPECT_EQ(broken, "") << outcome;
      floods += outcome.find("has more than 64 attributes") != std::string::npos;
      second_robots += outcome.find("a second <robot> element") != std::string::npos;
      twice += outcome.find("is defined more than once") != std::string::npos;
    }
    for (const Mutation m : {Mutation::kDuplicateKey, Mutation::kSecondDocument, Mutation::kLongList}) {
      std::string t = yaml;
      juggler::fuzz::mutate_structure(t, m, seed, 1 << 20);
      if (m == Mutation::kSecondDocument) {
        EXPECT_NE(t.find("\n---\n"), std::string::npos);
      }
      if (m == Mutation::kLongList) {
        EXPECT_NE(t.find("[0"), std::string::npos);
      }
      if (m == Mutation::kDuplicateKey) {
        EXPECT_GT(std::count(t.begin(), t.end(), '\n'), std::count(yaml.begin(), yaml.end(), '\n'));
      }
      std::string broken;
      outcome_of(&juggler::fuzz::scenario_entry, t, &broken);
      EXPECT_EQ(broken, "");
    }
  }
  EXPECT_GT(floods, 10);
  EXPECT_GT(second_robots, 0);
  EXPECT_GT(twice, 0);
  std::printf("mutations: %d attribute floods, %d second robots, %d duplicates refused\n", floods, second_robots, twice);
}

INSTANTIATE_TEST_SUITE_P(Targets, FuzzReplay, ::testing::Values("urdf", "scenario", "impact"),
                         [](const ::testing::TestParamInfo<const char*>& info) { return std::string(info.param); });

// The entries themselves detect what they promise to detect (a replay that cannot fail
// would prove nothing): a broken invariant is reported, an ordinary error is not.
TEST(FuzzEntries, ClearErrorsPassAndSilentOrMisprefixedOnesAreCaught) {
  const std::string garbage = "\x01\x02 not xml";
  EXPECT_EQ(juggler::fuzz::urdf_entry(reinterpret_cast<const std::uint8_t*>(garbage.data()), garbage.size()), "");
  EXPECT_EQ(outcome_of(&juggler::fuzz::urdf_entry, garbage).rfind("error: URDF: ", 0), 0u);
  const std::runtime_error silent("");
  EXPECT_EQ(juggler::fuzz::check_message(silent, nullptr), "an exception without a message");
  const std::runtime_error wrong_prefix("boom");
  EXPECT_NE(juggler::fuzz::check_message(wrong_prefix, "URDF: "), "");
  // The impact decoder: raw mode reproduces the doubles; scaled mode stays in range.
  std::vector<std::uint8_t> raw(1 + 15 * 8, 0);
  raw[0] = 1;
  const double dt_in = 0.3;
  std::memcpy(&raw[1 + 9 * 8], &dt_in, 8);
  EXPECT_EQ(juggler::fuzz::decode_impact(raw.data(), raw.size()).dt_in, 0.3);
  std::vector<std::uint8_t> scaled(1 + 15 * 8, 0xff);
  scaled[0] = 0;
  const juggler::fuzz::ImpactInput in = juggler::fuzz::decode_impact(scaled.data(), scaled.size());
  EXPECT_GT(in.dt_in, 0.0);
  EXPECT_LE(in.dt_in, 6.0);
  EXPECT_LE(in.measured.v.cwiseAbs().maxCoeff(), 30.0);
  EXPECT_TRUE(in.target.allFinite());
}

}  // namespace
