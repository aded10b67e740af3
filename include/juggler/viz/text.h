#pragma once
// How every writer of the project puts numbers and text into files (docs/bad_input.md,
// "Outputs"): one number format, one CSV quoting, one gnuplot quoting.
//
//   std::string row;
//   viz::append_number(row, t);                   // shortest form that reads back as t
//   viz::append_csv_field(row.append(","), name); // RFC 4180: "neck,tilt" -> "\"neck,tilt\""
//   viz::append_scientific(row.append(","), x, 9);  // fixed precision, as printf %.9e
#include <string>
#include <string_view>
#include <vector>

namespace juggler::viz {

/// The shortest decimal form that reads back as the same double (std::to_chars); NaN is
/// "nan" whatever its sign, infinities "inf" and "-inf".
void append_number(std::string& out, double x);
std::string number_text(double x);
/// x with `decimals` digits after the point, fixed notation (the replay's link poses:
/// 6 decimals, 1 um). decimals in [0, 17].
void append_fixed(std::string& out, double x, int decimals);
/// x with `digits` digits after the point in scientific notation (byte-equal to printf's
/// %.<digits>e, through std::to_chars): the trace columns' fixed width. digits in [0, 17].
void append_scientific(std::string& out, double x, int digits);

/// When append_csv_field quotes: only when RFC 4180 requires it (a comma, a double quote,
/// CR or LF in the field), or always (the sweep's text columns).
enum class CsvQuote { kIfNeeded, kAlways };
/// Appends one RFC 4180 field: quoted ("...", an inner quote doubled) when needed. CR and
/// LF stay inside the quotes, so no name can start a record of its own.
void append_csv_field(std::string& out, std::string_view field, CsvQuote quote = CsvQuote::kIfNeeded);
std::string csv_field(std::string_view field, CsvQuote quote = CsvQuote::kIfNeeded);
/// Parses one RFC 4180 record starting at text[pos] (records end with LF or CRLF, or the
/// text's end); pos moves past it. Throws std::invalid_argument on an unterminated quoted
/// field or text after a closing quote.
std::vector<std::string> parse_csv_record(std::string_view text, std::size_t& pos);
/// Every record of an RFC 4180 text.
std::vector<std::vector<std::string>> parse_csv(std::string_view text);

/// `s` as the inside of a gnuplot single-quoted string: a quote doubled (gnuplot's only
/// escape there), control characters as spaces. Whatever `s` holds, the string ends where
/// the script says, so no name becomes a gnuplot command (gnuplot can run a shell: `system`).
std::string gnuplot_quote(std::string_view s);

/// `s` on one line: CR, LF, tab and other control bytes as \r, \n, \t, \xNN, a backslash
/// doubled (summary files: a message cannot forge a "status:" line).
std::string one_line(std::string_view s);

}  // namespace juggler::viz
