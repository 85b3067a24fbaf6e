#include "csv_table.h"

#include <sys/mman.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <thread>
#include <utility>

#include "ldvcal/core/error.h"

namespace ldvcal::io_internal {
namespace {

constexpr double kMaxLatitudeDeg = 90.0;
constexpr double kMaxLongitudeDeg = 360.0;

// Printable: a field or column name may hold any byte but the message must stay one line.
std::string Quoted(std::string_view s) { return "'" + Printable(s) + "'"; }

// Splits a header line at commas into trimmed names.
std::vector<std::string_view> HeaderNames(std::string_view line) {
  std::vector<std::string_view> names;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    names.push_back(Trim(line.substr(start, comma == std::string_view::npos ? comma : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return names;
}

std::size_t CommonPrefix(const std::vector<std::string_view>& names, const CsvSchema& schema) {
  std::size_t n = 0;
  while (n < names.size() && n < schema.columns.size() && names[n] == schema.columns[n].name) ++n;
  return n;
}

// What is wrong with a header compared with the schema it resembles most.
std::string HeaderProblem(const std::vector<std::string_view>& names, const CsvSchema& schema) {
  const std::size_t same = CommonPrefix(names, schema);
  const std::size_t expected = schema.columns.size();
  if (same < names.size() && same < expected) {
    return "column " + std::to_string(same + 1) + " is " + Quoted(names[same]) + ", expected " +
           Quoted(schema.columns[same].name);
  }
  if (names.size() < expected) return "missing column " + Quoted(schema.columns[same].name);
  return "unexpected extra column " + Quoted(names[expected]);
}

}  // namespace

std::string CsvSchema::HeaderLine() const {
  std::string line;
  for (const CsvColumn& column : columns) {
    if (!line.empty()) line += ',';
    line += column.name;
  }
  return line;
}

std::string ValueProblem(const CsvColumn& column, double value) {
  // The smallest magnitude that rounds to an infinite float: FLT_MAX plus half its ulp (2^103).
  constexpr double kFloatOverflow = 0x1.ffffffp+127;
  if (column.single_precision && !(std::abs(value) < kFloatOverflow)) {
    return std::string(column.name) + " " + FormatDouble(value) + " is beyond single precision's range (3.4e38)";
  }
  switch (column.rule) {
    case ValueRule::kAny:
      return {};
    case ValueRule::kNonNegative:
      if (value >= 0.0) return {};
      return std::string(column.name) + " " + FormatDouble(value) + " is negative";
    case ValueRule::kPositive:
      if (value > 0.0) return {};
      return std::string(column.name) + " " + FormatDouble(value) + " is not > 0";
    case ValueRule::kLatitudeDeg:
      if (value >= -kMaxLatitudeDeg && value <= kMaxLatitudeDeg) return {};
      return std::string(column.name) + " " + FormatDouble(value) + " is outside [-90, 90]";
    case ValueRule::kLongitudeDeg:
      if (value >= -kMaxLongitudeDeg && value <= kMaxLongitudeDeg) return {};
      return std::string(column.name) + " " + FormatDouble(value) + " is outside [-360, 360]";
  }
  return {};
}

std::string TimeOrderProblem(double time_s, double previous_time_s) {
  return "time " + FormatDouble(time_s) + " s is not after previous " + FormatDouble(previous_time_s) +
         " s (times must be strictly increasing)";
}

CsvReader::CsvReader(std::string path, std::string_view text, std::initializer_list<const CsvSchema*> schemas)
    : path_(std::move(path)), text_(text), cursor_(text_, '#') {
  std::string_view line;
  long line_number = 0;
  if (!cursor_.Next(&line, &line_number)) {
    throw InputError::At(path_, cursor_.last_line_number() + 1,
                         "no header line and no data rows (expected header " +
                             Quoted((*schemas.begin())->HeaderLine()) + ")");
  }
  const std::vector<std::string_view> names = HeaderNames(line);
  const CsvSchema* closest = *schemas.begin();
  std::size_t closest_prefix = 0;
  std::size_t index = 0;
  for (const CsvSchema* candidate : schemas) {
    if (names.size() == candidate->columns.size() &&
        CommonPrefix(names, *candidate) == names.size()) {
      schema_ = candidate;
      schema_index_ = index;
      return;
    }
    const std::size_t prefix = CommonPrefix(names, *candidate);
    if (prefix > closest_prefix) {
      closest = candidate;
      closest_prefix = prefix;
    }
    ++index;
  }
  std::string problem = HeaderProblem(names, *closest) + " (header must be " +
                        Quoted(closest->HeaderLine());
  for (const CsvSchema* candidate : schemas) {
    if (candidate != closest) problem += " or " + Quoted(candidate->HeaderLine());
  }
  throw InputError::At(path_, line_number, problem + ")");
}

CsvReader::CsvReader(const CsvReader& table, std::string_view piece, long first_line_number, std::size_t row_bound)
    : path_(table.path_),
      text_(piece),
      cursor_(piece, '#', first_line_number),
      schema_(table.schema_),
      schema_index_(table.schema_index_),
      piece_(true),
      piece_row_bound_(row_bound) {}

bool CsvReader::Next(double* values) {
  std::string_view line;
  long line_number = 0;
  if (!cursor_.Next(&line, &line_number)) {
    if (rows_ == 0 && !piece_) {
      throw InputError::At(path_, cursor_.last_line_number() + 1, "no data rows (header only)");
    }
    return false;
  }
  ParseRow(line, line_number, values);
  if (rows_ > 0 && !(values[0] > previous_time_s_)) {
    throw InputError::At(path_, line_number, TimeOrderProblem(values[0], previous_time_s_));
  }
  if (rows_ == 0) {
    first_row_line_ = line_number;
    first_time_s_ = values[0];
  }
  previous_time_s_ = values[0];
  ++rows_;
  return true;
}

std::vector<CsvReader> CsvReader::SplitRest(std::size_t max_pieces, std::size_t min_piece_bytes) const {
  const std::string_view rest = cursor_.Rest();
  const std::size_t count = std::min(max_pieces, rest.size() / std::max<std::size_t>(min_piece_bytes, 1));
  if (count < 2) return {};
  // Cut after the first newline at or after each k/count of the text, so that every piece
  // starts at the start of a line (and a CRLF or a comment is never cut in two).
  std::vector<std::string_view> texts;
  std::size_t begin = 0;
  for (std::size_t k = 1; k <= count && begin < rest.size(); ++k) {
    std::size_t end = rest.size();
    if (k < count) {
      const std::size_t target = std::max(begin, rest.size() / count * k);
      const void* newline = std::memchr(rest.data() + target, '\n', rest.size() - target);
      if (newline != nullptr) end = static_cast<std::size_t>(static_cast<const char*>(newline) - rest.data()) + 1;
    }
    texts.push_back(rest.substr(begin, end - begin));
    begin = end;
  }
  if (texts.size() < 2) return {};
  // A piece's first line is 1 + the newlines before it; each piece counts its own, in parallel.
  std::vector<std::size_t> newlines(texts.size(), 0);
  const std::vector<std::exception_ptr> errors =
      RunTasks(texts.size(), static_cast<int>(texts.size()), [&](std::size_t k) {
        newlines[k] = LineCursor(texts[k], '\0', 1).RemainingLineBound() - 1;
      });
  for (const std::exception_ptr& error : errors) {
    if (error) std::rethrow_exception(error);
  }
  std::vector<CsvReader> pieces;
  pieces.reserve(texts.size());
  long first_line_number = cursor_.last_line_number() + 1;
  for (std::size_t k = 0; k < texts.size(); ++k) {
    // Its lines: one per newline, and the last piece's unterminated last line.
    const std::size_t lines = newlines[k] + (texts[k].back() != '\n' ? 1 : 0);
    pieces.push_back(CsvReader(*this, texts[k], first_line_number, lines));
    first_line_number += static_cast<long>(newlines[k]);
  }
  return pieces;
}

void CsvReader::ThrowFirstError(const std::vector<CsvReader>& pieces,
                                const std::vector<std::exception_ptr>& errors) const {
  long rows = rows_;
  double previous_time_s = previous_time_s_;
  for (std::size_t k = 0; k < pieces.size(); ++k) {
    const CsvReader& piece = pieces[k];
    // The piece's first row was parsed before anything after it: its time order comes first.
    if (piece.rows_ > 0 && rows > 0 && !(piece.first_time_s_ > previous_time_s)) {
      throw InputError::At(path_, piece.first_row_line_, TimeOrderProblem(piece.first_time_s_, previous_time_s));
    }
    if (errors[k]) std::rethrow_exception(errors[k]);
    if (piece.rows_ > 0) previous_time_s = piece.previous_time_s_;
    rows += piece.rows_;
  }
  if (rows == 0) {
    throw InputError::At(path_, pieces.back().cursor_.last_line_number() + 1, "no data rows (header only)");
  }
}

void AdviseHugePages(void* begin, std::size_t bytes) {
#if defined(MADV_HUGEPAGE)
  // madvise takes whole pages: the pages wholly inside the range.
  const long page = ::sysconf(_SC_PAGESIZE);
  if (page <= 0 || bytes < static_cast<std::size_t>(page)) return;
  const auto mask = static_cast<std::uintptr_t>(page) - 1;
  const auto first = (reinterpret_cast<std::uintptr_t>(begin) + mask) & ~mask;
  const auto last = (reinterpret_cast<std::uintptr_t>(begin) + bytes) & ~mask;
  if (last > first) ::madvise(reinterpret_cast<void*>(first), last - first, MADV_HUGEPAGE);  // a hint: errors ignored
#else
  (void)begin;
  (void)bytes;
#endif
}

std::vector<std::exception_ptr> RunTasks(std::size_t n, int num_threads, const std::function<void(std::size_t)>& task) {
  std::vector<std::exception_ptr> errors(n);
  std::atomic<std::size_t> next{0};
  const auto worker = [&]() noexcept {
    for (std::size_t k = next.fetch_add(1); k < n; k = next.fetch_add(1)) {
      try {
        task(k);
      } catch (...) {
        errors[k] = std::current_exception();
      }
    }
  };
  const std::size_t threads = num_threads <= 1 ? 1 : std::min(n, static_cast<std::size_t>(num_threads));
  std::vector<std::thread> helpers;
  helpers.reserve(threads > 0 ? threads - 1 : 0);
  for (std::size_t t = 1; t < threads; ++t) {
    try {
      helpers.emplace_back(worker);
    } catch (...) {  // no thread to be had (std::system_error): the threads we have do its share
      break;
    }
  }
  worker();
  for (std::thread& helper : helpers) helper.join();
  return errors;
}

namespace {

const char* SkipBlanks(const char* p, const char* end) {
  while (p < end && (*p == ' ' || *p == '\t')) ++p;
  return p;
}

}  // namespace

// The common case in one pass: from_chars stops at the end of each number, so the separators
// are checked where it stops instead of being searched for first. Anything unusual (an error,
// but also a leading '+') returns false and goes to the diagnosing parser below, which accepts
// the same rows and says exactly what is wrong with the others.
bool CsvReader::ParseRowFast(std::string_view line, double* values) const {
  const std::size_t count = schema_->columns.size();
  const char* p = line.data();
  const char* const end = line.data() + line.size();
  for (std::size_t i = 0; i < count; ++i) {
    p = SkipBlanks(p, end);
    const auto [stop, error] = std::from_chars(p, end, values[i]);
    if (error != std::errc() || !std::isfinite(values[i])) return false;
    const CsvColumn& column = schema_->columns[i];
    if (column.Checked() && !ValueProblem(column, values[i]).empty()) return false;
    p = SkipBlanks(stop, end);
    if (i + 1 < count) {
      if (p == end || *p != ',') return false;
      ++p;
    }
  }
  return p == end;
}

void CsvReader::ParseRow(std::string_view line, long line_number, double* values) const {
  if (ParseRowFast(line, values)) return;
  const std::size_t count = schema_->columns.size();
  const char* position = line.data();
  const char* const end = line.data() + line.size();
  for (std::size_t i = 0; i < count; ++i) {
    const char* comma = static_cast<const char*>(std::memchr(position, ',', static_cast<std::size_t>(end - position)));
    const bool last = (i + 1 == count);
    if ((comma == nullptr) != last) {
      const std::size_t found = 1 + static_cast<std::size_t>(std::count(line.begin(), line.end(), ','));
      throw InputError::At(path_, line_number,
                           "expected " + std::to_string(count) + " fields (" + schema_->HeaderLine() +
                               "), found " + std::to_string(found));
    }
    const char* field_end = comma != nullptr ? comma : end;
    const std::string_view field = Trim(std::string_view(position, static_cast<std::size_t>(field_end - position)));
    const CsvColumn& column = schema_->columns[i];
    switch (ParseDouble(field, &values[i])) {
      case NumberStatus::kOk:
        break;
      case NumberStatus::kEmpty:
        throw InputError::At(path_, line_number, "field " + std::to_string(i + 1) + " (" +
                                                     std::string(column.name) + ") is empty");
      case NumberStatus::kNotANumber:
        throw InputError::At(path_, line_number, "field " + std::to_string(i + 1) + " (" +
                                                     std::string(column.name) + ") " + Quoted(field) +
                                                     " is not a number");
      case NumberStatus::kNotFinite:
        throw InputError::At(path_, line_number, "field " + std::to_string(i + 1) + " (" +
                                                     std::string(column.name) + ") " + Quoted(field) +
                                                     " is not finite");
    }
    if (column.Checked()) {
      std::string problem = ValueProblem(column, values[i]);
      if (!problem.empty()) throw InputError::At(path_, line_number, problem);
    }
    position = field_end + 1;
  }
}

CsvWriter::CsvWriter(const std::string& path, const CsvSchema& schema) : file_(path), schema_(schema) {
  file_.Write(schema_.HeaderLine());
  file_.Write("\n");
}

void CsvWriter::Row(const double* values) {
  const std::size_t count = schema_.columns.size();
  ++rows_;
  for (std::size_t i = 0; i < count; ++i) {
    std::string problem;
    if (!std::isfinite(values[i])) {
      problem = std::string(schema_.columns[i].name) + " is not finite";
    } else if (schema_.columns[i].Checked()) {
      problem = ValueProblem(schema_.columns[i], values[i]);
    }
    if (problem.empty() && i == 0 && rows_ > 1 && !(values[0] > previous_time_s_)) {
      problem = TimeOrderProblem(values[0], previous_time_s_);
    }
    if (!problem.empty()) {
      throw InputError::In(file_.path(), "refusing to write row " + std::to_string(rows_) + ": " + problem);
    }
  }
  previous_time_s_ = values[0];
  char buffer[kMaxCsvColumns * (kMaxDoubleChars + 1)];
  char* out = buffer;
  for (std::size_t i = 0; i < count; ++i) {
    if (i > 0) *out++ = ',';
    out = schema_.columns[i].single_precision ? FormatFloat(out, static_cast<float>(values[i]))
                                              : FormatDouble(out, values[i]);
  }
  *out++ = '\n';
  file_.Write(std::string_view(buffer, static_cast<std::size_t>(out - buffer)));
}

}  // namespace ldvcal::io_internal
