// Siteswap notation for two paddles (see include/juggler/juggling/siteswap.h,
// docs/patterns.md).
#include "juggler/juggling/siteswap.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

#include "juggler/core/validate.h"

namespace juggler::juggling {
namespace {

char throw_char(int n) { return n < 10 ? static_cast<char>('0' + n) : static_cast<char>('a' + n - 10); }

std::string quoted(const std::string& text) {
  std::string q;
  for (const char ch : text) {
    if (q.size() >= 80) return "\"" + q + "...\"";
    const unsigned char u = static_cast<unsigned char>(ch);
    if (u < 0x20 || u >= 0x7f) {
      std::ostringstream os;
      os << "\\x" << std::hex << static_cast<int>(u);
      q += os.str();
    } else {
      q += ch;
    }
  }
  return "\"" + q + "\"";
}

SiteswapStatus refuse(SiteswapStatus s, const std::string& text, const std::string& why, std::string* message) {
  if (message) *message = "siteswap " + quoted(text) + ": " + why;
  return s;
}

long lcm2(long p) { return p % 2 == 0 ? p : 2 * p; }

}  // namespace

int Siteswap::min_paddle_gap() const {
  const long L = lcm2(period());
  int best = 0;
  for (int h = 0; h < 2; ++h) {
    long first = -1, last = -1;
    int gap = 0;
    for (long b = 0; b < L; ++b) {
      if (at(b) == 0 || hand(b, kRight) != h) continue;
      if (last >= 0 && (gap == 0 || b - last < gap)) gap = static_cast<int>(b - last);
      if (first < 0) first = b;
      last = b;
    }
    if (first < 0) continue;  // this paddle never hits
    const int wrap = static_cast<int>(first + L - last);
    if (gap == 0 || wrap < gap) gap = wrap;
    if (best == 0 || gap < best) best = gap;
  }
  return best;
}

SiteswapStatus parse_siteswap(const std::string& text, Siteswap& out, std::string* message) {
  out = Siteswap();
  if (text.empty()) return refuse(SiteswapStatus::kEmpty, text, "empty (expected throws 0-9, a-z)", message);
  if (text.size() > static_cast<std::size_t>(kMaxSiteswapPeriod))
    return refuse(SiteswapStatus::kTooLong, text,
                  std::to_string(text.size()) + " throws: expected at most " + std::to_string(kMaxSiteswapPeriod),
                  message);
  std::vector<int> n(text.size());
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char ch = text[i];
    if (ch >= '0' && ch <= '9') {
      n[i] = ch - '0';
    } else if (ch >= 'a' && ch <= 'z') {
      n[i] = 10 + (ch - 'a');
    } else {
      const unsigned char u = static_cast<unsigned char>(ch);
      std::string shown = (u < 0x20 || u >= 0x7f) ? quoted(std::string(1, ch)) : "'" + std::string(1, ch) + "'";
      return refuse(SiteswapStatus::kBadCharacter, text,
                    "character " + shown + " at position " + std::to_string(i) +
                        " is not a throw (expected 0-9, or a-z for 10-35)",
                    message);
    }
  }
  const int p = static_cast<int>(n.size());
  long sum = 0;
  for (int v : n) sum += v;
  // Validity: the landing beats (i + n_i) mod p are a permutation of the beats.
  std::vector<int> from(static_cast<std::size_t>(p), -1);
  for (int i = 0; i < p; ++i) {
    const int land = (i + n[static_cast<std::size_t>(i)]) % p;
    const int other = from[static_cast<std::size_t>(land)];
    if (other < 0) {
      from[static_cast<std::size_t>(land)] = i;
      continue;
    }
    std::ostringstream why;
    const int a = other, b = i;
    const int na = n[static_cast<std::size_t>(a)], nb = n[static_cast<std::size_t>(b)];
    if (na == 0 || nb == 0) {
      const int thrown = na == 0 ? b : a;
      why << "a ball thrown '" << throw_char(n[static_cast<std::size_t>(thrown)]) << "' on beat " << thrown
          << " lands on beat " << land << ", an empty beat ('0')";
    } else {
      why << "two balls land on beat " << land << ": the throws '" << throw_char(na) << "' on beat " << a << " and '"
          << throw_char(nb) << "' on beat " << b;
    }
    why << " (the landing beats (i + n_i) mod " << p << " must be a permutation of the beats)";
    if (sum % p != 0) why << "; and the digits' mean " << static_cast<double>(sum) / p << " is not a whole number";
    return refuse(SiteswapStatus::kCollision, text, why.str(), message);
  }
  if (sum % p != 0) {  // unreachable for a permutation (the mean of a valid siteswap is whole); kept as a guard
    std::ostringstream why;
    why << "the digits' mean " << static_cast<double>(sum) / p << " is not a whole number of balls";
    return refuse(SiteswapStatus::kNonIntegerMean, text, why.str(), message);
  }
  if (sum == 0) return refuse(SiteswapStatus::kNoBall, text, "every beat is empty: no ball", message);
  out.text = text;
  out.throws = std::move(n);
  out.balls = static_cast<int>(sum / p);
  if (message) message->clear();
  return SiteswapStatus::kOk;
}

void SiteswapOptions::validate(const Siteswap& s) const {
  const Validator v("SiteswapOptions");
  v.require(s.period() > 0 && s.balls > 0, "siteswap", "'" + s.text + "'", "a parsed, valid siteswap (parse_siteswap)");
  int longest = 0;
  for (int n : s.throws) longest = std::max(longest, n);
  v.require(std::isfinite(beat) && beat > 0.0 && longest * beat <= 5.0, "beat", beat,
            "a beat > 0 s whose longest flight (the largest throw times the beat) is at most 5 s");
  v.require(start_hand == kRight || start_hand == kLeft, "start_hand", start_hand, "right (0) or left (1)");
  v.require(impacts >= 0, "impacts", impacts, "a count >= 0 (0: one cycle; or until_stopped)");
  v.require(targets.empty() || static_cast<int>(targets.size()) == s.period(), "targets", targets.size(),
            ("none, or one per beat of the period (" + std::to_string(s.period()) + ")").c_str());
  for (std::size_t i = 0; i < targets.size(); ++i)
    if (!targets[i].allFinite()) v.fail(("targets[" + std::to_string(i) + "]").c_str(), "not finite");
  for (int h = 0; h < 2; ++h)
    if (has_placement[static_cast<std::size_t>(h)] && !placements[static_cast<std::size_t>(h)].allFinite())
      v.fail((std::string("placements.") + paddle_name(h)).c_str(), "not finite");
  if (!first_target.allFinite()) v.fail("first_target", "not finite");
}

Pattern compile_siteswap(const Siteswap& s, const SiteswapOptions& o) {
  o.validate(s);
  Pattern p;
  p.name = o.name.empty() ? "siteswap " + s.text : o.name;
  p.first_interval = o.first_interval;
  p.first_target = o.first_target;
  p.impacts = o.impacts;
  p.balls = s.balls;
  p.cycle = 0;
  // One pass over lcm(period, 2) beats: the list then repeats on the same paddles.
  const long L = lcm2(s.period());
  std::vector<long> beats;
  for (long b = 0; b < L; ++b)
    if (s.at(b) != 0) beats.push_back(b);
  const long m = static_cast<long>(beats.size());
  for (long k = 0; k < m; ++k) {
    const long b = beats[static_cast<std::size_t>(k)];
    const long next = k + 1 < m ? beats[static_cast<std::size_t>(k + 1)] : beats[0] + L;
    const int n = s.at(b);
    Throw t = Throw::fixed_interval(Siteswap::hand(b, o.start_hand), static_cast<double>(next - b) * o.beat);
    // The ball lands on beat b + n: the impacts until then (every beat in (b, b + n] that throws).
    int later = 0;
    for (long c = b + 1; c <= b + n; ++c)
      if (s.at(c) != 0) ++later;
    t.next_impact = later;
    const int lands = s.landing_hand(b, o.start_hand);
    if (!o.targets.empty()) {
      t.has_target = true;
      t.target = o.targets[static_cast<std::size_t>(b % s.period())];
    } else if (o.has_placement[static_cast<std::size_t>(lands)]) {
      t.has_target = true;
      t.target = o.placements[static_cast<std::size_t>(lands)];
    }
    p.throws.push_back(t);
  }
  p.validate();
  return p;
}

Pattern compile_siteswap(const std::string& text, const SiteswapOptions& options) {
  Siteswap s;
  std::string message;
  if (parse_siteswap(text, s, &message) != SiteswapStatus::kOk) throw std::invalid_argument(message);
  return compile_siteswap(s, options);
}

}  // namespace juggler::juggling
