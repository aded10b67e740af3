#pragma once
// Siteswap notation for two paddles (docs/patterns.md): the jugglers' standard, compiled
// into the explicit throw lists of juggling::Pattern (juggling/pattern.h), so that one
// notation describes every pattern the loop runs.
//
// Beats alternate right and left (or left and right: SiteswapOptions::start_hand). The
// throw on beat i is a digit n: n >= 1 is a bat whose flight lasts n beats, landing on
// beat i + n (odd n crosses to the other paddle, even n returns to the same one); 0 is an
// empty beat (no impact); letters a-z are 10-35. The pattern repeats. It is valid when the
// landing beats (i + n_i) mod period are a permutation of the beats; the number of balls
// is then the digits' mean.
//
//   juggling::Siteswap s;
//   juggling::SiteswapStatus st = juggling::parse_siteswap("31", s);   // s.balls == 2
//   juggling::SiteswapOptions o;
//   o.beat = 0.25;                                      // s per beat
//   juggling::Pattern p = juggling::compile_siteswap(s, o);   // throws std::invalid_argument
//
// "1" is the paper's case 1 (one ball, crossing every beat); "2" two balls, each on its
// own paddle; "31" the two-ball shower; "3" the three-ball cascade; "40" two balls on one
// paddle (the two-juggle). The loop of today juggles one ball: a pattern of several balls
// compiles, and JugglerConfig::validate refuses it (docs/patterns.md).
#include <array>
#include <string>
#include <vector>

#include <juggler/core/status.h>
#include <juggler/core/types.h>
#include <juggler/juggling/loop.h>  // kRight, kLeft, paddle_name
#include <juggler/juggling/pattern.h>

namespace juggler::juggling {

/// Outcome of parse_siteswap: kOk, or why the text is not a pattern (the message names it).
enum class SiteswapStatus : int {
  kOk = 0,
  kEmpty = -1,           ///< no throw at all
  kBadCharacter = -2,    ///< a character other than 0-9, a-z
  kTooLong = -3,         ///< more than kMaxSiteswapPeriod throws
  kCollision = -4,       ///< two throws land on one beat (the landing beats are no permutation)
  kNonIntegerMean = -5,  ///< the digits' mean is not a whole number of balls
  kNoBall = -6,          ///< every beat empty: no ball
};
JUGGLER_STATUS_NAMES(SiteswapStatus,
    JUGGLER_STATUS_ROW(kOk, "ok"),
    JUGGLER_STATUS_ROW(kEmpty, "empty: no throw"),
    JUGGLER_STATUS_ROW(kBadCharacter, "bad character: expected 0-9 or a-z"),
    JUGGLER_STATUS_ROW(kTooLong, "too long: more throws than the longest period"),
    JUGGLER_STATUS_ROW(kCollision, "collision: two throws land on one beat"),
    JUGGLER_STATUS_ROW(kNonIntegerMean, "the digits' mean is not a whole number of balls"),
    JUGGLER_STATUS_ROW(kNoBall, "no ball: every beat is empty"));

/// The longest siteswap accepted (throws in one period).
inline constexpr int kMaxSiteswapPeriod = 64;

/// A parsed, valid siteswap.
struct Siteswap {
  std::string text;        ///< as given
  std::vector<int> throws; ///< the flight of beat i's throw, in beats (0: empty); one period
  int balls = 0;           ///< the digits' mean

  int period() const { return static_cast<int>(throws.size()); }
  /// The throw on beat b >= 0 (the pattern repeats).
  int at(long b) const { return throws[static_cast<std::size_t>(b % period())]; }
  /// The paddle of beat b (beats alternate, starting with `start_hand`).
  static int hand(long b, int start_hand) { return (b % 2 == 0) == (start_hand == kRight) ? kRight : kLeft; }
  /// The paddle a throw on beat b lands on: odd flights cross, even ones return.
  int landing_hand(long b, int start_hand) const { return hand(b + at(b), start_hand); }
  /// The shortest time between two impacts of one paddle, in beats (2 when every beat
  /// throws; more with empty beats; 0 when a paddle never hits).
  int min_paddle_gap() const;
};

/// Parses and checks `text` (0-9, a-z; nothing else, not even spaces). On a refusal `out`
/// is left empty and `message` (when given) names what is wrong: for "32", "two balls land
/// on beat 1: the throws '3' on beat 0 and '2' on beat 1 (landing beats (i + n_i) mod 2 =
/// 1, 1 are no permutation)". No throw.
SiteswapStatus parse_siteswap(const std::string& text, Siteswap& out, std::string* message = nullptr);

/// How a siteswap becomes a juggling::Pattern.
struct SiteswapOptions {
  std::string name;                ///< the pattern's name (default: "siteswap <text>")
  double beat = 0.5;               ///< s per beat: a flight of n beats lasts n * beat
  int start_hand = kRight;         ///< the paddle of beat 0 (kRight or kLeft)
  double first_interval = 0.3;     ///< initial state to impact 1 (s), as Pattern::first_interval
  Vec3 first_target = Vec3::Zero();///< as Pattern::first_target
  int impacts = 0;                 ///< as Pattern::impacts (0: one cycle of the throw list)
  /// Where a throw is aimed, first match wins: `targets[i]` for the throw on beat i of
  /// the period (when the list is not empty: one entry per beat, empty beats' ignored);
  /// else `placements[h]` for a throw landing on paddle h (when has_placement[h]); else
  /// the case studies' rule (the ball's position at its previous impact; for one ball,
  /// case 1's, docs/model.md section 7).
  std::vector<Vec3> targets;
  std::array<bool, 2> has_placement{{false, false}};
  std::array<Vec3, 2> placements{{Vec3::Zero(), Vec3::Zero()}};
  /// Throws std::invalid_argument naming the field.
  void validate(const Siteswap& s) const;
};

/// The explicit throw list of `s`: one Throw per impact (the non-empty beats) over
/// lcm(period, 2) beats, so that each repetition starts on the same paddle; each fixed at
/// the interval to the next impact, with its paddle, its target (see SiteswapOptions),
/// and Throw::next_impact (the ball is hit next that many impacts later). Pattern::balls
/// = s.balls; the list repeats (cycle 0). Throws std::invalid_argument naming the option.
Pattern compile_siteswap(const Siteswap& s, const SiteswapOptions& options);
/// parse_siteswap, then compile_siteswap; throws std::invalid_argument with the parse
/// message ("siteswap \"32\": two balls land on beat 1: ...").
Pattern compile_siteswap(const std::string& text, const SiteswapOptions& options);

/// The rise of a drag-free flight of n beats between two impacts at one height: the apex
/// above the impact, g (n beat)^2 / 8 (m). 0 for n = 0.
inline double siteswap_rise(int n, double beat, double gravity = kGravity) {
  const double T = n * beat;
  return gravity * T * T / 8.0;
}

/// The siteswaps docs/patterns.md ships, with their beats (s).
struct ShippedSiteswap {
  const char* text;
  double beat;
  const char* what;
};
inline constexpr ShippedSiteswap kShippedSiteswaps[] = {
    {"1", 0.5, "case 1: one ball, crossing every beat"},
    {"2", 0.25, "two balls, each bouncing on its own paddle"},
    {"31", 0.25, "the two-ball shower"},
    {"3", 0.2, "the three-ball cascade"},
    {"40", 0.15, "two balls on the right paddle: the two-juggle"},
};

}  // namespace juggler::juggling
