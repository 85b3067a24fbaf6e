#pragma once
// Private to lib/io: reading a whole file, walking its lines without allocating, and numbers
// in and out with std::from_chars / std::to_chars (exact, locale-free, shortest round trip).

#include <cstddef>
#include <string>
#include <string_view>

namespace ldvcal::io_internal {

/// A whole file's bytes, read-only. A regular file is mapped into memory (mmap, pages read
/// ahead): a calibration reads ~90 MB of CSV, and copying it into a zero-filled std::string cost
/// more than parsing it (a memset and a copy of every byte, and a page fault per page twice —
/// measured on paper-sim, docs/results.md "Speed"). Anything else (a pipe, /dev/stdin) is read.
class FileText {
 public:
  FileText() = default;
  ~FileText();
  FileText(FileText&& other) noexcept;
  FileText& operator=(FileText&& other) noexcept;
  FileText(const FileText&) = delete;
  FileText& operator=(const FileText&) = delete;

  std::string_view view() const { return mapped_ != nullptr ? std::string_view(mapped_, mapped_size_) : read_; }
  operator std::string_view() const { return view(); }  // NOLINT(google-explicit-constructor): a buffer

 private:
  friend FileText ReadWholeFile(const std::string& path);
  const char* mapped_ = nullptr;
  std::size_t mapped_size_ = 0;
  std::string read_;
};

/// The whole file. Throws InputError "PATH: cannot open: <reason>" (or "cannot read").
FileText ReadWholeFile(const std::string& path);

/// `s` without leading and trailing spaces and tabs.
std::string_view Trim(std::string_view s);

/// Walks the lines of a text buffer: a leading UTF-8 byte-order mark is skipped, the CR of CRLF
/// line endings is dropped, blank lines (spaces and tabs only) are skipped, and so are lines whose
/// first non-blank character is `comment` (pass '\0' to see every non-blank line).
class LineCursor {
 public:
  LineCursor(std::string_view text, char comment);
  /// A cursor over a piece of a text, cut at a line end, whose first line is line
  /// `first_line_number` of the text (1 + the newlines before the piece), so that line numbers
  /// are those of the whole text. No byte-order mark is skipped: one counts only at the start.
  LineCursor(std::string_view text, char comment, long first_line_number);

  /// The next line that is neither blank nor a comment; false at the end of the text.
  /// `line_number` is 1-based, counting every line of the file.
  bool Next(std::string_view* line, long* line_number);
  /// Number of the last line of the file seen so far (before the first call: 0, or for a piece
  /// the line before it).
  long last_line_number() const { return line_number_; }
  /// Upper bound of the number of lines left (counts newline characters); for reserve().
  std::size_t RemainingLineBound() const;
  /// The text not yet walked: from the start of the line after the last one returned.
  std::string_view Rest() const { return text_.substr(position_); }

 private:
  std::string_view text_;
  std::size_t position_ = 0;
  long line_number_ = 0;
  char comment_;
};

/// `text` with every control character (bytes 0x00-0x1F and 0x7F: newlines, carriage returns,
/// NUL, terminal escapes) written as "\xHH". For file content quoted in an error message or a
/// warning, so that the message stays one printable line whatever the file holds (found by
/// fuzzing: yaml-cpp's "unknown escape character: <the character>" quoted a raw newline).
std::string Printable(std::string_view text);

enum class NumberStatus { kOk, kEmpty, kNotANumber, kNotFinite };

/// Parses the whole of `field` (already trimmed) as a double with std::from_chars. A leading '+'
/// is accepted; anything after the number, an out-of-range magnitude (e.g. 1e400), "nan" and
/// "inf" are not.
NumberStatus ParseDouble(std::string_view field, double* value);

/// Longest text FormatDouble writes ("-2.2250738585072014e-308" is 24 characters).
inline constexpr std::size_t kMaxDoubleChars = 32;

/// Writes the shortest text that reads back as exactly `value` (std::to_chars); returns the end.
/// `first` must have kMaxDoubleChars characters of room.
char* FormatDouble(char* first, double value);
std::string FormatDouble(double value);
/// Writes the shortest text that, read as a double (as every reader here does) and rounded to
/// float, gives exactly `value` (std::to_chars on the float; in the rare case that reading
/// through double rounds it twice to the other neighbour, the float's exact double text).
/// `first` must have kMaxDoubleChars characters of room.
char* FormatFloat(char* first, float value);

/// The value in a file unit whose conversion back, `file_value * unit_to_si`, gives exactly
/// `si`: si / unit_to_si, moved by up to a few ulps if that makes the round trip exact (it does
/// whenever `si` itself came from a number in that unit, i.e. for every value read from a file).
double ToFileUnit(double si, double unit_to_si);
/// As ToFileUnit, but of the exact candidates the one with the shortest text, formatted (so that
/// 0.01 deg/h is written "0.01" and not "0.010000000000000002"); for human-edited files.
std::string FormatInFileUnit(double si, double unit_to_si);

}  // namespace ldvcal::io_internal
