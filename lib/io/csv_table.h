#pragma once
// Private to lib/io: the CSV tables of SPEC §3 — one header line with exactly the given column
// names, then rows of numbers, '#' comments and blank lines anywhere, column 0 `time_s`
// strictly increasing. Reader and writer apply the same value rules, so that whatever a writer
// accepts its reader accepts too.

#include <algorithm>
#include <cstddef>
#include <exception>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "ldvcal/io/atomic_file.h"
#include "text_io.h"

namespace ldvcal::io_internal {

/// What a column's values must satisfy besides being finite numbers.
enum class ValueRule {
  kAny,
  kNonNegative,   ///< >= 0 (Doppler frequencies)
  kPositive,      ///< > 0 (standard deviations)
  kLatitudeDeg,   ///< in [-90, 90]
  kLongitudeDeg,  ///< in [-360, 360] (both the ±180 and the 0-360 conventions)
};

struct CsvColumn {
  std::string_view name;
  ValueRule rule = ValueRule::kAny;
  /// Stored as float (sensors/measurements.h): the reader refuses values beyond float's range,
  /// the writer writes the float's shortest text (FormatFloat).
  bool single_precision = false;
  /// Whether ValueProblem has anything to check beyond finiteness.
  bool Checked() const { return rule != ValueRule::kAny || single_precision; }
};

struct CsvSchema {
  std::vector<CsvColumn> columns;  ///< columns[0] is always time_s
  std::string HeaderLine() const;  ///< "time_s,..." as written
};

/// Most columns of any schema (truth.csv has 10).
inline constexpr std::size_t kMaxCsvColumns = 16;

/// The problem with `value` in `column`, or empty if it is fine.
std::string ValueProblem(const CsvColumn& column, double value);

/// Reads a table whose header is one of `schemas`; rows come out as arrays of doubles already
/// checked (field count, numbers, finiteness, value rules, time increasing). Every problem is
/// InputError "PATH:LINE: problem".
class CsvReader {
 public:
  /// Reads the table in `text` (not copied: it must outlive the reader); `path` names it in
  /// error messages. The path readers pass ReadWholeFile(path), the Parse* entry points of
  /// dataset.h any buffer (tests, fuzzing).
  CsvReader(std::string path, std::string_view text, std::initializer_list<const CsvSchema*> schemas);
  CsvReader(CsvReader&&) = default;  // a reader views its text, it does not own it
  CsvReader& operator=(CsvReader&&) = default;
  CsvReader(const CsvReader&) = delete;  // two readers of the same rows are a mistake
  CsvReader& operator=(const CsvReader&) = delete;

  /// Index into `schemas` of the header found.
  std::size_t schema_index() const { return schema_index_; }
  const CsvSchema& schema() const { return *schema_; }
  /// At least the number of data rows left (for reserve()); for a piece of SplitRest, its lines.
  std::size_t RowBound() const { return piece_ ? piece_row_bound_ : cursor_.RemainingLineBound(); }
  /// Parses the next row into values[0 .. columns-1]; false after the last row. Throws
  /// "no data rows" if the file has none (a piece of SplitRest may have none).
  bool Next(double* values);

  /// The rows not read yet, cut at line ends into at most `max_pieces` pieces of at least
  /// `min_piece_bytes` each: readers of their own rows, numbering lines as in the whole text and
  /// checking the field rules and the time order within the piece. Empty if the text is too small
  /// for two pieces (read it with Next()). The lines before each piece are counted on up to
  /// `max_pieces` threads.
  std::vector<CsvReader> SplitRest(std::size_t max_pieces, std::size_t min_piece_bytes) const;
  /// Once every piece of SplitRest() was read to its end or its first error (errors[k], null if
  /// none): throws what Next() on this reader would have thrown first, in file order — a piece's
  /// error, a first row of a piece not after the last row before it, or "no data rows".
  void ThrowFirstError(const std::vector<CsvReader>& pieces, const std::vector<std::exception_ptr>& errors) const;

 private:
  // A piece of `table` (SplitRest): its text starts at line `first_line_number`.
  CsvReader(const CsvReader& table, std::string_view piece, long first_line_number, std::size_t row_bound);
  void ParseRow(std::string_view line, long line_number, double* values) const;
  bool ParseRowFast(std::string_view line, double* values) const;

  std::string path_;
  std::string_view text_;
  LineCursor cursor_;
  const CsvSchema* schema_ = nullptr;
  std::size_t schema_index_ = 0;
  long rows_ = 0;
  double previous_time_s_ = 0.0;
  // For a piece: no header, no "no data rows", and what ThrowFirstError checks across pieces.
  bool piece_ = false;
  std::size_t piece_row_bound_ = 0;
  long first_row_line_ = 0;
  double first_time_s_ = 0.0;
};

/// Asks the kernel to back the untouched memory [begin, begin + bytes) with huge pages
/// (madvise MADV_HUGEPAGE; a hint, nothing where the kernel has no transparent huge pages). For a
/// result vector just reserved: on the 2-core VM of issue #13 the first write to each 4 KiB page
/// of fresh memory traps, and that cost as much as parsing (27 MB of IMU samples: 0.17 s of
/// faults, 0.03 s with 2 MiB pages; docs/results.md "Speed").
void AdviseHugePages(void* begin, std::size_t bytes);

/// Runs task(k) for every k in [0, n) on up to `num_threads` threads, the calling thread included
/// (fewer if no more threads can be had), and returns when all are done. What task(k) throws is
/// returned in errors[k] (null if nothing): no exception leaves a thread.
std::vector<std::exception_ptr> RunTasks(std::size_t n, int num_threads, const std::function<void(std::size_t)>& task);

/// Every row of the table behind `reader` (header read), as `convert(values, &sample)` makes
/// them, in file order. Texts big enough are cut into pieces parsed on up to `num_threads`
/// threads (SplitRest); the samples and the error thrown are the same as with one thread, bit for
/// bit: each piece is parsed by the same code, and ThrowFirstError replays the checks that span
/// pieces in file order.
template <typename Sample, typename Convert>
std::vector<Sample> ReadRows(CsvReader& reader, int num_threads, std::size_t min_piece_bytes, const Convert& convert) {
  std::vector<CsvReader> pieces;
  if (num_threads > 1) pieces = reader.SplitRest(static_cast<std::size_t>(num_threads), min_piece_bytes);
  std::vector<Sample> samples;
  if (pieces.empty()) {
    samples.reserve(reader.RowBound());
    AdviseHugePages(samples.data(), samples.capacity() * sizeof(Sample));
    double values[kMaxCsvColumns];
    while (reader.Next(values)) convert(values, &samples.emplace_back());
    return samples;
  }
  // Each piece writes its rows into its own slots of the result, one per line of the piece, so
  // that nothing is copied afterwards (a vector per piece appended to the first cost 50-70 ms
  // more CPU on paper-sim in a fresh process: the appended memory was faulted in twice). Comment
  // and blank lines leave gaps, closed at the end.
  std::vector<std::size_t> first_slot(pieces.size() + 1, 0);
  for (std::size_t k = 0; k < pieces.size(); ++k) first_slot[k + 1] = first_slot[k] + pieces[k].RowBound();
  samples.reserve(first_slot.back());
  AdviseHugePages(samples.data(), samples.capacity() * sizeof(Sample));
  samples.resize(first_slot.back());
  std::vector<std::size_t> rows(pieces.size(), 0);
  const std::vector<std::exception_ptr> errors = RunTasks(pieces.size(), num_threads, [&](std::size_t k) {
    Sample* const slots = samples.data() + first_slot[k];
    double values[kMaxCsvColumns];
    while (pieces[k].Next(values)) convert(values, &slots[rows[k]++]);  // a row per line at most
  });
  reader.ThrowFirstError(pieces, errors);
  std::size_t end = rows[0];
  for (std::size_t k = 1; k < pieces.size(); ++k) {
    if (first_slot[k] != end) {
      Sample* const from = samples.data() + first_slot[k];
      std::move(from, from + rows[k], samples.data() + end);
    }
    end += rows[k];
  }
  samples.resize(end);
  return samples;
}

/// Writes a table atomically: header, then Row() per row, then Commit(). Row() refuses (throws
/// InputError "PATH: refusing to write row N: problem") what CsvReader would reject.
class CsvWriter {
 public:
  CsvWriter(const std::string& path, const CsvSchema& schema);
  void Row(const double* values);
  void Commit() { file_.Commit(); }

 private:
  AtomicFile file_;
  const CsvSchema& schema_;
  long rows_ = 0;
  double previous_time_s_ = 0.0;
};

/// The message used by reader and writer for non-increasing times.
std::string TimeOrderProblem(double time_s, double previous_time_s);

}  // namespace ldvcal::io_internal
