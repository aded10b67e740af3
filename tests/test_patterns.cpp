// Several balls, the pieces outside the loop (docs/patterns.md): siteswap notation and its
// validity, its compilation into juggling::Pattern's throw lists (case 1 is "1": the same
// schedule and the same run), ball-ball contact against its closed form, and the
// clearance checks on cases built to violate a margin.
#define EIGEN_RUNTIME_NO_MALLOC  // the contact and the clearance checks allocate nothing (below)
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <set>
#include <string>

#include <juggler/ball/ball_contact.h>
#include <juggler/ball/closed_form.h>
#include <juggler/ball/rk4.h>
#include <juggler/juggling/clearance.h>
#include <juggler/juggling/juggler.h>
#include <juggler/juggling/siteswap.h>
#include <juggler/sim/result.h>
#include <juggler/config/scenario.h>

#include "alloc_counter.h"

using namespace juggler;
using ::testing::HasSubstr;

namespace {

sim::Scenario scenario(const std::string& file) {
  return sim::load_scenario(std::string(JUGGLER_SOURCE_DIR) + "/examples/scenarios/" + file);
}

juggling::SiteswapStatus parse(const std::string& text, juggling::Siteswap& s, std::string& message) {
  return juggling::parse_siteswap(text, s, &message);
}

// ---- siteswap ---------------------------------------------------------------------------

TEST(Siteswap, ShippedPatternsAndTheirBalls) {
  const std::map<std::string, int> balls = {{"1", 1}, {"2", 2}, {"31", 2}, {"3", 3}, {"40", 2},
                                            {"441", 3}, {"97531", 5}, {"b", 11}, {"a0", 5}, {"20", 1}};
  for (const auto& [text, n] : balls) {
    juggling::Siteswap s;
    std::string m;
    ASSERT_EQ(parse(text, s, m), juggling::SiteswapStatus::kOk) << text << ": " << m;
    EXPECT_EQ(s.balls, n) << text;
    EXPECT_EQ(s.period(), static_cast<int>(text.size()));
  }
  for (const auto& shipped : juggling::kShippedSiteswaps) {
    juggling::Siteswap s;
    std::string m;
    EXPECT_EQ(parse(shipped.text, s, m), juggling::SiteswapStatus::kOk) << shipped.text;
  }
}

TEST(Siteswap, RefusalsNameWhatIsWrong) {
  juggling::Siteswap s;
  std::string m;
  // "32": 3 on beat 0 lands on beat 3 = 1 (mod 2), 2 on beat 1 lands on beat 3 = 1 too.
  EXPECT_EQ(parse("32", s, m), juggling::SiteswapStatus::kCollision);
  EXPECT_THAT(m, HasSubstr("siteswap \"32\": two balls land on beat 1"));
  EXPECT_THAT(m, HasSubstr("'3' on beat 0 and '2' on beat 1"));
  EXPECT_THAT(m, HasSubstr("mean 2.5 is not a whole number"));
  EXPECT_EQ(s.period(), 0);  // left empty
  // A whole mean is not enough: "321" (mean 2) lands 3 and 2 on beat 0.
  EXPECT_EQ(parse("321", s, m), juggling::SiteswapStatus::kCollision);
  EXPECT_THAT(m, HasSubstr("two balls land on beat 0: the throws '3' on beat 0 and '2' on beat 1"));
  EXPECT_THAT(m, ::testing::Not(HasSubstr("mean")));
  // A ball landing on an empty beat.
  EXPECT_EQ(parse("30", s, m), juggling::SiteswapStatus::kCollision);
  EXPECT_THAT(m, HasSubstr("a ball thrown '3' on beat 0 lands on beat 1, an empty beat ('0')"));
  EXPECT_EQ(parse("", s, m), juggling::SiteswapStatus::kEmpty);
  EXPECT_EQ(parse("3 1", s, m), juggling::SiteswapStatus::kBadCharacter);
  EXPECT_THAT(m, HasSubstr("character ' ' at position 1"));
  EXPECT_EQ(parse("3A", s, m), juggling::SiteswapStatus::kBadCharacter);
  EXPECT_EQ(parse(std::string("3\n"), s, m), juggling::SiteswapStatus::kBadCharacter);
  EXPECT_THAT(m, HasSubstr("\\xa"));  // a control character is shown escaped
  EXPECT_EQ(parse("00", s, m), juggling::SiteswapStatus::kNoBall);
  EXPECT_EQ(parse(std::string(65, '1'), s, m), juggling::SiteswapStatus::kTooLong);
  EXPECT_THROW(juggling::compile_siteswap("32", juggling::SiteswapOptions()), std::invalid_argument);
  try {
    juggling::compile_siteswap("32", juggling::SiteswapOptions());
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("two balls land on beat 1"));
  }
}

// The number of juggling sequences of period n with exactly b balls, rotations counted
// apart, is (b + 1)^n - b^n (Buhler, Eisenbud, Graham and Wright, "Juggling drops and
// descents", Amer. Math. Monthly 101, 1994). Every such sequence has throws <= b n.
TEST(Siteswap, ValidityCountsMatchTheClosedForm) {
  for (int n = 1; n <= 3; ++n)
    for (int b = 1; b <= 3; ++b) {
      const int top = b * n;
      int total = 1;
      for (int i = 0; i < n; ++i) total *= top + 1;
      long valid = 0;
      for (int code = 0; code < total; ++code) {
        std::string text;
        for (int i = 0, c = code; i < n; ++i, c /= top + 1) {
          const int d = c % (top + 1);
          text += static_cast<char>(d < 10 ? '0' + d : 'a' + d - 10);
        }
        juggling::Siteswap s;
        if (juggling::parse_siteswap(text, s) == juggling::SiteswapStatus::kOk && s.balls == b) ++valid;
      }
      const long expected = std::lround(std::pow(b + 1, n) - std::pow(b, n));
      EXPECT_EQ(valid, expected) << "period " << n << ", " << b << " balls";
    }
}

// The compiled throw list, followed impact by impact: each impact receives exactly one
// ball (after the first cycles fill the pattern), the balls seen are the pattern's count,
// a throw lands on the paddle its parity says, and its flight is n beats.
void expect_consistent(const std::string& text, double beat) {
  juggling::SiteswapOptions o;
  o.beat = beat;
  const juggling::Pattern p = juggling::compile_siteswap(text, o);
  juggling::Siteswap s;
  ASSERT_EQ(juggling::parse_siteswap(text, s), juggling::SiteswapStatus::kOk);
  EXPECT_EQ(p.balls, s.balls);
  const int m = static_cast<int>(p.throws.size());
  // The mean of next_impact over a cycle is the ball count (the siteswap of the impacts).
  int sum = 0;
  for (const auto& t : p.throws) sum += t.next_impact;
  EXPECT_EQ(sum, s.balls * m) << text;
  // Impact times, beat by beat: the non-empty beats of lcm(period, 2).
  std::vector<long> beat_of;  // impact j (from 1) is on beat beat_of[j - 1]
  for (long b = 0; static_cast<int>(beat_of.size()) < 40 * m; ++b)
    if (s.at(b) != 0) beat_of.push_back(b);
  std::map<int, int> arriving;  // impact -> ball
  int balls = 0;
  for (int j = 1; j <= 30 * m; ++j) {
    const juggling::Throw& t = p.at(j);
    const long b = beat_of[static_cast<std::size_t>(j - 1)];
    EXPECT_EQ(t.hand, juggling::Siteswap::hand(b, juggling::kRight)) << text << " impact " << j;
    EXPECT_NEAR(p.interval(j), (beat_of[static_cast<std::size_t>(j)] - b) * beat, 1e-12);
    EXPECT_NEAR(p.flight(j), s.at(b) * beat, 1e-12) << text << " impact " << j;
    const int lands = j + t.next_impact;
    EXPECT_EQ(beat_of[static_cast<std::size_t>(lands - 1)], b + s.at(b)) << text << " impact " << j;
    EXPECT_EQ(p.at(lands).hand == t.hand, s.at(b) % 2 == 0) << text << ": odd crosses, even returns";
    int ball;
    if (auto it = arriving.find(j); it != arriving.end()) {
      ball = it->second;
      arriving.erase(it);
    } else {
      ball = balls++;  // a new ball enters
    }
    EXPECT_TRUE(arriving.emplace(lands, ball).second) << text << ": two balls land on impact " << lands;
  }
  EXPECT_EQ(balls, s.balls) << text;
}

TEST(Siteswap, CompilesIntoAConsistentThrowList) {
  for (const auto& shipped : juggling::kShippedSiteswaps) expect_consistent(shipped.text, shipped.beat);
  for (const char* t : {"441", "97531", "20", "a0", "501"}) expect_consistent(t, 0.1);
  // "40" at 0.15 s: the right paddle alone, every 2 beats, each ball 4 beats in the air.
  juggling::SiteswapOptions o;
  o.beat = 0.15;
  const juggling::Pattern p = juggling::compile_siteswap("40", o);
  ASSERT_EQ(p.throws.size(), 1u);
  EXPECT_EQ(p.throws[0].hand, juggling::kRight);
  EXPECT_NEAR(p.throws[0].interval, 0.3, 1e-15);
  EXPECT_EQ(p.throws[0].next_impact, 2);
  EXPECT_NEAR(p.flight(1), 0.6, 1e-15);
  juggling::Siteswap s;
  ASSERT_EQ(juggling::parse_siteswap("40", s), juggling::SiteswapStatus::kOk);
  EXPECT_EQ(s.min_paddle_gap(), 2);
  ASSERT_EQ(juggling::parse_siteswap("3", s), juggling::SiteswapStatus::kOk);
  EXPECT_EQ(s.min_paddle_gap(), 2);
  ASSERT_EQ(juggling::parse_siteswap("501", s), juggling::SiteswapStatus::kOk);  // beats R5 L0 R1 L5 R0 L1
  EXPECT_EQ(s.min_paddle_gap(), 2);
  // The rise of a throw: g (n beat)^2 / 8; "1" at 0.5 s is case 1's 0.3066 m.
  EXPECT_NEAR(juggling::siteswap_rise(1, 0.5), kGravity * 0.25 / 8.0, 1e-15);
  EXPECT_NEAR(juggling::siteswap_rise(1, 0.5), 0.3066, 1e-4);
}

TEST(Siteswap, TargetsAndPlacements) {
  juggling::SiteswapOptions o;
  o.beat = 0.25;
  o.has_placement = {true, true};
  o.placements = {Vec3(0.0, 0.0, 0.0), Vec3(0.7, 0.0, 0.0)};
  const juggling::Pattern p = juggling::compile_siteswap("31", o);  // R3 (lands L), L1 (lands R)
  ASSERT_EQ(p.throws.size(), 2u);
  EXPECT_TRUE(p.throws[0].has_target);
  EXPECT_EQ(p.throws[0].target, Vec3(0.7, 0.0, 0.0));
  EXPECT_EQ(p.throws[1].target, Vec3(0.0, 0.0, 0.0));
  o.targets = {Vec3(1, 2, 3)};  // one per beat: the period is 2
  EXPECT_THROW(juggling::compile_siteswap("31", o), std::invalid_argument);
  o.targets = {Vec3(1, 2, 3), Vec3(4, 5, 6)};
  const juggling::Pattern q = juggling::compile_siteswap("31", o);  // targets win over placements
  EXPECT_EQ(q.throws[0].target, Vec3(1, 2, 3));
  EXPECT_EQ(q.throws[1].target, Vec3(4, 5, 6));
  o.targets.clear();
  o.beat = 2.0;  // "31": a 3-beat flight of 6 s
  try {
    juggling::compile_siteswap("31", o);
    ADD_FAILURE() << "a 6 s flight compiled";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("SiteswapOptions.beat = 2"));
  }
  // Without targets: the case studies' rule.
  const juggling::Pattern r = juggling::compile_siteswap("1", juggling::SiteswapOptions());
  EXPECT_FALSE(r.throws[0].has_target);
}

TEST(Siteswap, TheLoopRefusesSeveralBalls) {
  juggling::JugglerConfig c;
  juggling::SiteswapOptions o;
  o.beat = 0.25;
  c.schedule.pattern = std::make_shared<const juggling::Pattern>(juggling::compile_siteswap("31", o));
  try {
    c.validate();
    ADD_FAILURE() << "a two-ball pattern accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("JugglerConfig.schedule.pattern.balls = 2"));
    EXPECT_THAT(e.what(), HasSubstr("pattern 'siteswap 31' juggles 2 balls, and this loop juggles one"));
  }
  EXPECT_THROW(juggling::make_default_juggler(c), std::invalid_argument);
  o.beat = 0.5;
  c.schedule.pattern = std::make_shared<const juggling::Pattern>(juggling::compile_siteswap("1", o));
  EXPECT_NO_THROW(c.validate());
  // A one-ball pattern cannot claim a ball hit later than the next impact.
  juggling::Pattern bad = juggling::compile_siteswap("1", o);
  bad.throws[0].next_impact = 2;
  EXPECT_THROW(bad.validate(), std::invalid_argument);
}

TEST(Siteswap, ScenarioKey) {
  const std::string head = "ball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\npaddles: kinematic\n";
  const sim::Scenario s = sim::parse_scenario(
      head + "pattern: {siteswap: \"20\", beat: 0.25, start_hand: left, impacts: 6, placements: {left: [0.7, 0, 0]}}\n",
      ".", "s.yaml");
  ASSERT_TRUE(s.loop.schedule.pattern);
  const juggling::Pattern& p = *s.loop.schedule.pattern;
  EXPECT_EQ(p.balls, 1);
  ASSERT_EQ(p.throws.size(), 1u);
  EXPECT_EQ(p.throws[0].hand, juggling::kLeft);
  EXPECT_NEAR(p.throws[0].interval, 0.5, 1e-15);
  EXPECT_EQ(p.throws[0].target, Vec3(0.7, 0, 0));
  EXPECT_EQ(p.impact_count(), 6);
  auto error = [&](const std::string& pattern) {
    try {
      sim::Scenario t = sim::parse_scenario(head + "pattern: " + pattern + "\n", ".", "s.yaml");
      t.validate();
    } catch (const std::exception& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  EXPECT_THAT(error("{siteswap: \"32\", beat: 0.25}"), HasSubstr("pattern.siteswap: siteswap \"32\": two balls land on beat 1"));
  EXPECT_THAT(error("{siteswap: \"31\", beat: 0.25}"), HasSubstr("juggles 2 balls, and this loop juggles one"));
  EXPECT_THAT(error("{siteswap: 31, beat: 0.25}"), HasSubstr("juggles 2 balls"));  // unquoted: the same text
  EXPECT_THAT(error("{siteswap: \"1\"}"), HasSubstr("pattern.beat: missing"));
  EXPECT_THAT(error("{siteswap: \"1\", beat: 0.5, throws: [{interval: 0.5}]}"), HasSubstr("either siteswap or throws"));
  EXPECT_THAT(error("{beat: 0.5, throws: [{interval: 0.5}]}"), HasSubstr("pattern.beat: needs pattern.siteswap"));
  EXPECT_THAT(error("{siteswap: \"1\", beat: 0.5, placements: {middle: [0, 0, 0]}}"),
              HasSubstr("pattern.placements.middle: unknown key"));
  EXPECT_THAT(error("{siteswap: \"1\", beat: 0.5, targets: [[0, 0, 0], [1, 1, 1]]}"), HasSubstr("targets"));
}

// Case 1 (docs/model.md section 7) is "1": compiled with case 1's beat, first flight and
// first target, the schedule answers every question of the loop as case1.yaml's does,
// and the closed-loop run (robot in the loop) gives the same impacts, to the bit.
TEST(Siteswap, CaseOneIsSiteswapOne) {
  const sim::Scenario a = scenario("case1.yaml");
  const sim::Scenario b = scenario("patterns/siteswap_1.yaml");
  ASSERT_FALSE(a.loop.schedule.pattern);
  ASSERT_TRUE(b.loop.schedule.pattern);
  const juggling::Schedule& A = a.loop.schedule;
  const juggling::Schedule& B = b.loop.schedule;
  ASSERT_EQ(A.impacts(), 10);
  ASSERT_EQ(B.impacts(), A.impacts());
  const Vec3 previous(0.31, -0.02, 0.05);
  for (int j = 1; j <= A.impacts(); ++j) {
    EXPECT_EQ(B.impact_time(j), A.impact_time(j)) << j;
    EXPECT_EQ(B.latest_impact_time(j), A.latest_impact_time(j)) << j;
    EXPECT_EQ(B.dt_in(j), A.dt_in(j)) << j;
    EXPECT_EQ(B.dt_out(j), A.dt_out(j)) << j;
    EXPECT_EQ(B.next_interval(j), A.next_interval(j)) << j;
    EXPECT_EQ(B.has_target(j), A.has_target(j)) << j;
    EXPECT_EQ(B.target(j, previous), A.target(j, previous)) << j;
    EXPECT_EQ(B.hand(j), j % 2 == 1 ? juggling::kLeft : juggling::kRight) << j;  // the first beat is left
  }
  // The same throw list as the shipped alternating pattern (docs/timing.md) but its count.
  const sim::Scenario alt = scenario("patterns/alternating.yaml");
  const juggling::Pattern& P = *B.pattern;
  const juggling::Pattern& Q = *alt.loop.schedule.pattern;
  ASSERT_EQ(P.throws.size(), Q.throws.size());
  for (std::size_t i = 0; i < P.throws.size(); ++i) {
    EXPECT_EQ(P.throws[i].hand, Q.throws[i].hand);
    EXPECT_EQ(P.throws[i].interval, Q.throws[i].interval);
    EXPECT_EQ(P.throws[i].has_target, Q.throws[i].has_target);
    EXPECT_EQ(P.throws[i].next_impact, 1);
  }
  EXPECT_EQ(P.first_interval, Q.first_interval);
  EXPECT_EQ(P.first_target, Q.first_target);
  // The runs: case 1's loop picks the nearest paddle, the pattern's loop its hands: the
  // same paddles, the same plans, the same figures.
  const sim::SimResult ra = sim::run(a), rb = sim::run(b);
  ASSERT_EQ(ra.impacts.size(), 10u);
  ASSERT_EQ(rb.impacts.size(), ra.impacts.size());
  for (std::size_t i = 0; i < ra.impacts.size(); ++i) {
    EXPECT_EQ(rb.impacts[i].paddle, ra.impacts[i].paddle) << i;
    EXPECT_EQ(rb.impacts[i].time, ra.impacts[i].time) << i;
    EXPECT_EQ(rb.impacts[i].error, ra.impacts[i].error) << i;
    EXPECT_EQ(rb.impacts[i].point, ra.impacts[i].point) << i;
  }
  EXPECT_EQ(rb.mean_error, ra.mean_error);
  EXPECT_EQ(rb.max_error, ra.max_error);
  const std::string la = sim::result_line("case1", ra), lb = sim::result_line("case1", rb);
  EXPECT_EQ(lb, la);
  std::printf("%s\n%s (siteswap \"1\")\n", la.c_str(), lb.c_str());
}

// Another one-ball siteswap runs today: "2020" bats the ball on the left paddle every two
// beats (beat 0.25 s: 0.5 s flights), hopping between two targets of its own (one per
// beat; the empty beats' are ignored) 0.1 m apart: a purely vertical hop stops at the
// ball's slow apex, beyond the impact solver's work bound (docs/timing.md,
// one_hand_bounce.yaml). Kinematic paddles.
TEST(Siteswap, AOneBallSiteswapRuns) {
  const sim::Scenario s = sim::parse_scenario(
      "name: siteswap_2020\nball: {position: [0.25, 0, 0.4], velocity: [1.65, -0.2, 0.05]}\npaddles: kinematic\n"
      "pattern: {siteswap: \"2020\", beat: 0.25, start_hand: left, impacts: 20,\n"
      "          targets: [[0.6, 0, 0.05], [0, 0, 0], [0.7, 0, 0], [0, 0, 0]]}\n"
      "timing: {mode: fixed, check: false}\n",
      ".", "s.yaml");
  const sim::SimResult r = sim::run(s);
  EXPECT_TRUE(r.completed()) << r.message;
  EXPECT_EQ(r.drops, 0);
  EXPECT_EQ(r.impact_count, 20);
  for (const auto& i : r.impacts) {
    EXPECT_EQ(i.paddle, juggling::kLeft) << i.index;
    if (i.index > 1) {
      EXPECT_NEAR(i.time - r.impacts[static_cast<std::size_t>(i.index - 2)].time, 0.5, 1e-3);
    }
  }
  EXPECT_LT(r.max_error, 1e-6);  // within 1e-3 mm of its target (kinematic, exact state)
  std::printf("%s\nmax error %.3g m\n", sim::result_line("siteswap_2020", r).c_str(), r.max_error);
}

// ---- ball-ball contact ---------------------------------------------------------------------

ball::BallParams ball_of(double mass, double radius = 0.02) {
  ball::BallParams p;
  p.mass = mass;
  p.radius = radius;
  return p;
}

// Head on, along x: v_a' = (m_a v_a + m_b v_b - m_b e (v_a - v_b)) / (m_a + m_b),
//                  v_b' = (m_a v_a + m_b v_b + m_a e (v_a - v_b)) / (m_a + m_b).
TEST(BallContact, HeadOnAgainstTheClosedForm) {
  for (const auto& [ma, mb] : {std::pair<double, double>{2.7e-3, 2.7e-3}, {2.7e-3, 8.1e-3}, {0.1, 2.7e-3}})
    for (const double e : {1.0, 0.9, 0.5, 0.0}) {
      const ball::BallParams pa = ball_of(ma), pb = ball_of(mb, 0.03);
      const double va = 2.0, vb = -0.5;
      const ball::BallState xa(Vec3(0, 0, 1), Vec3(va, 0, 0)), xb(Vec3(0.05, 0, 1), Vec3(vb, 0, 0));
      const ball::BallContactResult r = ball::ball_contact(pa, xa, pb, xb, {e, 0.0});
      ASSERT_EQ(r.status, ball::ReboundStatus::kOk);
      const double P = ma * va + mb * vb;
      EXPECT_NEAR(r.a.v.x(), (P - mb * e * (va - vb)) / (ma + mb), 1e-12);
      EXPECT_NEAR(r.b.v.x(), (P + ma * e * (va - vb)) / (ma + mb), 1e-12);
      EXPECT_NEAR(ma * r.a.v.x() + mb * r.b.v.x(), P, 1e-15);                 // momentum
      EXPECT_NEAR(r.b.v.x() - r.a.v.x(), e * (va - vb), 1e-12);               // relative normal velocity reversed, times e
      EXPECT_NEAR(r.a.v.tail<2>().norm() + r.b.v.tail<2>().norm(), 0.0, 1e-15);
      EXPECT_NEAR(r.normal_impulse, (1 + e) * ma * mb / (ma + mb) * (va - vb), 1e-15);
      EXPECT_EQ(r.a.w, Vec3::Zero());
      // Equal masses and e = 1: the velocities are exchanged.
      if (ma == mb && e == 1.0) {
        EXPECT_NEAR(r.a.v.x(), vb, 1e-15);
        EXPECT_NEAR(r.b.v.x(), va, 1e-15);
      }
    }
  // Separating: no impact, nothing changed.
  const ball::BallState xa(Vec3(0, 0, 1), Vec3(-1, 0, 0)), xb(Vec3(0.04, 0, 1), Vec3(1, 0, 0));
  const ball::BallContactResult s = ball::ball_contact(ball_of(2.7e-3), xa, ball_of(2.7e-3), xb);
  EXPECT_EQ(s.status, ball::ReboundStatus::kNotApproaching);
  EXPECT_EQ(s.a.v, xa.v);
  EXPECT_EQ(ball::ball_contact(ball_of(2.7e-3), xa, ball_of(2.7e-3), xa).status, ball::ReboundStatus::kInvalidInput);
  ball::BallState nan = xb;
  nan.v.x() = std::nan("");
  EXPECT_EQ(ball::ball_contact(ball_of(2.7e-3), xa, ball_of(2.7e-3), nan).status, ball::ReboundStatus::kInvalidInput);
  EXPECT_EQ(ball::ball_contact(ball_of(2.7e-3), xa, ball_of(2.7e-3), xb, {1.5, 0.0}).status,
            ball::ReboundStatus::kInvalidInput);
}

// Oblique, at 45 degrees in the xy plane: frictionless, the tangential velocities are kept
// and the normal ones follow the head-on formula; with friction, linear and angular
// momentum (about the contact point) are conserved, energy drops, and the slip stops
// (enough friction) or the tangential impulse is mu J_n (too little).
TEST(BallContact, Oblique) {
  const ball::BallParams pa = ball_of(2.7e-3), pb = ball_of(5.4e-3, 0.025);
  const Vec3 n = Vec3(1, 1, 0).normalized();
  const Vec3 ca = Vec3(0, 0, 1), cb = ca + (pa.radius + pb.radius) * n;
  const ball::BallState xa(ca, Vec3(2.0, 0.0, 0.3), Vec3(0, 0, 30)), xb(cb, Vec3(0.0, -0.5, 0.0), Vec3(5, 0, 0));
  const double e = 0.8;
  const ball::BallContactResult r0 = ball::ball_contact(pa, xa, pb, xb, {e, 0.0});
  ASSERT_EQ(r0.status, ball::ReboundStatus::kOk);
  const double ua = xa.v.dot(n), ub = xb.v.dot(n), ma = pa.mass, mb = pb.mass;
  EXPECT_NEAR(r0.a.v.dot(n), (ma * ua + mb * ub - mb * e * (ua - ub)) / (ma + mb), 1e-12);
  EXPECT_NEAR(r0.b.v.dot(n), (ma * ua + mb * ub + ma * e * (ua - ub)) / (ma + mb), 1e-12);
  EXPECT_NEAR((r0.a.v - r0.a.v.dot(n) * n - (xa.v - ua * n)).norm(), 0.0, 1e-14);
  EXPECT_EQ(r0.a.w, xa.w);
  auto energy = [&](const ball::BallState& a, const ball::BallState& b) {
    return 0.5 * (ma * a.v.squaredNorm() + pa.inertia() * a.w.squaredNorm() + mb * b.v.squaredNorm() +
                  pb.inertia() * b.w.squaredNorm());
  };
  const Vec3 contact = ca + pa.radius * n;
  auto angular = [&](const ball::BallState& a, const ball::BallState& b) {
    return Vec3(pa.inertia() * a.w + ma * (a.p - contact).cross(a.v) + pb.inertia() * b.w +
                mb * (b.p - contact).cross(b.v));
  };
  for (const double mu : {0.05, 5.0}) {
    const ball::BallContactResult r = ball::ball_contact(pa, xa, pb, xb, {e, mu});
    ASSERT_EQ(r.status, ball::ReboundStatus::kOk);
    EXPECT_NEAR((ma * r.a.v + mb * r.b.v - (ma * xa.v + mb * xb.v)).norm(), 0.0, 1e-15);
    EXPECT_NEAR((angular(r.a, r.b) - angular(xa, xb)).norm(), 0.0, 1e-15);
    EXPECT_LT(energy(r.a, r.b), energy(xa, xb));
    EXPECT_NEAR(r.b.v.dot(n) - r.a.v.dot(n), e * (ua - ub), 1e-12);  // friction leaves the normal part
    const Vec3 slip = (r.a.v + r.a.w.cross(pa.radius * n)) - (r.b.v + r.b.w.cross(-pb.radius * n));
    const Vec3 slip_t = slip - slip.dot(n) * n;
    if (mu == 5.0) {
      EXPECT_FALSE(r.sliding);
      EXPECT_NEAR(slip_t.norm(), 0.0, 1e-12);  // sticking: the contact points roll together
    } else {
      EXPECT_TRUE(r.sliding);
      EXPECT_NEAR(r.tangential_impulse, mu * r.normal_impulse, 1e-18);
      EXPECT_GT(slip_t.norm(), 0.0);
    }
  }
}

// ---- clearance ------------------------------------------------------------------------------

// Two balls in vacuum: their relative motion is a straight line, d(t) = d0 + u t, whose
// closest approach is at t* = -d0.u / |u|^2 (the oracle). Built to pass 1 cm apart,
// surfaces, against a 3 cm margin.
TEST(Clearance, BallsAgainstTheClosedForm) {
  const ball::FlightModel<> vacuum = ball::drag_free_model();
  const juggling::BallFlight a{ball::BallState(Vec3(0, 0, 0.5), Vec3(1.0, 0, 2.0)), 0.0, 0.02};
  const juggling::BallFlight b{ball::BallState(Vec3(0.7, 0.05, 0.5), Vec3(-1.0, 0, 2.0)), 0.0, 0.02};
  const Vec3 d0 = b.state.p - a.state.p, u = b.state.v - a.state.v;
  const double ts = -d0.dot(u) / u.squaredNorm();
  const double dmin = (d0 + u * ts).norm();
  ASSERT_NEAR(dmin, 0.05, 1e-15);
  juggling::ClearanceOptions o;
  o.margin = 0.03;
  const juggling::ClearanceResult r = juggling::ball_clearance(vacuum, a, b, 0.0, 0.6, o);
  ASSERT_EQ(r.status, juggling::ClearanceStatus::kOk);
  EXPECT_NEAR(r.time, ts, 1e-7);
  EXPECT_NEAR(r.distance, dmin, 1e-12);
  EXPECT_NEAR(r.gap, dmin - 0.04, 1e-12);
  EXPECT_TRUE(r.violates);
  o.margin = 0.005;
  EXPECT_FALSE(juggling::ball_clearance(vacuum, a, b, 0.0, 0.6, o).violates);
  // The closest approach outside the interval: the end nearest to it.
  const juggling::ClearanceResult early = juggling::ball_clearance(vacuum, a, b, 0.0, 0.2, o);
  EXPECT_NEAR(early.time, 0.2, 1e-12);
  EXPECT_NEAR(early.distance, (d0 + u * 0.2).norm(), 1e-12);
  // Flights given at other times than the interval's start (b known at t = 0.1).
  const ball::BallState b01 = ball::drag_free_flight(b.state, 0.1);
  const juggling::BallFlight b_late{b01, 0.1, 0.02};
  EXPECT_NEAR(juggling::ball_clearance(vacuum, a, b_late, 0.0, 0.6, o).distance, dmin, 1e-12);
  // With drag and spin: a dense scan of the same flights (1e4 samples, RK4 at 10 us) is the peer.
  ball::BallParams bp;
  const ball::FlightModel<> air = ball::make_flight_model(bp);
  juggling::BallFlight sa = a, sb = b;
  sa.state.w = Vec3(0, 40, 0);
  const juggling::ClearanceResult rd = juggling::ball_clearance(air, sa, sb, 0.0, 0.6, o);
  double best = 1e9;
  ball::BallState xa = sa.state, xb = sb.state;
  for (int k = 1; k <= 10000; ++k) {
    ball::integrate_rk4(air, ball::BallState(xa), 0.6 / 10000, 6, xa);
    ball::integrate_rk4(air, ball::BallState(xb), 0.6 / 10000, 6, xb);
    best = std::min(best, (xb.p - xa.p).norm());
  }
  EXPECT_LE(rd.distance, best + 1e-9);
  EXPECT_NEAR(rd.distance, best, 1e-6);
  EXPECT_EQ(juggling::ball_clearance(vacuum, a, b, 0.6, 0.0).status, juggling::ClearanceStatus::kInvalidInput);
}

TEST(Clearance, PointToDisk) {
  const Vec3 c(0, 0, 0), n(0, 0, 1);
  EXPECT_NEAR(juggling::point_disk_distance(Vec3(0.1, 0, 0.2), c, n, 0.15), 0.2, 1e-15);   // above the disk
  EXPECT_NEAR(juggling::point_disk_distance(Vec3(0.25, 0, 0.0), c, n, 0.15), 0.1, 1e-15);  // beside its rim
  EXPECT_NEAR(juggling::point_disk_distance(Vec3(0.18, 0, 0.04), c, n, 0.15), 0.05, 1e-15);  // 3-4-5 to the rim
}

// A paddle held at rest (the disk at the origin, radius 0.15 m) and a ball falling past its
// rim 3 cm out, in vacuum: the closest approach is where the ball crosses the disk's plane,
// rho - R - r = 0.03 - 0.02 = 0.01 m, at the time of the fall. A margin of 2 cm is violated.
// A paddle moving across a ball's path is checked against a dense scan.
TEST(Clearance, PaddleAgainstABall) {
  const ball::FlightModel<> vacuum = ball::drag_free_model();
  planning::PaddleTrajectory held;
  planning::MotionState rest;
  rest.position = Vec3(0, 0, 0);
  ASSERT_EQ(held.reset(0.0, rest), planning::PlanStatus::kOk);
  const double rho = 0.18, z0 = 0.3;
  const juggling::BallFlight b{ball::BallState(Vec3(rho, 0, z0), Vec3::Zero()), 0.0, 0.02};
  const double t_cross = std::sqrt(2 * z0 / kGravity);
  juggling::ClearanceOptions o;
  o.margin = 0.02;
  const juggling::ClearanceResult r = juggling::paddle_clearance(held, 0.15, vacuum, b, 0.0, 0.4, o);
  ASSERT_EQ(r.status, juggling::ClearanceStatus::kOk);
  EXPECT_NEAR(r.distance, rho - 0.15, 1e-9);
  EXPECT_NEAR(r.gap, 0.01, 1e-9);
  EXPECT_NEAR(r.time, t_cross, 1e-4);  // the distance is flat (quadratic) at the crossing
  EXPECT_TRUE(r.violates);
  // Through the disk: the gap is -r at the crossing (the ball passes the surface).
  const juggling::BallFlight through{ball::BallState(Vec3(0.1, 0, z0), Vec3::Zero()), 0.0, 0.02};
  EXPECT_NEAR(juggling::paddle_clearance(held, 0.15, vacuum, through, 0.0, 0.4, o).gap, -0.02, 1e-9);
  // A moving paddle: from rest to (0.4, 0, 0.1) in 0.3 s, a ball falling beside its path,
  // grazed by the rim mid-way (overlapping by 1.6 mm at 0.211 s in a 30,000-sample scan).
  planning::PaddleTrajectory moving;
  ASSERT_EQ(moving.reset(0.0, rest), planning::PlanStatus::kOk);
  planning::MotionState goal;
  goal.position = Vec3(0.4, 0, 0.1);
  ASSERT_TRUE(planning::usable(moving.append(goal, 0.3).status));
  const juggling::BallFlight across{ball::BallState(Vec3(0.2, 0.16, 0.3), Vec3(0.3, 0, 0.0)), 0.0, 0.02};
  const juggling::ClearanceResult m = juggling::paddle_clearance(moving, 0.15, vacuum, across, 0.0, 0.3, o);
  ASSERT_EQ(m.status, juggling::ClearanceStatus::kOk);
  double best = 1e9;
  for (int k = 0; k <= 30000; ++k) {
    const double t = 0.3 * k / 30000;
    planning::MotionSample s;
    moving.sample(t, s);
    const Vec3 p = ball::drag_free_flight(across.state, t).p;
    best = std::min(best, juggling::point_disk_distance(p, s.position, s.rotation.col(2), 0.15) - 0.02);
  }
  EXPECT_LE(m.gap, best + 1e-12);
  EXPECT_NEAR(m.gap, best, 1e-7);
  EXPECT_TRUE(m.violates);
  EXPECT_GT(m.time, 0.2);  // inside the interval, not at an end
  EXPECT_LT(m.time, 0.22);
  std::printf("moving paddle: gap %.6f m at %.4f s (dense scan %.6f m), %d evaluations\n", m.gap, m.time, best,
              m.samples);
  planning::PaddleTrajectory unplanned;
  EXPECT_EQ(juggling::paddle_clearance(unplanned, 0.15, vacuum, b, 0.0, 0.4, o).status,
            juggling::ClearanceStatus::kPaddleFailed);
}

// The contact and both clearance checks: no allocation (operator new and Eigen's malloc).
TEST(Clearance, NothingAllocates) {
  const ball::FlightModel<> air = ball::make_flight_model(ball::BallParams());
  const juggling::BallFlight a{ball::BallState(Vec3(0, 0, 0.5), Vec3(1.0, 0, 2.0), Vec3(0, 30, 0)), 0.0, 0.02};
  const juggling::BallFlight b{ball::BallState(Vec3(0.7, 0.05, 0.5), Vec3(-1.0, 0, 2.0)), 0.0, 0.02};
  planning::PaddleTrajectory paddle;
  paddle.reserve(2);
  planning::MotionState rest, goal;
  goal.position = Vec3(0.4, 0, 0.1);
  ASSERT_EQ(paddle.reset(0.0, rest), planning::PlanStatus::kOk);
  ASSERT_TRUE(planning::usable(paddle.append(goal, 0.3).status));
  const ball::BallParams p;
  double sink = 0.0;
  {
    test::AllocationCounter counter;
    Eigen::internal::set_is_malloc_allowed(false);
    sink += juggling::ball_clearance(air, a, b, 0.0, 0.6).gap;
    sink += juggling::paddle_clearance(paddle, 0.15, air, b, 0.0, 0.3).gap;
    sink += ball::ball_contact(p, a.state, p, b.state, {0.9, 0.2}).normal_impulse;
    Eigen::internal::set_is_malloc_allowed(true);
    EXPECT_EQ(counter.count(), 0u);
  }
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
