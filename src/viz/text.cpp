// Numbers and quoting for every writer (see include/juggler/viz/text.h).
#include "juggler/viz/text.h"

#include <charconv>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <system_error>

namespace juggler::viz {

namespace {
bool special(std::string& out, double x) {
  if (std::isnan(x)) {
    out += "nan";
    return true;
  }
  if (std::isinf(x)) {
    out += x > 0 ? "inf" : "-inf";
    return true;
  }
  return false;
}
}  // namespace

void append_number(std::string& out, double x) {
  if (special(out, x)) return;
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  out.append(buf, r.ptr);
}

std::string number_text(double x) {
  std::string s;
  append_number(s, x);
  return s;
}

void append_scientific(std::string& out, double x, int digits) {
  if (special(out, x)) return;
  if (digits < 0) digits = 0;
  if (digits > 17) digits = 17;
  char buf[48];
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::scientific, digits);
  out.append(buf, r.ptr);
}

void append_fixed(std::string& out, double x, int decimals) {
  if (special(out, x)) return;
  if (decimals < 0) decimals = 0;
  if (decimals > 17) decimals = 17;
  char buf[352];  // 1e308 in fixed notation: 309 digits and the decimals
  const auto r = std::to_chars(buf, buf + sizeof buf, x, std::chars_format::fixed, decimals);
  out.append(buf, r.ptr);
}

void append_csv_field(std::string& out, std::string_view field, CsvQuote quote) {
  const bool needed = quote == CsvQuote::kAlways || field.find_first_of(",\"\r\n") != std::string_view::npos;
  if (!needed) {
    out.append(field);
    return;
  }
  out.push_back('"');
  for (const char c : field) {
    if (c == '"') out.push_back('"');
    out.push_back(c);
  }
  out.push_back('"');
}

std::string csv_field(std::string_view field, CsvQuote quote) {
  std::string s;
  append_csv_field(s, field, quote);
  return s;
}

std::vector<std::string> parse_csv_record(std::string_view text, std::size_t& pos) {
  std::vector<std::string> record;
  std::string field;
  std::size_t i = pos;
  for (;;) {
    field.clear();
    if (i < text.size() && text[i] == '"') {
      const std::size_t open = i++;
      for (;;) {
        if (i >= text.size())
          throw std::invalid_argument("CSV: the quoted field opened at byte " + std::to_string(open) + " is not closed");
        if (text[i] == '"') {
          if (i + 1 < text.size() && text[i + 1] == '"') {
            field.push_back('"');
            i += 2;
            continue;
          }
          ++i;
          break;
        }
        field.push_back(text[i++]);
      }
      if (i < text.size() && text[i] != ',' && text[i] != '\n' && !(text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n'))
        throw std::invalid_argument("CSV: text after the closing quote at byte " + std::to_string(i));
    } else {
      while (i < text.size() && text[i] != ',' && text[i] != '\n' && !(text[i] == '\r' && i + 1 < text.size() && text[i + 1] == '\n')) {
        if (text[i] == '"') throw std::invalid_argument("CSV: a quote inside an unquoted field at byte " + std::to_string(i));
        field.push_back(text[i++]);
      }
    }
    record.push_back(field);
    if (i < text.size() && text[i] == ',') {
      ++i;
      continue;
    }
    if (i < text.size() && text[i] == '\r') ++i;
    if (i < text.size() && text[i] == '\n') ++i;
    break;
  }
  pos = i;
  return record;
}

std::vector<std::vector<std::string>> parse_csv(std::string_view text) {
  std::vector<std::vector<std::string>> records;
  std::size_t pos = 0;
  while (pos < text.size()) records.push_back(parse_csv_record(text, pos));
  return records;
}

std::string gnuplot_quote(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    if (c == '\'') out += "''";
    else if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) out.push_back(' ');
    else out.push_back(c);
  }
  return out;
}

std::string one_line(std::string_view s) {
  std::string out;
  out.reserve(s.size());
  for (const char c : s) {
    const auto u = static_cast<unsigned char>(c);
    if (c == '\\') out += "\\\\";
    else if (c == '\n') out += "\\n";
    else if (c == '\r') out += "\\r";
    else if (c == '\t') out += "\\t";
    else if (u < 0x20 || u == 0x7f) {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02x", u);
      out += buf;
    } else {
      out.push_back(c);
    }
  }
  return out;
}

}  // namespace juggler::viz
